
# Robots: the bridge library, persistence, and the emulated robot (issue 5).
add_subdirectory(persistence)
add_subdirectory(robot)
add_subdirectory(robot_emulator)
