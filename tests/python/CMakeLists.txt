# The sonarsim Python package (python/): its geometry and readers, its offline install, its labels (RLE, masks,
# COCO, torch detection view, contact sheet), and agreement with sonar-render on rendered scenes.
set(SONAR_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with numpy and Pillow for the Blender-free modules")

set(_tests sonarsim install labels)
if(TARGET sonar-render)
  list(APPEND _tests renderer_agreement)
endif()
foreach(_test ${_tests})
  add_test(NAME python_${_test} COMMAND ${SONAR_PYTHON} -m unittest -v test_${_test}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(python_${_test} PROPERTIES LABELS "python" TIMEOUT 300)
endforeach()
if(TARGET sonar-render)
  # test_labels renders a scene with classes when it is given the renderer (RendererLabels), else skips that part.
  set_tests_properties(python_renderer_agreement python_labels PROPERTIES
                       ENVIRONMENT "SONAR_RENDER=$<TARGET_FILE:sonar-render>")
endif()
