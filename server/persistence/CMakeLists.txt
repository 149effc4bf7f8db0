# Persistence: robots, calibrations, saved configurations and run records in SQLite (WAL).
find_package(SQLite3 REQUIRED)
# zstd for the recorded chunks of frames.
find_package(zstd REQUIRED)

add_library(ddrive_persistence STATIC src/frame_columns.cc src/sqlite.cc src/store.cc
  src/wal_write_buffer.cc)
target_include_directories(ddrive_persistence PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ddrive_persistence PUBLIC ddrive_api SQLite::SQLite3 PRIVATE zstd::libzstd_shared ddrive_warnings)
