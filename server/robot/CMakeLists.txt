# The robot bridge: TCP and serial links speaking the line protocol, the robot registry,
# odometry and calibration jobs. Asio only: it does not depend on the HTTP server.
find_package(Boost 1.74 REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenSSL REQUIRED)

# The challenge's answer (HMAC-SHA256), shared by the bridge that checks it and the emulated
# robot that gives it.
add_library(ddrive_robot_challenge STATIC src/challenge.cc)
target_include_directories(ddrive_robot_challenge PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ddrive_robot_challenge PUBLIC OpenSSL::Crypto PRIVATE ddrive_warnings)

add_library(ddrive_robot STATIC
  src/odometry.cc
  src/robot.cc
  src/robot_auth.cc
  src/robot_registry.cc
  src/robot_acceptor.cc
  src/serial_connector.cc
  src/robot_job.cc
  src/calibration_job.cc
  src/identification_job.cc
)
target_include_directories(ddrive_robot PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_definitions(ddrive_robot PUBLIC BOOST_ASIO_NO_DEPRECATED)
target_link_libraries(ddrive_robot PUBLIC ddrive_api ddrive_robot_challenge Boost::headers
  Threads::Threads PRIVATE ddrive_threads ddrive_warnings)

# What ddrive-server adds for robots: the robot-bound plant, the REST routes, persistence and
# the emulated fleet. It plugs into the server library's extension points.
find_package(spdlog REQUIRED)
add_library(ddrive_robot_server STATIC src/robot_plant.cc src/robot_routes.cc src/robot_service.cc
  src/emulator_launcher.cc
  src/identification_routes.cc)
target_link_libraries(ddrive_robot_server PUBLIC ddrive_robot ddrive_persistence ddrive_server_lib
  spdlog::spdlog PRIVATE ddrive_warnings)
