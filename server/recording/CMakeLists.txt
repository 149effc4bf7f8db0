# The run recorder: every session's run written to the store while it runs, on its own thread.
# It sees the server library's sink interface (ddrive/server/run_sink.h) and the store, nothing of robots.
find_package(spdlog REQUIRED)
find_package(Threads REQUIRED)
add_library(ddrive_recording STATIC src/run_recorder.cc)
target_include_directories(ddrive_recording PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ddrive_recording PUBLIC ddrive_persistence ddrive_server_lib spdlog::spdlog
  Threads::Threads PRIVATE ddrive_threads ddrive_warnings)
