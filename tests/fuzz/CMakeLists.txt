# Fuzz targets, one per input format (fuzz_target.h): glTF/GLB scenes, pose
# CSVs, sonar descriptions. Each is built
# - with the tests: as replay_<target>, which ctest runs on the seed corpus
#   (corpus/<target>/) and the reproducers of past findings, each with its
#   expected outcome (regressions/<target>/NAME + NAME.expect);
# - with SONAR_BUILD_FUZZERS=ON (clang): as the libFuzzer binary
#   fuzz_<target>, instrumented with ASan and UBSan (scripts/fuzz.sh).
set(_fuzz_targets gltf_scene pose_csv sonar_description)

add_library(sonar_fuzz_support STATIC fuzz_support.cpp)
target_link_libraries(sonar_fuzz_support PUBLIC sonar_common)
target_include_directories(sonar_fuzz_support PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_compile_options(sonar_fuzz_support PRIVATE -Wall -Wextra)

foreach(_t ${_fuzz_targets})
  set(_variants "")
  if(SONAR_BUILD_FUZZERS)
    list(APPEND _variants fuzz)
  endif()
  if(SONAR_BUILD_TESTS)
    list(APPEND _variants replay)
  endif()
  foreach(_v ${_variants})
    add_executable(${_v}_${_t} ${_t}_fuzz.cpp ${_v}_main.cpp)
    target_link_libraries(${_v}_${_t} PRIVATE sonar_fuzz_support sonar_render)
    target_compile_options(${_v}_${_t} PRIVATE -Wall -Wextra)
  endforeach()
  if(SONAR_BUILD_FUZZERS)
    target_link_options(fuzz_${_t} PRIVATE -fsanitize=fuzzer)
  endif()
  if(SONAR_BUILD_TESTS)
    add_test(NAME fuzz_corpus_${_t}
             COMMAND replay_${_t} "${CMAKE_CURRENT_SOURCE_DIR}/corpus/${_t}" "${CMAKE_CURRENT_SOURCE_DIR}/regressions/${_t}")
    set_tests_properties(fuzz_corpus_${_t} PROPERTIES LABELS fuzz)
  endif()
endforeach()
