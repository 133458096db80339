add_library(relia_replay
  src/amass.cpp
  src/bvh.cpp
  src/dataset.cpp
  src/evaluation.cpp
  src/report.cpp
  src/loss.cpp
  src/npz.cpp
  src/recording.cpp
  src/replay_source.cpp
  src/retarget.cpp
)
target_include_directories(relia_replay PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(relia_replay PUBLIC relia_drivers relia_model PRIVATE PkgConfig::LIBZIP Threads::Threads)
# The bundled sample recording: found installed, or else in this source tree.
target_compile_definitions(relia_replay PRIVATE
  RELIA_INSTALLED_RECORDING="${CMAKE_INSTALL_FULL_DATADIR}/relia/recordings/bandai-sample.rrec"
  RELIA_SOURCE_RECORDING="${CMAKE_CURRENT_SOURCE_DIR}/recordings/bandai-sample.rrec")

install(FILES recordings/bandai-sample.rrec DESTINATION ${CMAKE_INSTALL_DATADIR}/relia/recordings)
