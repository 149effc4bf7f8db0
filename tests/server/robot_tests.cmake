# Tests of the robot bridge, the emulated robot, persistence and the robot protocol.
# Included from tests/server/CMakeLists.txt.

add_executable(robot_protocol_test ${CMAKE_CURRENT_SOURCE_DIR}/../api/robot_protocol_test.cc)
target_link_libraries(robot_protocol_test PRIVATE ddrive_api GTest::gtest_main ddrive_warnings)
gtest_discover_tests(robot_protocol_test)

add_executable(persistence_test ${CMAKE_CURRENT_SOURCE_DIR}/persistence_test.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/wal_write_buffer_test.cc)
target_link_libraries(persistence_test PRIVATE ddrive_persistence GTest::gtest_main ddrive_warnings)
gtest_discover_tests(persistence_test)

add_executable(robot_bridge_test ${CMAKE_CURRENT_SOURCE_DIR}/robot_bridge_test.cc)
target_link_libraries(robot_bridge_test PRIVATE ddrive_robot_server GTest::gtest_main ddrive_warnings)
target_compile_definitions(robot_bridge_test PRIVATE DDRIVE_ROBOT_EXE="$<TARGET_FILE:ddrive-robot>"
  DDRIVE_OPENAPI_FILE="${PROJECT_SOURCE_DIR}/api/openapi.yaml")
add_dependencies(robot_bridge_test ddrive-robot)
gtest_discover_tests(robot_bridge_test PROPERTIES TIMEOUT 120)

# The challenge's answer, the admission rules and the protocol document's worked example.
add_executable(robot_auth_test ${CMAKE_CURRENT_SOURCE_DIR}/robot_auth_test.cc)
target_link_libraries(robot_auth_test PRIVATE ddrive_robot GTest::gtest_main ddrive_warnings)
target_compile_definitions(robot_auth_test PRIVATE
  DDRIVE_PROTOCOL_DOC="${PROJECT_SOURCE_DIR}/api/robot-protocol.md")
gtest_discover_tests(robot_auth_test)

# The real server and robots; the authentication cases compute answers with the robots' own
# code (ddrive_robot_challenge); the recording cases read the SQLite file itself.
find_package(SQLite3 REQUIRED)
find_package(zstd REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
add_executable(robot_server_test ${CMAKE_CURRENT_SOURCE_DIR}/robot_server_test.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/robot_auth_server_test.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/recording_server_test.cc)
target_link_libraries(robot_server_test PRIVATE ddrive_robot_challenge ddrive_persistence
  nlohmann_json::nlohmann_json
  SQLite::SQLite3 zstd::libzstd_shared Boost::headers Threads::Threads GTest::gtest_main
  ddrive_warnings)
target_compile_definitions(robot_server_test PRIVATE DDRIVE_ROBOT_EXE="$<TARGET_FILE:ddrive-robot>"
  DDRIVE_SERVER_EXE="$<TARGET_FILE:ddrive-server>" DDRIVE_SERVER_BINARY="$<TARGET_FILE:ddrive-server>"
  BOOST_BEAST_USE_STD_STRING_VIEW)
add_dependencies(robot_server_test ddrive-robot ddrive-server)
gtest_discover_tests(robot_server_test PROPERTIES TIMEOUT 150 LABELS integration)

# Identification through the real server and robots with a hidden truth; its run-frames case
# holds the REST fit to ddrive-sim identify's.
add_executable(robot_identification_test
  ${CMAKE_CURRENT_SOURCE_DIR}/robot_identification_test.cc)
target_link_libraries(robot_identification_test PRIVATE nlohmann_json::nlohmann_json
  Boost::headers Threads::Threads GTest::gtest_main ddrive_warnings)
target_compile_definitions(robot_identification_test PRIVATE
  DDRIVE_ROBOT_EXE="$<TARGET_FILE:ddrive-robot>" DDRIVE_SERVER_EXE="$<TARGET_FILE:ddrive-server>"
  DDRIVE_SIM_EXE="$<TARGET_FILE:ddrive-sim>" BOOST_BEAST_USE_STD_STRING_VIEW)
add_dependencies(robot_identification_test ddrive-robot ddrive-server ddrive-sim)
gtest_discover_tests(robot_identification_test PROPERTIES TIMEOUT 150 LABELS integration)

# The robot's twin through the real server and robots with a hidden truth.
add_executable(robot_twin_test ${CMAKE_CURRENT_SOURCE_DIR}/robot_twin_test.cc)
target_link_libraries(robot_twin_test PRIVATE nlohmann_json::nlohmann_json
  Boost::headers Threads::Threads GTest::gtest_main ddrive_warnings)
target_compile_definitions(robot_twin_test PRIVATE
  DDRIVE_ROBOT_EXE="$<TARGET_FILE:ddrive-robot>" DDRIVE_SERVER_EXE="$<TARGET_FILE:ddrive-server>"
  BOOST_BEAST_USE_STD_STRING_VIEW)
add_dependencies(robot_twin_test ddrive-robot ddrive-server)
gtest_discover_tests(robot_twin_test PROPERTIES TIMEOUT 240 LABELS integration)

# The run recorder on a real SQLite file (its allocations counted as the server's units count).
add_executable(run_recorder_test ${CMAKE_CURRENT_SOURCE_DIR}/run_recorder_test.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/allocation_counter.cc)
target_link_libraries(run_recorder_test PRIVATE ddrive_recording GTest::gtest_main ddrive_warnings)
gtest_discover_tests(run_recorder_test)

# "control": {"model": "robot"} through the real server and a robot with a hidden lag.
add_executable(robot_model_test ${CMAKE_CURRENT_SOURCE_DIR}/robot_model_test.cc)
target_link_libraries(robot_model_test PRIVATE nlohmann_json::nlohmann_json
  Boost::headers Threads::Threads GTest::gtest_main ddrive_warnings)
target_compile_definitions(robot_model_test PRIVATE
  DDRIVE_ROBOT_EXE="$<TARGET_FILE:ddrive-robot>" DDRIVE_SERVER_EXE="$<TARGET_FILE:ddrive-server>"
  BOOST_BEAST_USE_STD_STRING_VIEW)
add_dependencies(robot_model_test ddrive-robot ddrive-server)
gtest_discover_tests(robot_model_test PROPERTIES TIMEOUT 240 LABELS integration)
