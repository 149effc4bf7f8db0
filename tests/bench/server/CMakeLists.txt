# Server benchmarks: the streaming load client; rest_bench.sh and stream_bench.sh
# run them against ddrive-server (and nginx for the REST peer).
if(DDRIVE_BUILD_SERVER)
  find_package(Boost 1.74 REQUIRED)
  find_package(CLI11 REQUIRED)
  find_package(Threads REQUIRED)
  add_executable(ddrive-stream-load stream_load.cc)
  target_compile_definitions(ddrive-stream-load PRIVATE BOOST_BEAST_USE_STD_STRING_VIEW)
  target_link_libraries(ddrive-stream-load PRIVATE Boost::headers CLI11::CLI11 Threads::Threads
    ddrive_warnings)
endif()
