# relia_data: offline importers (BVH, AMASS npz), retargeting onto SMPL-22,
# and the dataset build from the shared motion capture.

# The joint maps in maps/ are built in (relia convert bvh --rig NAME).
set(RELIA_BUILTIN_MAPS "")
set(rig_names "")
foreach(rig bandai cmu daz mixamo)
  file(READ ${CMAKE_CURRENT_SOURCE_DIR}/maps/${rig}.map text)
  string(APPEND RELIA_BUILTIN_MAPS "    {\"${rig}\", R\"relia_map(${text})relia_map\"},\n")
  list(APPEND rig_names ${rig})
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS maps/${rig}.map)
endforeach()
list(JOIN rig_names ", " RELIA_BUILTIN_RIG_NAMES)
configure_file(builtin_maps.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/builtin_maps.hpp @ONLY)

relia_add_library(relia_data
  src/amass.cpp
  src/bvh.cpp
  src/bvh_describe.cpp
  src/dataset.cpp
  src/joint_map.cpp
  src/npz.cpp
  src/retarget.cpp
  src/retarget_checks.cpp
)
target_include_directories(relia_data PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(relia_data PUBLIC relia_replay relia_core PRIVATE PkgConfig::LIBZIP Threads::Threads)
