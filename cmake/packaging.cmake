# Install rules for what is not a target, and the Debian package (cpack -G DEB).
#
#   cmake --install build --prefix P   ->  P/bin/{robian,robian-board,robian-workbench}
#                                          P/share/robian/...            (the resources)
#                                          P/share/doc/robian-workbench/ (README, docs/)
#                                          P/share/man/man1/*.1.gz, the desktop entry and icon
#                                          P/lib/robian/libqwt.so.*      (only a private Qwt)
# Every path is relative to P and every binary finds the rest relative to itself, so P can move.

install(DIRECTORY ${PROJECT_SOURCE_DIR}/resources/ DESTINATION ${CMAKE_INSTALL_DATADIR}/robian)
set(ROBIAN_DOC_DIR ${CMAKE_INSTALL_DATADIR}/doc/robian-workbench)
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${ROBIAN_DOC_DIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${ROBIAN_DOC_DIR} PATTERN man EXCLUDE)

# Man pages, written in docs/man/ (tests/install checks them against each tool's --help), gzipped
# as Debian installs them.
find_program(GZIP_PROGRAM gzip REQUIRED)
set(man_pages robian.1 robian-board.1)
if(ROBIAN_BUILD_GUI)
  list(APPEND man_pages robian-workbench.1)
endif()
set(man_outputs)
foreach(page IN LISTS man_pages)
  set(out ${PROJECT_BINARY_DIR}/man/${page}.gz)
  add_custom_command(OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_BINARY_DIR}/man
    COMMAND ${GZIP_PROGRAM} -9n -c ${PROJECT_SOURCE_DIR}/docs/man/${page} > ${out}
    DEPENDS ${PROJECT_SOURCE_DIR}/docs/man/${page} VERBATIM)
  list(APPEND man_outputs ${out})
endforeach()
add_custom_target(robian_man_pages ALL DEPENDS ${man_outputs})
install(FILES ${man_outputs} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)

# Qwt for Qt 6: Debian 12 has no package of it, so scripts/setup.sh builds one into /opt; the
# install then carries that library in P/lib/robian (the workbench's RUNPATH is
# $ORIGIN/../lib/robian). Where Qwt is the distribution's, the package depends on it instead.
set(ROBIAN_BUNDLE_QWT OFF)
if(ROBIAN_BUILD_GUI AND Qwt_LIBRARY AND NOT Qwt_LIBRARY MATCHES "^/usr/")
  set(ROBIAN_BUNDLE_QWT ON)
  file(REAL_PATH "${Qwt_LIBRARY}" qwt_real)
  find_program(OBJDUMP_PROGRAM objdump REQUIRED)
  execute_process(COMMAND ${OBJDUMP_PROGRAM} -p "${qwt_real}" OUTPUT_VARIABLE qwt_headers)
  string(REGEX MATCH "SONAME +([^\n ]+)" _ "${qwt_headers}")
  set(qwt_soname "${CMAKE_MATCH_1}")
  if(NOT qwt_soname)
    message(FATAL_ERROR "cannot read the SONAME of ${qwt_real}")
  endif()
  install(FILES "${qwt_real}" DESTINATION ${ROBIAN_PRIVATE_LIBDIR} RENAME "${qwt_soname}")
endif()

# -- The Debian package ------------------------------------------------------------------------
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME robian-workbench)
set(CPACK_PACKAGE_VENDOR "ROBIAN Workbench developers")
set(CPACK_PACKAGE_CONTACT "ROBIAN Workbench developers <robian-workbench@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_HOMEPAGE "https://example.invalid/robian-workbench")
string(CONCAT CPACK_DEBIAN_PACKAGE_DESCRIPTION
       "A continuous-time recurrent neural network learns on-line, by truncated dynamic\n"
       "back-propagation through time, to move the three sliding masses of the ROBIAN\n"
       "biped's torso so that the forces between torso and legs stay near zero while\n"
       "people push the robot. Contains robian (the headless engine and experiment),\n"
       "robian-workbench (the Qt supervision GUI) and robian-board (an emulator of the\n"
       "robot's server board over UDP).")
# Dependencies from the libraries the binaries link, by dpkg-shlibdeps; the private Qwt is found
# in the package's own staging tree.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
if(ROBIAN_BUNDLE_QWT)
  set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS_PRIVATE_DIRS "${Qwt_LIBRARY_DIR}")
endif()
include(CPack)
