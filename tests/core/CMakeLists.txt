add_executable(ddrive_core_tests
  model_test.cc
  riccati_test.cc
  lqr_test.cc
  reference_test.cc
  trackers_test.cc
  motor_map_test.cc
  calibration_test.cc
  scenarios_test.cc
  config_test.cc
  plant_test.cc
  control_step_test.cc
  speed_profile_test.cc
  time_scaling_test.cc
  lqi_test.cc
  path_follower_test.cc
  align_test.cc
  box_qp_test.cc
  mpc_test.cc
  mpc_integral_test.cc
  identification_test.cc
  model_law_test.cc
  feedback_law_test.cc
  twin_test.cc
  ${CMAKE_SOURCE_DIR}/tests/bench/warm_start.cc
)
target_include_directories(ddrive_core_tests PRIVATE ${CMAKE_SOURCE_DIR}/tests/bench)
target_link_libraries(ddrive_core_tests PRIVATE ddrive_core GTest::gtest_main ddrive_warnings)
target_compile_definitions(ddrive_core_tests PRIVATE
  DDRIVE_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
gtest_discover_tests(ddrive_core_tests DISCOVERY_TIMEOUT 30)
