# The Blender add-on: its Blender-free core with plain Python, the rest inside headless Blender.
set(SONAR_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with numpy and Pillow for the Blender-free modules")
find_program(SONAR_BLENDER blender)

add_test(NAME addon_core COMMAND ${SONAR_PYTHON} -m unittest -v test_core
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(addon_core PROPERTIES LABELS "python;addon" TIMEOUT 60)
# The object library's meshes against closed forms (watertight, volumes, extents, placement).
add_test(NAME addon_objects COMMAND ${SONAR_PYTHON} -m unittest -v test_objects
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(addon_objects PROPERTIES LABELS "python;addon" TIMEOUT 60)

if(SONAR_BLENDER)
  set(_blender_run ${SONAR_BLENDER} -b --factory-startup --python-exit-code 1
      --python ${CMAKE_CURRENT_SOURCE_DIR}/run_in_blender.py --)
  add_test(NAME addon_blender COMMAND ${_blender_run} test_addon_blender
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(addon_blender PROPERTIES LABELS "blender;addon" TIMEOUT 300)
  # The object library in Blender: Add > Sonar Object, api.add_object, classes in the glTF node's extras.
  add_test(NAME addon_objects_blender COMMAND ${_blender_run} test_objects_blender
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(addon_objects_blender PROPERTIES LABELS "blender;addon;objects" TIMEOUT 300)
  if(TARGET sonar-render)
    # Blender -> glTF -> sonar-render, checked against closed forms.
    add_test(NAME addon_end_to_end COMMAND ${_blender_run} test_end_to_end
             WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
    set_tests_properties(addon_end_to_end PROPERTIES LABELS "blender;addon;end_to_end" TIMEOUT 300
                         ENVIRONMENT "SONAR_RENDER=$<TARGET_FILE:sonar-render>")
  endif()
else()
  message(STATUS "blender not found: the add-on's Blender tests are skipped")
endif()
