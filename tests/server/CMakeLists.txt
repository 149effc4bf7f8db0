# Server tests (see tests/server/).

# Robots, persistence and the robot protocol (issue 5).
include(${CMAKE_CURRENT_SOURCE_DIR}/robot_tests.cmake)
