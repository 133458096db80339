# relia_data: offline importers (BVH, AMASS npz), retargeting onto SMPL-22,
# and the dataset build from the shared motion capture.
relia_add_library(relia_data
  src/amass.cpp
  src/bvh.cpp
  src/dataset.cpp
  src/npz.cpp
  src/retarget.cpp
)
target_link_libraries(relia_data PUBLIC relia_replay relia_core PRIVATE PkgConfig::LIBZIP Threads::Threads)
