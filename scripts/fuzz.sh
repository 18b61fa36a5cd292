#!/usr/bin/env bash
# Builds the fuzz targets (tests/fuzz/) with clang, libFuzzer, ASan and UBSan
# into ./build-fuzz and fuzzes each for a bounded time, starting from the
# seed corpus and the reproducers of past findings. Fails on any finding
# (crash, sanitizer report, escaped exception, broken invariant, hang, out of
# memory) and prints the reproducer's path.
#
#   scripts/fuzz.sh                    # every target, SONAR_FUZZ_SECONDS (default 60) each
#   SONAR_FUZZ_SECONDS=1800 nice -n 19 scripts/fuzz.sh gltf_scene    # one target, longer
#
# What a run found that the seeds did not cover is kept in
# build-fuzz/corpus/<target>/ (and reused by the next run); findings go to
# build-fuzz/findings/<target>/.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${SONAR_FUZZ_SECONDS:-60}
all=(gltf_scene pose_csv sonar_description)
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=("${all[@]}")
# The largest input tried per target: scenes carry their buffers and images.
declare -A max_len=([gltf_scene]=65536 [pose_csv]=4096 [sonar_description]=8192)

CC=${CC:-clang} CXX=${CXX:-clang++} cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=Fuzz -DCMAKE_CXX_FLAGS_FUZZ="-O1 -g" \
  -DSONAR_BUILD_FUZZERS=ON -DSONAR_BUILD_TESTS=OFF -DSONAR_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build build-fuzz -j"$(nproc)" --target $(printf 'fuzz_%s ' "${targets[@]}")

failed=0
for t in "${targets[@]}"; do
  [ -n "${max_len[$t]:-}" ] || { echo "fuzz.sh: error: no fuzz target '$t' (there are: ${all[*]})" >&2; exit 1; }
  corpus=build-fuzz/corpus/$t findings=build-fuzz/findings/$t log=build-fuzz/fuzz_$t.log
  mkdir -p "$corpus" "$findings"
  stamp=build-fuzz/findings/.started_$t
  touch "$stamp"
  echo "fuzz.sh: $t for ${seconds} s (log: $log)"
  # New inputs go to the first folder; the repository's seeds are only read.
  if ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
     build-fuzz/tests/fuzz/fuzz_"$t" -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=60 \
       -max_len="${max_len[$t]}" -dict=tests/fuzz/dict/"$t".dict -artifact_prefix="$findings"/ \
       -print_final_stats=1 "$corpus" tests/fuzz/corpus/"$t" tests/fuzz/regressions/"$t" >"$log" 2>&1; then
    grep -E '^stat::(number_of_executed_units|average_exec_per_sec|new_units_added|peak_rss_mb)' "$log" | tr '\n' ' '
    echo
  else
    failed=1
    grep -E 'ERROR|SUMMARY|fuzz invariant|terminate|Test unit written' "$log" | head -20 >&2 || true
    # This run's findings (slow-unit-* files are notes, not findings).
    find "$findings" -type f -newer "$stamp" ! -name 'slow-unit-*' | while read -r f; do
      echo "fuzz.sh: $t: finding $f (reproduce: build-fuzz/tests/fuzz/fuzz_$t $f)" >&2
    done
  fi
done
exit "$failed"
