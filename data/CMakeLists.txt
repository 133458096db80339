# relia_data: offline importers (BVH, AMASS npz), retargeting onto SMPL-22,
# and the dataset build from the shared motion capture.
add_library(relia_data
  src/amass.cpp
  src/bvh.cpp
  src/dataset.cpp
  src/npz.cpp
  src/retarget.cpp
)
target_include_directories(relia_data PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(relia_data PUBLIC relia_replay relia_core PRIVATE PkgConfig::LIBZIP Threads::Threads)
