# The Beast server: listener, HTTP and WebSocket sessions, session registry and run loop.
find_package(Boost 1.74 REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

# The background threads' priority, shared by the server library, the robot bridge and the
# recorder.
add_subdirectory(threads)

add_library(ddrive_server_lib STATIC
  src/tracking_session.cc
  src/message_pool.cc
  src/fleet_hub.cc
  src/foxglove_feed.cc
  src/foxglove_hub.cc
  src/session_manager.cc
  src/server_metrics.cc
  src/rate_limiter.cc
  src/security.cc
  src/static_files.cc
  src/request_handler.cc
  src/shared_state.cc
  # The Beast-heavy translation units: keep them few.
  src/listener.cc
  src/http_session.cc
  src/websocket_session.cc
  src/foxglove_session.cc
)
# What others build on is in include/ddrive/server (the Plant a robot side implements, the sink
# a recorder implements); src/ is the library's own.
target_include_directories(ddrive_server_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
# One definition of Beast's string_view everywhere (std::string_view).
target_compile_definitions(ddrive_server_lib PUBLIC BOOST_BEAST_USE_STD_STRING_VIEW
  BOOST_ASIO_NO_DEPRECATED)
target_link_libraries(ddrive_server_lib PUBLIC ddrive_api Boost::headers OpenSSL::SSL
  OpenSSL::Crypto spdlog::spdlog Threads::Threads PRIVATE ddrive_threads ddrive_warnings)

# The library's own headers, for the program that wires it (server/app) and the white-box tests:
# not for the robot side or the recorder (checked at the end of the top CMakeLists.txt).
add_library(ddrive_server_internals INTERFACE)
target_include_directories(ddrive_server_internals INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(ddrive_server_internals INTERFACE ddrive_server_lib)

# Robots: the bridge library, persistence, and the emulated robot.
add_subdirectory(persistence)
# Runs recorded as they go, into the store.
add_subdirectory(recording)
add_subdirectory(robot)
# The programs' flag tables (header-only, CLI11).
add_subdirectory(cli)
add_subdirectory(robot_emulator)
# The process's allocator (mimalloc with large pages), for the program and its baseline.
add_subdirectory(allocator)
# The program: the server library and the robot side, wired together by main().
add_subdirectory(app)
