# The fleet benchmark (not a test): robots driven at 20 Hz by one server, emulators included.
find_package(nlohmann_json 3.11 REQUIRED)
add_executable(robot_fleet_bench robot_fleet_bench.cc)
target_include_directories(robot_fleet_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/server)
target_link_libraries(robot_fleet_bench PRIVATE nlohmann_json::nlohmann_json ddrive_warnings)
target_compile_definitions(robot_fleet_bench PRIVATE DDRIVE_ROBOT_EXE="$<TARGET_FILE:ddrive-robot>"
  DDRIVE_SERVER_EXE="$<TARGET_FILE:ddrive-server>"
  DDRIVE_STREAM_LOAD_EXE="$<TARGET_FILE:ddrive-stream-load>")
add_dependencies(robot_fleet_bench ddrive-robot ddrive-server ddrive-stream-load)
