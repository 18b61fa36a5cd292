# `cmake --install` and the .deb (CPack): the programs, the presets, the
# bundled example, the Blender add-on's zip, and the sonarsim (datasets) and
# textures Python packages.
#
#   PREFIX/bin/sonar-render, sonar-register
#   PREFIX/share/sonarsim/presets/        found by the programs beside them (../share/sonarsim/presets)
#   PREFIX/share/sonarsim/classes.json    the labels' class catalogue, found the same way
#   PREFIX/share/sonarsim/examples/default/
#   PREFIX/share/sonarsim/blender/sonar_sim.zip   records PREFIX/bin/sonar-render for the add-on
#   PREFIX/lib/python3/dist-packages/sonarsim/   (import sonarsim: datasets, poses, sonar descriptions)
#   PREFIX/lib/python3/dist-packages/textures/   (python3 -m textures; reads sonar descriptions through sonarsim)
#
# The .deb (prefix /usr): `cpack` in the build folder. Its library dependencies come from
# dpkg-shlibdeps, so a package built on Debian 12 depends on Debian 12's
# libraries (Embree 3) and one built on Debian 13 on Debian 13's (Embree 4).
set(SONAR_DATA_DIR "${CMAKE_INSTALL_DATADIR}/sonarsim")
set(SONAR_PYTHON_DIR "lib/python3/dist-packages" CACHE STRING
    "Where the sonarsim and textures Python packages are installed, relative to the prefix (Debian's layout)")
set(SONAR_PYTHON_EXE /usr/bin/python3 CACHE FILEPATH "Python that builds the add-on's zip")

foreach(_program sonar-render sonar-register)
  if(TARGET ${_program})
    install(TARGETS ${_program} RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}")
  endif()
endforeach()
install(DIRECTORY renderer/presets/ DESTINATION "${SONAR_DATA_DIR}/presets")
install(FILES renderer/classes/sonar_classes.json DESTINATION "${SONAR_DATA_DIR}" RENAME classes.json)
install(DIRECTORY examples/default DESTINATION "${SONAR_DATA_DIR}/examples" PATTERN "*.py" EXCLUDE)
install(DIRECTORY textures python/sonarsim DESTINATION "${SONAR_PYTHON_DIR}"
        PATTERN "__pycache__" EXCLUDE PATTERN "*.pyc" EXCLUDE)

# The add-on's zip is made at install time, so that it records where this
# install put sonar-render, whatever the prefix (cmake --install --prefix,
# or the .deb's /usr).
install(CODE "
  set(_root \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}\")
  execute_process(COMMAND \"${SONAR_PYTHON_EXE}\" \"${PROJECT_SOURCE_DIR}/blender_addon/build_zip.py\"
                          --out \"\${_root}/${SONAR_DATA_DIR}/blender/sonar_sim.zip\"
                          --renderer \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}/sonar-render\"
                  OUTPUT_QUIET RESULT_VARIABLE _status)
  if(NOT _status EQUAL 0)
    message(FATAL_ERROR \"build_zip.py failed (\${_status})\")
  endif()
  message(STATUS \"Installing: \${_root}/${SONAR_DATA_DIR}/blender/sonar_sim.zip\")")

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME sonarsim)
set(CPACK_PACKAGE_VENDOR sonarsim)
set(CPACK_PACKAGE_CONTACT "sonarsim developers <sonarsim@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Forward-looking imaging sonar simulator (sonar-render, sonar-register, Blender add-on)")
set(CPACK_SET_DESTDIR ON)  # installs with CMAKE_INSTALL_PREFIX=/usr (DESTDIR staging), as the zip must record
set(CPACK_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# What the Python parts need; Blender only for the add-on.
set(CPACK_DEBIAN_PACKAGE_DEPENDS "python3, python3-numpy, python3-pil")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "blender")
include(CPack)
