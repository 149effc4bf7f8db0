cmake_minimum_required(VERSION 3.25)
project(ddrive VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(DDRIVE_BUILD_TESTS "Build the GoogleTest suites" ON)
option(DDRIVE_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(DDRIVE_BUILD_SERVER "Build the Beast server and the robot emulator" ON)
option(DDRIVE_BUILD_FUZZ "Build the libFuzzer targets (clang only)" OFF)
set(DDRIVE_SANITIZE "" CACHE STRING "Sanitizers: empty, 'address,undefined' or 'thread'")
option(DDRIVE_MIMALLOC "Run ddrive-server on mimalloc with 2 MiB pages (off with sanitizers)" ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

# Warnings as errors for every ddrive target, through one interface target.
add_library(ddrive_warnings INTERFACE)
target_compile_options(ddrive_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
  -Wnon-virtual-dtor -Wold-style-cast -Wconversion -Wno-sign-conversion -Werror)

if(DDRIVE_SANITIZE)
  add_compile_options(-fsanitize=${DDRIVE_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${DDRIVE_SANITIZE})
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # The sanitizers' instrumentation makes GCC 12 report false "may be used uninitialized"
    # in std::regex and boost::optional (system headers inlined into our code).
    add_compile_options(-Wno-maybe-uninitialized)
  endif()
  if(DDRIVE_SANITIZE MATCHES "thread" AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # GCC warns that TSan does not model atomic_thread_fence (used by Asio): not a code issue.
    add_compile_options(-Wno-tsan)
  endif()
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
# The sanitizers bring their own allocator.
if(DDRIVE_MIMALLOC AND DDRIVE_BUILD_SERVER AND NOT DDRIVE_SANITIZE)
  find_package(mimalloc 2.0 REQUIRED)
else()
  set(DDRIVE_MIMALLOC OFF)
endif()

add_subdirectory(core)
add_subdirectory(api)
if(DDRIVE_BUILD_SERVER)
  add_subdirectory(server)
endif()

if(DDRIVE_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
if(DDRIVE_BUILD_TESTS OR DDRIVE_BUILD_BENCH OR DDRIVE_BUILD_FUZZ)
  add_subdirectory(tests)
endif()

# Dependencies point one way: core <- api <- server. Enforced here, once every target exists.
function(ddrive_require_links target)
  get_target_property(links ${target} LINK_LIBRARIES)
  foreach(link IN LISTS links)
    string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" link "${link}")
    if(NOT link IN_LIST ARGN)
      message(FATAL_ERROR "${target} may link only [${ARGN}], not '${link}'")
    endif()
  endforeach()
endfunction()
ddrive_require_links(ddrive_core Eigen3::Eigen ddrive_warnings)
ddrive_require_links(ddrive_api ddrive_core nlohmann_json::nlohmann_json fmt::fmt-header-only
  zstd::libzstd_shared NLopt::nlopt ddrive_warnings)
# Inside server/: the HTTP server library, the robot bridge, persistence and the emulated
# robot know nothing of each other; only ddrive_robot_server (the robot side's plug-in) and
# the program in server/app see both the server library and the robot side, and the run
# recorder sees the server library and persistence. All may use ddrive_threads (a header: the
# background threads' priority).
if(TARGET ddrive_server_lib)
  ddrive_require_links(ddrive_server_lib ddrive_api Boost::headers OpenSSL::SSL OpenSSL::Crypto
    spdlog::spdlog Threads::Threads ddrive_threads ddrive_warnings)
  ddrive_require_links(ddrive_robot ddrive_api ddrive_robot_challenge Boost::headers
    Threads::Threads ddrive_threads ddrive_warnings)
  ddrive_require_links(ddrive_persistence ddrive_api SQLite::SQLite3 zstd::libzstd_shared
    ddrive_warnings)
  # The run recorder sees the server library's sink and the store, nothing of robots.
  ddrive_require_links(ddrive_recording ddrive_persistence ddrive_server_lib spdlog::spdlog
    Threads::Threads ddrive_threads ddrive_warnings)
  # The robot side's plug-in: the server library's public headers (ddrive/server/plant.h),
  # never its internals; it reaches the sessions through robot::SessionHooks.
  ddrive_require_links(ddrive_robot_server ddrive_robot ddrive_persistence ddrive_server_lib
    spdlog::spdlog ddrive_warnings)
  ddrive_require_links(ddrive_robot_emulator ddrive_api ddrive_robot_challenge Boost::headers
    Threads::Threads ddrive_warnings)
  # The allocator knows nothing of the server: mimalloc only.
  ddrive_require_links(ddrive_allocator mimalloc ddrive_warnings)
endif()

# What the Docker image (and `cmake --install`) carries: the programs and the dashboard.
foreach(program ddrive-sim ddrive-server ddrive-robot)
  if(TARGET ${program})
    install(TARGETS ${program} RUNTIME DESTINATION bin)
  endif()
endforeach()
install(DIRECTORY web/ DESTINATION share/ddrive/web
        PATTERN node_modules EXCLUDE PATTERN README.md EXCLUDE PATTERN package*.json EXCLUDE)
install(DIRECTORY web/node_modules/uplot/dist/ DESTINATION share/ddrive/web/node_modules/uplot/dist
        OPTIONAL)
