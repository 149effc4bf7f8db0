# The robot bridge: TCP and serial links speaking the line protocol, the robot registry,
# odometry and calibration jobs. Asio only: it does not depend on the HTTP server.
find_package(Boost 1.74 REQUIRED)
find_package(Threads REQUIRED)

add_library(ddrive_robot STATIC
  src/odometry.cc
  src/robot.cc
  src/robot_registry.cc
  src/robot_acceptor.cc
  src/serial_connector.cc
  src/calibration_job.cc
)
target_include_directories(ddrive_robot PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ddrive_robot PUBLIC ddrive_api Boost::headers Threads::Threads
  PRIVATE ddrive_warnings)
