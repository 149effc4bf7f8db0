# libFuzzer targets (clang, preset "fuzz"): the config decoder and the request -> handler path.
# tests/fuzz/run_fuzz.sh runs each for a bounded time from the seed corpus.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "the fuzz targets need clang (cmake --preset fuzz)")
endif()
foreach(name fuzz_decode_config fuzz_request)
  add_executable(${name} ${name}.cc)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/api)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${name} PRIVATE ddrive_api ddrive_warnings)
endforeach()
