# ddrive-robot: emulated robots for the bridge (tests, benchmarks, and a fleet for new users).
find_package(Boost 1.74 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

add_library(ddrive_robot_emulator STATIC emulated_wheel.cc emulated_robot.cc)
target_include_directories(ddrive_robot_emulator PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ddrive_robot_emulator PUBLIC ddrive_api ddrive_robot_challenge Boost::headers
  Threads::Threads PRIVATE ddrive_warnings)

add_executable(ddrive-robot main.cc)
target_link_libraries(ddrive-robot PRIVATE ddrive_robot_emulator ddrive_cli CLI11::CLI11
  ddrive_warnings)
