# relia_core: the project's vocabulary, shared by every other target:
# Result/Error, little-endian bytes, file I/O, rotations, the SMPL skeleton
# and tracker roles, the tracker frame with its one validity and plausibility
# rule, the monotonic clock, and RAII for OS handles.
add_library(relia_core
  src/clock.cpp
  src/file_io.cpp
  src/skeleton.cpp
  src/tracker_frame.cpp
)
target_include_directories(relia_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(relia_core PUBLIC Eigen3::Eigen)
set_target_properties(relia_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
