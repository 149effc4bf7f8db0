# ddrive-server: main() owns the I/O contexts, the shared state and the robot service; the
# libraries it wires together know nothing of each other beyond their interfaces.

add_executable(ddrive-server main.cc server_flags.cc session_hooks.cc)
target_compile_definitions(ddrive-server PRIVATE DDRIVE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(ddrive-server PRIVATE ddrive_allocator ddrive_server_internals ddrive_robot_server
  ddrive_recording ddrive_cli
  CLI11::CLI11 ddrive_warnings)
# Where the README, the tests and the image expect it, beside robot_emulator/ddrive-robot.
set_target_properties(ddrive-server PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/server)
