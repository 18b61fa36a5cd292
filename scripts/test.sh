#!/usr/bin/env bash
# Sets up, builds and runs every test (C++, Python, headless Blender), then
# runs the renderer's C++ suites again under AddressSanitizer and
# UndefinedBehaviorSanitizer (set SONAR_SKIP_SANITIZERS=1 to skip that pass),
# and fuzzes each input format for a minute (scripts/fuzz.sh; set
# SONAR_SKIP_FUZZ=1 to skip it; the corpus replay is part of ctest's suite).
set -euo pipefail
cd "$(dirname "$0")/.."
SONAR_TEST_PACKAGES=1 scripts/setup.sh
scripts/build.sh -DSONAR_BUILD_TESTS=ON
ctest --test-dir build --output-on-failure -j"$(nproc)" "$@"

if [ "${SONAR_SKIP_SANITIZERS:-0}" != 1 ]; then
  # The stages whose code runs per ray, per pixel or per input byte: the
  # extreme cases, the glTF corruption tests, the pose CSV reader (libcsv),
  # the sonar description's validation, the image formation schemes, the
  # writers.
  stages=(scene gltf sonar trajectory acquisition imaging output render)
  # The fuzz targets' corpus replayed under the sanitizers too.
  fuzz_targets=(gltf_scene pose_csv sonar_description)
  cmake -S . -B build-sanitize -DCMAKE_BUILD_TYPE=Sanitize -DCMAKE_CXX_FLAGS_SANITIZE="-O1" -DSONAR_SANITIZE=ON \
        -DSONAR_BUILD_BENCHMARKS=OFF >/dev/null
  cmake --build build-sanitize -j"$(nproc)" --target sonar-render $(printf 'test_%s ' "${stages[@]}") \
    $(printf 'replay_%s ' "${fuzz_targets[@]}")
  labels=$(IFS='|'; echo "^(${stages[*]}|fuzz)\$")
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir build-sanitize --output-on-failure -j"$(nproc)" -L "$labels"
fi

if [ "${SONAR_SKIP_FUZZ:-0}" != 1 ]; then
  SONAR_FUZZ_SECONDS=${SONAR_FUZZ_SECONDS:-60} scripts/fuzz.sh
fi
