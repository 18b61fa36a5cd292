#!/usr/bin/env bash
# The cost of --labels: the bundled example (examples/default) with its objects
# given classes, rendered with the didson300 preset with and without --labels,
# the two runs interleaved, RUNS times each; prints each run's CPU time (user +
# system, from /usr/bin/time) and the medians' ratio. Ratios only: the machine
# may be shared. With --compare OLD, each round runs the binary OLD the same
# two ways too (e.g. a build from before a change), interleaved with the others.
#
#   scripts/bench_labels.sh [--fan] [--runs N] [--frames A:B] [--binary PATH] [--compare OLD]
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
binary="$root/build/renderer/sonar-render"
runs=5
extra=()
frames=()
old=""
while [ $# -gt 0 ]; do
  case "$1" in
    --fan) extra+=(--fan); shift ;;
    --runs) runs=$2; shift 2 ;;
    --frames) frames=(--frames "$2"); shift 2 ;;
    --binary) binary=$2; shift 2 ;;
    --compare) old=$2; shift 2 ;;
    *) echo "bench_labels.sh: unknown option $1" >&2; exit 2 ;;
  esac
done

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# The example's objects (every node but the seabed) get a class of the catalogue.
cp -r "$root/examples/default" "$work/scene"
/usr/bin/python3 - "$work/scene/scene.gltf" <<'PY'
import json, sys
path = sys.argv[1]
with open(path) as f:
    gltf = json.load(f)
classes = ["barrel", "cannon", "boat", "tyre", "rock", "box"]
for i, node in enumerate(gltf["nodes"]):
    if node.get("name") != "seabed":
        node.setdefault("extras", {})["sonar_class"] = classes[i % len(classes)]
with open(path, "w") as f:
    json.dump(gltf, f)
PY

cpu_of() {  # runs the binary $1 with the options that follow, prints its CPU seconds
  local program=$1 out="$work/out"
  shift
  rm -rf "$out"
  /usr/bin/time -f "%U %S" -o "$work/time" "$program" --input "$work/scene" --sonar didson300 \
    --out "$out" "${frames[@]}" "${extra[@]}" "$@" > /dev/null
  awk '{printf "%.2f\n", $1 + $2}' "$work/time"
}

median() { printf '%s\n' "$@" | sort -g | awk '{v[NR] = $1} END {print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2}'; }
ratio() { awk -v a="$1" -v b="$2" 'BEGIN {printf "%.2f", a / b}'; }

echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)"
plain=()
labelled=()
old_plain=()
old_labelled=()
for ((i = 1; i <= runs; ++i)); do
  plain+=("$(cpu_of "$binary")")
  labelled+=("$(cpu_of "$binary" --labels)")
  echo "run $i: without labels ${plain[-1]} s, with --labels ${labelled[-1]} s"
  if [ -n "$old" ]; then
    old_plain+=("$(cpu_of "$old")")
    old_labelled+=("$(cpu_of "$old" --labels)")
    echo "run $i ($old): without labels ${old_plain[-1]} s, with --labels ${old_labelled[-1]} s"
  fi
done
m0=$(median "${plain[@]}")
m1=$(median "${labelled[@]}")
echo "medians: without labels $m0 s, with --labels $m1 s, ratio $(ratio "$m1" "$m0")"
if [ -n "$old" ]; then
  o0=$(median "${old_plain[@]}")
  o1=$(median "${old_labelled[@]}")
  echo "medians ($old): without labels $o0 s, with --labels $o1 s, ratio $(ratio "$o1" "$o0")"
fi
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)"
