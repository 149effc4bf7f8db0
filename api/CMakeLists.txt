# Transport-neutral API: JSON DTOs, handlers, route table, errors. core + nlohmann-json only.
find_package(nlohmann_json 3.11 REQUIRED)

add_library(ddrive_api STATIC
  src/config_json.cc
  src/frame_codec.cc
  src/robot_protocol.cc
)
add_library(ddrive::api ALIAS ddrive_api)
target_include_directories(ddrive_api PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ddrive_api PUBLIC ddrive_core nlohmann_json::nlohmann_json PRIVATE ddrive_warnings)

# The command-line simulator: the foundation's runner of the shared config.
find_package(CLI11 REQUIRED)
add_executable(ddrive-sim src/sim_main.cc)
target_link_libraries(ddrive-sim PRIVATE ddrive_api CLI11::CLI11 ddrive_warnings)
