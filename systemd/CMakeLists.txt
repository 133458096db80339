# The service, its system user and the udev rules, installed where systemd
# and udev look (under the prefix: /usr/local/lib/... is searched too).
# Relative paths are under the install prefix.
set(RELIA_SYSTEMD_UNIT_DIR "lib/systemd/system" CACHE PATH "systemd unit directory")
set(RELIA_SYSTEMD_USER_UNIT_DIR "lib/systemd/user" CACHE PATH "systemd user unit directory")
set(RELIA_SYSUSERS_DIR "lib/sysusers.d" CACHE PATH "sysusers.d directory")
set(RELIA_UDEV_RULES_DIR "lib/udev/rules.d" CACHE PATH "udev rules directory")

set(RELIA_RELIAD_PATH "${CMAKE_INSTALL_FULL_BINDIR}/reliad")
set(RELIA_DOC_DIR "${CMAKE_INSTALL_FULL_DOCDIR}")
configure_file(reliad.service.in reliad.service @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/reliad.service DESTINATION ${RELIA_SYSTEMD_UNIT_DIR})
# The user service (systemctl --user) and its configuration: the runtime's devices, SolarXR out.
set(RELIA_RUNTIME_CONFIG "${CMAKE_INSTALL_FULL_DATADIR}/relia/reliad-runtime.toml")
configure_file(user/reliad.service.in user/reliad.service @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/user/reliad.service DESTINATION ${RELIA_SYSTEMD_USER_UNIT_DIR})
install(FILES user/reliad-runtime.toml DESTINATION ${CMAKE_INSTALL_DATADIR}/relia)
install(FILES relia.sysusers DESTINATION ${RELIA_SYSUSERS_DIR} RENAME relia.conf)
install(FILES 70-relia.rules DESTINATION ${RELIA_UDEV_RULES_DIR})
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs DESTINATION ${CMAKE_INSTALL_DOCDIR})
