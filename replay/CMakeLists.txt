# relia_replay: the recording format (.rrec), loss injection, and the replay
# driver that plays a recording in place of hardware.
relia_add_library(relia_replay
  src/loss.cpp
  src/recording.cpp
  src/replay_source.cpp
)
target_link_libraries(relia_replay PUBLIC relia_core PRIVATE Threads::Threads)
# The bundled sample recording: found installed, or else in this source tree.
target_compile_definitions(relia_replay PRIVATE
  RELIA_INSTALLED_RECORDING="${CMAKE_INSTALL_FULL_DATADIR}/relia/recordings/bandai-sample.rrec"
  RELIA_SOURCE_RECORDING="${CMAKE_CURRENT_SOURCE_DIR}/recordings/bandai-sample.rrec")

install(FILES recordings/bandai-sample.rrec DESTINATION ${CMAKE_INSTALL_DATADIR}/relia/recordings)
