# The allocator ddrive-server (and the bare baseline it is measured against) runs on.
add_library(ddrive_allocator STATIC src/allocator.cc)
target_include_directories(ddrive_allocator PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ddrive_allocator PRIVATE ddrive_warnings)
if(DDRIVE_MIMALLOC)
  target_compile_definitions(ddrive_allocator PUBLIC DDRIVE_MIMALLOC)
  # PUBLIC: the executable itself must link libmimalloc, ahead of libc, for its malloc to
  # replace glibc's.
  target_link_libraries(ddrive_allocator PUBLIC mimalloc)
endif()
