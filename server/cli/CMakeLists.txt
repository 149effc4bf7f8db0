# The programs' command-line flags as one table each (ddrive-server, ddrive-robot): CLI11 only.
find_package(CLI11 REQUIRED)

add_library(ddrive_cli INTERFACE)
target_include_directories(ddrive_cli INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ddrive_cli INTERFACE CLI11::CLI11)
