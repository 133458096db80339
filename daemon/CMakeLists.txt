# relia_daemon: configuration and the output table, the fixed-rate loop, the
# shared-memory publisher, the notify protocol. reliad: the daemon. It links
# only what it runs: the drivers, the replay driver, the animator and the
# outputs (tests/daemon checks).
pkg_check_modules(TOMLPLUSPLUS REQUIRED IMPORTED_TARGET tomlplusplus)

relia_add_library(relia_daemon
  src/calibration_file.cpp
  src/calibration_session.cpp
  src/config.cpp
  src/notify.cpp
  src/output_table.cpp
  src/publisher.cpp
  src/realtime.cpp
  src/service.cpp
  src/source_thread.cpp
  src/tick_loop.cpp
)
target_link_libraries(relia_daemon PUBLIC relia_outputs relia_model relia_replay relia_drivers relia_core PRIVATE PkgConfig::TOMLPLUSPLUS Threads::Threads)
set(RELIA_CONFIG_FILE "/etc/relia/reliad.toml" CACHE FILEPATH "where reliad reads its configuration by default")
target_compile_definitions(relia_daemon PRIVATE RELIA_DEFAULT_CONFIG="${RELIA_CONFIG_FILE}")

# The consumer client: a header-only C API with a pkg-config file.
add_library(relia_client INTERFACE)
target_include_directories(relia_client INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
configure_file(relia-client.pc.in relia-client.pc @ONLY)
install(FILES include/relia/relia_client.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/relia)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/relia-client.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

add_executable(reliad reliad/main.cpp)
target_link_libraries(reliad PRIVATE relia_daemon CLI11::CLI11)
install(TARGETS reliad RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES reliad.example.toml DESTINATION ${CMAKE_INSTALL_DATADIR}/relia)
