# What every thread-owning part of the server shares about its threads (header-only, POSIX).
add_library(ddrive_threads INTERFACE)
target_include_directories(ddrive_threads INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
