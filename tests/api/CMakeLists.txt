# Config and frame codecs (the contract shared by ddrive-sim, REST, WebSocket and CSV).
add_executable(ddrive_codec_tests config_json_test.cc frame_codec_test.cc scorecard_test.cc
  stream_codec_test.cc json_fields_test.cc fleet_messages_test.cc mcap_test.cc
  foxglove_protocol_test.cc)
# zstd: the MCAP test decompresses the chunks itself.
find_package(zstd REQUIRED)
target_link_libraries(ddrive_codec_tests PRIVATE ddrive_api GTest::gtest_main zstd::libzstd_shared
  ddrive_warnings)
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

# The MCAP files read by the format's reference reader, @mcap/core (node; web/node_modules from
# npm ci): files of the real ddrive-server and of ddrive-sim --mcap. Exits 77 (skipped) without
# web/node_modules.
find_program(DDRIVE_NODE NAMES node nodejs)
if(DDRIVE_NODE AND TARGET ddrive-server AND TARGET ddrive-sim)
  add_test(NAME api.mcap COMMAND ${DDRIVE_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/mcap/run.mjs)
  set_tests_properties(api.mcap PROPERTIES
    ENVIRONMENT "DDRIVE_SERVER_BIN=$<TARGET_FILE:ddrive-server>;DDRIVE_SIM_BIN=$<TARGET_FILE:ddrive-sim>"
    SKIP_RETURN_CODE 77
    TIMEOUT 300
    LABELS "api;mcap")
endif()
# The tuner: search, tune documents, jobs.
add_executable(ddrive_tune_tests tune_test.cc)
target_link_libraries(ddrive_tune_tests PRIVATE ddrive_api GTest::gtest_main ddrive_warnings)
gtest_discover_tests(ddrive_tune_tests DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 300)
