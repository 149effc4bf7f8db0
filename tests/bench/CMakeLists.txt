find_package(benchmark REQUIRED)

# Core: per-step gain and whole simulations. Run by tests/bench/run_core_bench.sh with the
# SciPy peer measured in the same run.
add_executable(ddrive_bench_core core_bench.cc)
target_link_libraries(ddrive_bench_core PRIVATE ddrive_core benchmark::benchmark ddrive_warnings)

# The scorecard end to end (api): the standard suite x 4 variants x 3 seeds.
add_executable(ddrive_bench_scorecard scorecard_bench.cc)
target_link_libraries(ddrive_bench_scorecard PRIVATE ddrive_api benchmark::benchmark ddrive_warnings)

# Server benchmarks: REST and streaming load against ddrive-server.
add_subdirectory(server)

# Robot fleet benchmark: many emulated robots driven through the bridge.
if(DDRIVE_BUILD_SERVER)
  add_subdirectory(robots)
endif()

# Frame text (api): the CSV row and the JSON frame against the field-by-field reference.
add_executable(ddrive_bench_frame_codec frame_codec_bench.cc)
target_link_libraries(ddrive_bench_frame_codec PRIVATE ddrive_api benchmark::benchmark ddrive_warnings)

# The run recorder: CPU per frame recorded (the writer thread's included) against a control
# step and its frame's JSON, in the same run.
if(DDRIVE_BUILD_SERVER)
  add_executable(ddrive_bench_recording recording_bench.cc)
  target_link_libraries(ddrive_bench_recording PRIVATE ddrive_recording benchmark::benchmark
    ddrive_warnings)
endif()
