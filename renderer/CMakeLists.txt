# One static library per stage of the pipeline; the folders read in the order
# data flows: glTF + CSV -> scene/trajectory -> rays -> layers -> images -> files.
function(sonar_stage name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  file(GLOB _src CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/${name}/*.cpp")
  if(NOT _src)  # a stage with headers only still gets a library target
    set(_src "${CMAKE_CURRENT_BINARY_DIR}/sonar_${name}_empty.cpp")
    file(WRITE "${_src}" "")
  endif()
  add_library(sonar_${name} STATIC ${_src})
  target_include_directories(sonar_${name} PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/src")
  target_link_libraries(sonar_${name} PUBLIC ${ARG_DEPS})
  target_compile_options(sonar_${name} PRIVATE -Wall -Wextra)
endfunction()

sonar_stage(common      DEPS Threads::Threads)
sonar_stage(scene       DEPS sonar_common Imath::Imath)
sonar_stage(gltf        DEPS sonar_scene TinyGLTF::TinyGLTF stb nlohmann_json::nlohmann_json)
target_include_directories(sonar_gltf PRIVATE /usr/include/stb)
sonar_stage(sonar       DEPS sonar_common nlohmann_json::nlohmann_json)
target_compile_definitions(sonar_sonar PUBLIC SONAR_PRESET_DIR="${SONAR_PRESET_DIR}"
                                   PRIVATE SONAR_INSTALLED_PRESET_DIR="${SONAR_INSTALLED_PRESET_DIR}")
sonar_stage(trajectory  DEPS sonar_common Imath::Imath libcsv::libcsv)
sonar_stage(acquisition DEPS sonar_scene sonar_sonar sonar_trajectory embree TBB::tbb)
target_compile_definitions(sonar_acquisition PUBLIC SONAR_EMBREE_MAJOR=${SONAR_EMBREE_MAJOR})
sonar_stage(imaging     DEPS sonar_acquisition sonar_sonar)
sonar_stage(labels      DEPS sonar_imaging nlohmann_json::nlohmann_json)
target_compile_definitions(sonar_labels PRIVATE SONAR_CLASSES_FILE="${SONAR_CLASSES_FILE}"
                                                SONAR_INSTALLED_CLASSES_FILE="${SONAR_INSTALLED_CLASSES_FILE}")
sonar_stage(output      DEPS sonar_imaging PNG::PNG OpenImageIO::OpenImageIO OpenEXR::OpenEXR nlohmann_json::nlohmann_json)
sonar_stage(render      DEPS sonar_gltf sonar_trajectory sonar_acquisition sonar_imaging sonar_labels sonar_output
                             TBB::tbb)
target_compile_definitions(sonar_render PUBLIC SONAR_VERSION="${PROJECT_VERSION}")

if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/app/main.cpp")
  file(GLOB _app_src CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/app/*.cpp")
  add_executable(sonar-render ${_app_src})
  target_link_libraries(sonar-render PRIVATE sonar_render CLI11::CLI11)
endif()

if(SONAR_BUILD_BENCHMARKS AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/bench/render_benchmark.cpp")
  find_package(benchmark REQUIRED)
  add_executable(sonar-bench bench/render_benchmark.cpp)
  target_link_libraries(sonar-bench PRIVATE sonar_render benchmark::benchmark)
  target_compile_definitions(sonar-bench PRIVATE SONAR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# The error-against-run-time study (docs/) and its tools.
if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/study/CMakeLists.txt")
  add_subdirectory(study)
endif()
