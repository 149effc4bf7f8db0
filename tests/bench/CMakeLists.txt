find_package(benchmark REQUIRED)

# Core: per-step gain and whole simulations. Run by tests/bench/run_core_bench.sh with the
# SciPy peer measured in the same run.
add_executable(ddrive_bench_core core_bench.cc mpc_bench.cc warm_start.cc)
target_link_libraries(ddrive_bench_core PRIVATE ddrive_core benchmark::benchmark ddrive_warnings)

# The identification fit on a 20 s record, with a simulation as the peer.
add_executable(ddrive_bench_identification identification_bench.cc)
target_link_libraries(ddrive_bench_identification PRIVATE ddrive_core benchmark::benchmark
                      ddrive_warnings)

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

# The MCAP file of a 60 s run (api), beside the CSV and JSON of the same frames.
add_executable(ddrive_bench_mcap mcap_bench.cc)
target_link_libraries(ddrive_bench_mcap PRIVATE ddrive_api benchmark::benchmark ddrive_warnings)
# The tuner (api): 300 evaluations of the default tune on the lab-robot scenarios, against
# 300 scorecards of the base.
add_executable(ddrive_bench_tune tune_bench.cc)
target_link_libraries(ddrive_bench_tune PRIVATE ddrive_api benchmark::benchmark ddrive_warnings)
# The run recorder: CPU per frame recorded (the writer thread's included) against a control
# step and its frame's JSON, in the same run.
if(DDRIVE_BUILD_SERVER)
  add_executable(ddrive_bench_recording recording_bench.cc)
  # On the server's allocator (mimalloc with large pages, as ddrive-server's main() sets it up):
  # the writer's SQLite page splits allocate and free large scratch blocks a batch, which glibc
  # gives back to the system and faults in again.
  target_link_libraries(ddrive_bench_recording PRIVATE ddrive_allocator ddrive_recording
    benchmark::benchmark ddrive_warnings)
endif()
