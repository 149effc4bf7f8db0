# Config and frame codecs (the contract shared by ddrive-sim, REST, WebSocket and CSV).
add_executable(ddrive_codec_tests config_json_test.cc frame_codec_test.cc scorecard_test.cc
  stream_codec_test.cc json_fields_test.cc fleet_messages_test.cc)
target_link_libraries(ddrive_codec_tests PRIVATE ddrive_api GTest::gtest_main ddrive_warnings)
gtest_discover_tests(ddrive_codec_tests DISCOVERY_TIMEOUT 30)

# ddrive-sim run as a user runs it.
add_test(NAME ddrive_sim_cli
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sim_cli_test.sh $<TARGET_FILE:ddrive-sim>
                 ${CMAKE_CURRENT_SOURCE_DIR}/data)

# The REST layer without sockets: parser, errors, route table, handlers, OpenAPI sync.
add_executable(ddrive_rest_api_tests rest_api_test.cc)
target_link_libraries(ddrive_rest_api_tests PRIVATE ddrive_api GTest::gtest_main ddrive_warnings)
gtest_discover_tests(ddrive_rest_api_tests DISCOVERY_TIMEOUT 30)

# The OpenAPI description linted, and held against the real server (node).
add_subdirectory(contract)

# The tuner: search, tune documents, jobs.
add_executable(ddrive_tune_tests tune_test.cc)
target_link_libraries(ddrive_tune_tests PRIVATE ddrive_api GTest::gtest_main ddrive_warnings)
gtest_discover_tests(ddrive_tune_tests DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 300)
