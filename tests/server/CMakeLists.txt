# Server tests (see tests/server/).

# The Beast server: units without sockets, then the real ddrive-server over loopback.
add_executable(ddrive_server_unit_tests server_units_test.cc request_handler_test.cc
  foxglove_feed_test.cc
  allocation_counter.cc)
target_link_libraries(ddrive_server_unit_tests PRIVATE ddrive_server_internals GTest::gtest_main ddrive_warnings)
gtest_discover_tests(ddrive_server_unit_tests DISCOVERY_TIMEOUT 30)

# The allocator, linked as ddrive-server links it.
add_executable(ddrive_allocator_test allocator_test.cc)
target_link_libraries(ddrive_allocator_test PRIVATE ddrive_allocator GTest::gtest_main ddrive_warnings)
gtest_discover_tests(ddrive_allocator_test DISCOVERY_TIMEOUT 30)

find_package(Boost 1.74 REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(Threads REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
add_executable(ddrive_server_integration_tests server_api_test.cc server_limits_test.cc
  tune_server_test.cc)
target_compile_definitions(ddrive_server_integration_tests PRIVATE
  DDRIVE_SERVER_BINARY="$<TARGET_FILE:ddrive-server>"
  DDRIVE_OPENAPI_FILE="${PROJECT_SOURCE_DIR}/api/openapi.yaml"
  BOOST_BEAST_USE_STD_STRING_VIEW)
target_link_libraries(ddrive_server_integration_tests PRIVATE Boost::headers OpenSSL::SSL
  OpenSSL::Crypto nlohmann_json::nlohmann_json Threads::Threads GTest::gtest_main ddrive_warnings)
add_dependencies(ddrive_server_integration_tests ddrive-server)
gtest_discover_tests(ddrive_server_integration_tests DISCOVERY_TIMEOUT 30
  PROPERTIES LABELS integration TIMEOUT 60)

# Robots, persistence and the robot protocol.
include(${CMAKE_CURRENT_SOURCE_DIR}/robot_tests.cmake)

# The live Foxglove connection against the real ddrive-server, with @foxglove/ws-protocol's
# client (node; web/node_modules from npm ci). Exits 77 (skipped) without web/node_modules.
find_program(DDRIVE_NODE NAMES node nodejs)
if(DDRIVE_NODE)
  add_test(NAME server.foxglove COMMAND ${DDRIVE_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/foxglove/run.mjs)
  set_tests_properties(server.foxglove PROPERTIES
    ENVIRONMENT "DDRIVE_SERVER_BIN=$<TARGET_FILE:ddrive-server>"
    SKIP_RETURN_CODE 77
    TIMEOUT 180
    LABELS "server;foxglove")
endif()
