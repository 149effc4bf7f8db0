# The control library. It depends on Eigen only (checked in the top-level CMakeLists.txt).
add_library(ddrive_core STATIC
  src/model.cc
  src/linearization.cc
  src/riccati.cc
  src/lqr.cc
  src/lqi.cc
  src/lag_lqr.cc
  src/predictor.cc
  src/model_law.cc
  src/gain_common.cc
  src/feedback_law.cc
  src/curves.cc
  src/reference.cc
  src/trackers.cc
  src/motor_map.cc
  src/config.cc
  src/polyline.cc
  src/path_follower.cc
  src/feasibility.cc
  src/allocation.cc
  src/time_scaling.cc
  src/speed_profile.cc
  src/plant.cc
  src/twin.cc
  src/controller.cc
  src/control_step.cc
  src/simulation.cc
  src/calibration.cc
  src/identification.cc
  src/scenarios.cc
  src/box_qp.cc
  src/mpc.cc
  src/mpc_model_law.cc
  src/landing_reference.cc
)
add_library(ddrive::core ALIAS ddrive_core)
target_include_directories(ddrive_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ddrive_core PUBLIC Eigen3::Eigen PRIVATE ddrive_warnings)
set_target_properties(ddrive_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
