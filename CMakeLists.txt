cmake_minimum_required(VERSION 3.20)
project(sonarsim VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SONAR_BUILD_TESTS "Build the GoogleTest suites" ON)
option(SONAR_BUILD_BENCHMARKS "Build the Google Benchmark target" ON)
option(SONAR_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SONAR_BUILD_FUZZERS "Build the libFuzzer fuzz targets (tests/fuzz/; clang), everything instrumented with ASan and UBSan" OFF)

if(SONAR_SANITIZE)
  # float-cast-overflow (a NaN or out-of-range float cast to an integer) is
  # not part of GCC's "undefined" group.
  add_compile_options(-fsanitize=address,undefined,float-cast-overflow -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined,float-cast-overflow)
  add_link_options(-fsanitize=address,undefined,float-cast-overflow)
endif()
if(SONAR_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SONAR_BUILD_FUZZERS needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++ (scripts/fuzz.sh)")
  endif()
  # Coverage feedback for libFuzzer in every library of the project, not
  # only in the fuzz targets' own files.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined,float-cast-overflow -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined,float-cast-overflow)
  add_link_options(-fsanitize=address,undefined,float-cast-overflow)
endif()
# Nothing here reads errno after a math call or traps on floating-point
# exceptions. Without these flags every sqrt carries a branch into libm for
# negative arguments, and selections between floats stay branches, which
# keeps loops such as the noise draws and texture lookups from vectorising.
# (Floating-point results are not affected: these are not fast-math flags.)
# Hot loops also get clones for AVX2 and AVX-512 (x86-64-v4) chosen at run
# time; -ffp-contract=off keeps a*b+c from becoming one fused, differently
# rounded instruction in the clones whose ISA has FMA, so that every clone
# gives the same bits as the baseline code and datasets do not depend on the
# machine that rendered them.
add_compile_options(-fno-math-errno -fno-trapping-math -ffp-contract=off)

# Every dependency is a Debian 12 or Debian 13 package (scripts/setup.sh
# installs them). Embree: 4 (Debian 13) or 3 (Debian 12); common/embree.h
# covers where their APIs differ.
find_package(embree 4 QUIET)
if(NOT embree_FOUND)
  find_package(embree 3 REQUIRED)
endif()
string(REGEX MATCH "^[0-9]+" SONAR_EMBREE_MAJOR "${embree_VERSION}")
message(STATUS "Embree ${embree_VERSION}")
find_package(TinyGLTF REQUIRED)
find_package(OpenImageIO REQUIRED)
# Debian's OpenImageIO config lists /usr/include/opencv4 even when OpenCV's
# headers are not installed (we use none of them): keep only existing paths.
get_target_property(_oiio_inc OpenImageIO::OpenImageIO INTERFACE_INCLUDE_DIRECTORIES)
set(_oiio_inc_ok "")
foreach(_d ${_oiio_inc})
  if(EXISTS "${_d}")
    list(APPEND _oiio_inc_ok "${_d}")
  endif()
endforeach()
set_target_properties(OpenImageIO::OpenImageIO PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_oiio_inc_ok}")
find_package(OpenEXR REQUIRED)
find_package(Imath REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(PNG REQUIRED)
find_package(Threads REQUIRED)
# libcsv (libcsv-dev) ships neither a CMake config nor a pkg-config file.
find_path(LIBCSV_INCLUDE_DIR csv.h)
find_library(LIBCSV_LIBRARY csv)
if(NOT LIBCSV_INCLUDE_DIR OR NOT LIBCSV_LIBRARY)
  message(FATAL_ERROR "libcsv not found: install Debian's libcsv-dev (scripts/setup.sh does)")
endif()
add_library(libcsv::libcsv UNKNOWN IMPORTED)
set_target_properties(libcsv::libcsv PROPERTIES IMPORTED_LOCATION "${LIBCSV_LIBRARY}"
                                                INTERFACE_INCLUDE_DIRECTORIES "${LIBCSV_INCLUDE_DIR}")

include(GNUInstallDirs)
# The presets: the source tree's for programs run from the build folder, the
# installed ones (this path from the program's folder) once installed.
set(SONAR_PRESET_DIR "${CMAKE_CURRENT_SOURCE_DIR}/renderer/presets")
file(RELATIVE_PATH SONAR_INSTALLED_PRESET_DIR "${CMAKE_INSTALL_FULL_BINDIR}"
     "${CMAKE_INSTALL_FULL_DATADIR}/sonarsim/presets")
# The class catalogue of the labels, found the same way.
set(SONAR_CLASSES_FILE "${CMAKE_CURRENT_SOURCE_DIR}/renderer/classes/sonar_classes.json")
file(RELATIVE_PATH SONAR_INSTALLED_CLASSES_FILE "${CMAKE_INSTALL_FULL_BINDIR}"
     "${CMAKE_INSTALL_FULL_DATADIR}/sonarsim/classes.json")

add_subdirectory(renderer)
add_subdirectory(registration)
include(cmake/install.cmake)

if(SONAR_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(SONAR_BUILD_TESTS OR SONAR_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
