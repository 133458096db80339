# The Debian package, relia_<version>_amd64.deb, by CPack's DEB generator
# from the same install rules `cmake --install` runs (and tests/install_test.sh
# checks), so the package cannot drift from them (docs/packaging.md).
# Built without libtorch: the package runs reliad and relia, not the trainer.

# What Debian asks of every package: its copyright, its changelog and the
# manual pages, compressed as dpkg expects them.
install(FILES copyright DESTINATION ${CMAKE_INSTALL_DOCDIR})
set(relia_compressed)
foreach(entry changelog:changelog.gz relia.1:relia.1.gz reliad.8:reliad.8.gz)
  string(REPLACE ":" ";" parts ${entry})
  list(GET parts 0 source)
  list(GET parts 1 output)
  add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/${output}
    COMMAND gzip -9n -c ${CMAKE_CURRENT_SOURCE_DIR}/${source} > ${CMAKE_CURRENT_BINARY_DIR}/${output}
    DEPENDS ${source})
  list(APPEND relia_compressed ${CMAKE_CURRENT_BINARY_DIR}/${output})
endforeach()
add_custom_target(relia_package_files ALL DEPENDS ${relia_compressed})
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/changelog.gz DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/relia.1.gz DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/reliad.8.gz DESTINATION ${CMAKE_INSTALL_MANDIR}/man8)

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME relia)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "Relia developers <relia@users.noreply.github.com>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "full-body tracking daemon for VR from a headset and two controllers")
# The long description; CPack puts the summary above it and each line in the control file's form.
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION "reliad turns three VR trackers (a headset and two hand controllers, optionally
a pelvis tracker) into a 22-joint SMPL body with the ReliaAvatar network, and
keeps it moving plausibly when trackers drop out. It publishes the body over
shared memory, to OpenXR apps through Monado or WiVRn (SolarXR), to VRChat
(OSC trackers) and to VTuber programs (VMC).

The package holds reliad with its system service (hardware trackers) and
user service (the OpenXR runtime's own devices), the relia tool (watch,
calibrate, replay, evaluate), the client header, the shipped models and a
sample recording.")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_HOMEPAGE "https://github.com/relia-vr/relia")
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# systemd-sysusers makes the relia user; udev gives it the trackers.
# procps: the units reload with /bin/kill. init-system-helpers (deb-systemd-invoke) is essential.
set(CPACK_DEBIAN_PACKAGE_DEPENDS "systemd, procps, python3:any")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "udev")
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
  ${CMAKE_CURRENT_SOURCE_DIR}/debian/postinst ${CMAKE_CURRENT_SOURCE_DIR}/debian/prerm
  ${CMAKE_CURRENT_SOURCE_DIR}/debian/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)
