# SPDX-License-Identifier: Apache-2.0
# The Python reader of the shared memory (python/relia, pure Python): an
# importable copy in build/python (PYTHONPATH=build/python python3 -c 'import
# relia'), and installed for Debian's python3 with its examples.
file(GLOB relia_python_sources RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} CONFIGURE_DEPENDS relia/*.py)
foreach(source ${relia_python_sources})
  configure_file(${source} ${PROJECT_BINARY_DIR}/python/${source} COPYONLY)
endforeach()
install(DIRECTORY relia DESTINATION lib/python3/dist-packages FILES_MATCHING PATTERN "*.py")
install(DIRECTORY examples/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples/python FILES_MATCHING PATTERN "*.py")
