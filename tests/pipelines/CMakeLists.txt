# The headless recipes of pipelines/: the Fig. 5 scene in Blender, and one dataset end to end.
set(SONAR_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with numpy and Pillow for the Blender-free modules")
find_program(SONAR_BLENDER blender)

if(SONAR_BLENDER)
  add_test(NAME pipelines_fig5_scene
           COMMAND ${SONAR_BLENDER} -b --factory-startup --python-exit-code 1
                   --python ${CMAKE_CURRENT_SOURCE_DIR}/../addon/run_in_blender.py -- test_fig5_blender
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(pipelines_fig5_scene PROPERTIES LABELS "blender;pipelines" TIMEOUT 300)
  if(TARGET sonar-render)
    add_test(NAME pipelines_make_dataset COMMAND ${SONAR_PYTHON} -m unittest -v test_make_dataset
             WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
    set_tests_properties(pipelines_make_dataset PROPERTIES LABELS "blender;pipelines;end_to_end" TIMEOUT 300
                         ENVIRONMENT "SONAR_RENDER=$<TARGET_FILE:sonar-render>")
    # The paper's Fig. 4 (fig4.py --quick): each position sees its object and its shadow where the geometry says.
    add_test(NAME pipelines_fig4_run COMMAND ${SONAR_PYTHON} -m unittest -v test_fig4_run
             WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
    set_tests_properties(pipelines_fig4_run PROPERTIES LABELS "blender;pipelines" TIMEOUT 300
                         ENVIRONMENT "SONAR_RENDER=$<TARGET_FILE:sonar-render>;SONAR_BLENDER=${SONAR_BLENDER}")
    # make_object_dataset.py end to end, twice: the same bytes; whole scenes per split; the card's counts the masks'.
    add_test(NAME pipelines_object_dataset_run COMMAND ${SONAR_PYTHON} -m unittest -v test_object_dataset_run
             WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
    set_tests_properties(pipelines_object_dataset_run PROPERTIES LABELS "blender;pipelines;end_to_end" TIMEOUT 300
                         ENVIRONMENT "SONAR_RENDER=$<TARGET_FILE:sonar-render>;SONAR_BLENDER=${SONAR_BLENDER}")
  endif()
  if(TARGET sonar-render AND TARGET sonar-register)
    # The paper's reproduction in miniature: one dataset, 3 frames (the whole one is not a test: ~10 min).
    add_test(NAME pipelines_reproduce_paper_run COMMAND ${SONAR_PYTHON} -m unittest -v test_reproduce_paper_run
             WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
    set_tests_properties(pipelines_reproduce_paper_run PROPERTIES LABELS "blender;pipelines;end_to_end" TIMEOUT 300
                         ENVIRONMENT "SONAR_RENDER=$<TARGET_FILE:sonar-render>;SONAR_REGISTER=$<TARGET_FILE:sonar-register>")
  endif()
endif()

# Blender-free: the per-dataset noise seeds, seabed_stats.py and image_stats.py on synthetic images (and the
# real pings), the paper's tables, the object dataset's plan, splits and counts.
foreach(_test noise_seed seabed_stats image_stats reproduce_paper object_dataset)
  add_test(NAME pipelines_${_test} COMMAND ${SONAR_PYTHON} -m unittest -v test_${_test}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(pipelines_${_test} PROPERTIES LABELS "python;pipelines" TIMEOUT 120)
endforeach()

# The bundled labelled example (examples/objects) rendered with labels, without Blender: masks, labels files,
# COCO files and the card agree, each frame's aimed object has pixels.
if(TARGET sonar-render)
  add_test(NAME pipelines_object_example COMMAND ${SONAR_PYTHON} -m unittest -v test_object_example
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(pipelines_object_example PROPERTIES LABELS "python;pipelines;labels" TIMEOUT 120
                       ENVIRONMENT "SONAR_RENDER=$<TARGET_FILE:sonar-render>")
endif()

# slurm_render.py: its logic without a cluster, then a real one-node Slurm cluster started by the test
# (needs root, slurm-wlm and munge: skipped otherwise, exit 77).
add_test(NAME pipelines_slurm_render COMMAND ${SONAR_PYTHON} -m unittest -v test_slurm_render
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(pipelines_slurm_render PROPERTIES LABELS "python;pipelines;slurm" TIMEOUT 120)
if(TARGET sonar-render)
  add_test(NAME pipelines_slurm_cluster COMMAND ${SONAR_PYTHON} test_slurm_cluster_run.py
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(pipelines_slurm_cluster PROPERTIES LABELS "pipelines;slurm;end_to_end" TIMEOUT 300
                       SKIP_RETURN_CODE 77 RUN_SERIAL TRUE ENVIRONMENT "SONAR_RENDER=$<TARGET_FILE:sonar-render>")
endif()
