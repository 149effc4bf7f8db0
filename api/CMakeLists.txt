# Transport-neutral API: JSON DTOs, handlers, route table, errors. core + nlohmann-json only.
find_package(nlohmann_json 3.11 REQUIRED)
# fmt for its Dragonbox: the shortest digits of a double, for the frame codecs.
find_package(fmt REQUIRED)
# zstd for the MCAP files' chunks.
find_package(zstd REQUIRED)
# NLopt for the tuner's derivative-free search.
find_package(NLopt REQUIRED)

add_library(ddrive_api STATIC
  src/config_json.cc
  src/frame_codec.cc
  src/number_text.cc
  src/robot_protocol.cc
  src/calibration_json.cc
  src/scorecard_suite.cc
  src/scorecard_run.cc
  src/scorecard_format.cc
  src/identification_json.cc
  src/standard_suite.cc
  src/compare_jobs.cc
  src/tune.cc
  src/tune_jobs.cc
  src/stream_codec.cc
  src/json_fields.cc
  src/mcap_writer.cc
  src/run_mcap.cc
  src/foxglove_protocol.cc
)
add_library(ddrive::api ALIAS ddrive_api)
# The OpenAPI description is embedded so the server serves exactly the file in the tree.
# Split into raw-string pieces below the 65536 characters a literal is guaranteed to hold
# (clang's -Woverlength-strings); the pieces are joined once, at the first call.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/openapi.yaml ddrive_openapi_text)
string(LENGTH "${ddrive_openapi_text}" ddrive_openapi_length)
set(DDRIVE_OPENAPI_PIECES "")
set(ddrive_openapi_offset 0)
while(ddrive_openapi_offset LESS ddrive_openapi_length)
  string(SUBSTRING "${ddrive_openapi_text}" ${ddrive_openapi_offset} 30000 ddrive_openapi_piece)
  string(APPEND DDRIVE_OPENAPI_PIECES "      R\"ddrive_openapi(${ddrive_openapi_piece})ddrive_openapi\",\n")
  math(EXPR ddrive_openapi_offset "${ddrive_openapi_offset} + 30000")
endwhile()
configure_file(src/openapi_yaml.cc.in ${CMAKE_CURRENT_BINARY_DIR}/openapi_yaml.cc @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS openapi.yaml)
# REST: requests, errors, route table and handlers (transport-neutral).
target_sources(ddrive_api PRIVATE
  src/http.cc
  src/problem.cc
  src/json_input.cc
  src/registry.cc
  src/router.cc
  src/handlers.cc
  src/presets.cc
  ${CMAKE_CURRENT_BINARY_DIR}/openapi_yaml.cc
)
target_include_directories(ddrive_api PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ddrive_api PUBLIC ddrive_core nlohmann_json::nlohmann_json PRIVATE fmt::fmt-header-only
  zstd::libzstd_shared NLopt::nlopt ddrive_warnings)

# The command-line simulator: the foundation's runner of the shared config.
find_package(CLI11 REQUIRED)
add_executable(ddrive-sim src/sim_main.cc)
target_link_libraries(ddrive-sim PRIVATE ddrive_api CLI11::CLI11 ddrive_warnings)
