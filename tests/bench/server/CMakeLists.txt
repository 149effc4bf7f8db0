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
  # The soak's looping session streams (tests/soak/soak.mjs), native so that their lateness is
  # the server's.
  add_executable(ddrive-stream-loop stream_loop.cc)
  target_compile_definitions(ddrive-stream-loop PRIVATE BOOST_BEAST_USE_STD_STRING_VIEW)
  target_link_libraries(ddrive-stream-loop PRIVATE Boost::headers CLI11::CLI11 Threads::Threads
    ddrive_warnings)
endif()

# The bare Beast WebSocket baseline the streaming benchmark measures ddrive-server against.
if(DDRIVE_BUILD_SERVER)
  add_executable(ddrive-bare-ws-server bare_ws_server.cc)
  target_compile_definitions(ddrive-bare-ws-server PRIVATE BOOST_BEAST_USE_STD_STRING_VIEW)
  target_link_libraries(ddrive-bare-ws-server PRIVATE ddrive_allocator Boost::headers CLI11::CLI11
    Threads::Threads ddrive_warnings)
endif()
if(DDRIVE_BUILD_SERVER AND DDRIVE_BUILD_TESTS)
  # Only that it runs: the load figures come from stream_bench.sh, by hand.
  add_test(NAME bench.bare_ws_server_smoke
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/bare_ws_smoke.sh
                   $<TARGET_FILE:ddrive-bare-ws-server> $<TARGET_FILE:ddrive-stream-load>)
  add_test(NAME bench.stream_loop_smoke
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/stream_loop_smoke.sh
                   $<TARGET_FILE:ddrive-server> $<TARGET_FILE:ddrive-stream-loop>)
  add_test(NAME bench.fleet_load_smoke
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/fleet_load_smoke.sh
                   $<TARGET_FILE:ddrive-server> $<TARGET_FILE:ddrive-stream-load>)
endif()
