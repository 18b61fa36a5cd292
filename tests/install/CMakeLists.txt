# cmake --install and the .deb of this build folder (label "install").
if(TARGET sonar-render AND TARGET sonar-register)
  add_test(NAME install_and_deb COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_install.sh ${PROJECT_BINARY_DIR})
  set_tests_properties(install_and_deb PROPERTIES LABELS "install" TIMEOUT 600)
endif()
