# relia_core: the project's vocabulary, shared by every other target:
# Result/Error, little-endian bytes, file I/O, rotations, the SMPL skeleton
# and tracker roles, the tracker frame with its one validity and plausibility
# rule, the monotonic clock, and RAII for OS handles.
relia_add_library(relia_core
  src/clock.cpp
  src/file_io.cpp
  src/skeleton.cpp
  src/tracker_frame.cpp
)
target_link_libraries(relia_core PUBLIC Eigen3::Eigen)
set_target_properties(relia_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
