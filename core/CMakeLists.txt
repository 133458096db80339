# relia_core: the project's vocabulary, shared by every other target:
# Result/Error, little-endian bytes, file I/O, rotations, the SMPL skeleton
# and tracker roles, the tracker frame with its one validity and plausibility
# rule, the tracker-source interface every driver and the replay implement,
# the monotonic clock, the journald-style log, a latest-value slot between
# threads, and RAII for OS handles.
relia_add_library(relia_core
  src/clock.cpp
  src/file_io.cpp
  src/log.cpp
  src/skeleton.cpp
  src/tracker_frame.cpp
  src/tracker_source.cpp
)
target_link_libraries(relia_core PUBLIC Eigen3::Eigen)
set_target_properties(relia_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
