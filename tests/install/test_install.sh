#!/usr/bin/env bash
# The install (cmake --install) and the .deb (cpack) of a build folder:
#   - the programs run from the prefix and read the installed presets (a preset
#     added there is listed) and class catalogue (--labels takes its classes),
#     and render the installed example exactly as the
#     build folder's sonar-render does;
#   - the add-on's zip is 0644 and records the installed sonar-render;
#   - python3 -m textures runs from the installed package and finds the presets
#     (read through the installed sonarsim), and sonarsim reads what the
#     installed sonar-render writes;
#   - the .deb declares its dependencies, they resolve against this system's
#     archive (apt-get --simulate), and its files, unpacked, render the example
#     alike. (scripts/test_debian13.sh also installs it with apt in Debian 13.)
# Usage: test_install.sh BUILD_DIR
set -euo pipefail
build=$(cd "$1" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
unset SONAR_PRESET_DIR SONAR_CLASSES_FILE SONAR_RENDER
# The sonar-render that add-on zip $1 records.
recorded_renderer() {
  /usr/bin/python3 -c 'import json, sys, zipfile; print(json.loads(zipfile.ZipFile(sys.argv[1]).read("sonar_sim/installed.json"))["sonar_render"])' "$1"
}

prefix=$tmp/prefix
cmake --install "$build" --prefix "$prefix" >"$tmp/install.log" || { cat "$tmp/install.log"; fail "cmake --install"; }
for f in bin/sonar-render bin/sonar-register share/sonarsim/presets/didson300.json share/sonarsim/classes.json \
         share/sonarsim/examples/default/scene.gltf share/sonarsim/blender/sonar_sim.zip \
         lib/python3/dist-packages/textures/__init__.py lib/python3/dist-packages/sonarsim/__init__.py \
         lib/python3/dist-packages/sonarsim/sonar_description.schema.json; do
  [ -e "$prefix/$f" ] || fail "not installed: $f"
done

# The installed presets, not the source tree's.
sed 's/"name": *"[^"]*"/"name": "Installed only"/' "$prefix/share/sonarsim/presets/didson300.json" \
  >"$prefix/share/sonarsim/presets/zz_installed_only.json"
"$prefix/bin/sonar-render" --list-presets | grep -q zz_installed_only || fail "installed presets not read"
rm "$prefix/share/sonarsim/presets/zz_installed_only.json"

# The installed class catalogue, not the source tree's: a scene whose class only it has renders with --labels.
src=$(cd "$(dirname "$0")/../.." && pwd)
cmp -s "$prefix/share/sonarsim/classes.json" "$src/renderer/classes/sonar_classes.json" ||
  fail "share/sonarsim/classes.json is not renderer/classes/sonar_classes.json"
sed -i 's/"barrel"/"installed_only"/' "$prefix/share/sonarsim/classes.json"
mkdir "$tmp/classed"
cp "$prefix/share/sonarsim/examples/default/"* "$tmp/classed/"
/usr/bin/python3 -c 'import json, sys; p = sys.argv[1]; d = json.load(open(p))
d["nodes"][1]["extras"] = {"sonar_class": "installed_only"}; json.dump(d, open(p, "w"))' "$tmp/classed/scene.gltf"
"$prefix/bin/sonar-render" --input "$tmp/classed" --sonar didson300 --frames 0:1 --labels --out "$tmp/labelled" -q ||
  fail "installed class catalogue not read"
[ -e "$tmp/labelled/labels_000000.json" ] || fail "--labels wrote no labels"

# Renders frames 0-2 of the example under $1 with renderer $2 into $3.
render() {
  local example=$1/share/sonarsim/examples/default
  (cd "$tmp" && "$2" --scene "$example/scene.gltf" --poses "$example/poses.csv" --sonar didson300 \
     --frames 0:2 --out "$3" -q) || fail "$2 did not render"
}
render "$prefix" "$build/renderer/sonar-render" "$tmp/ref"
render "$prefix" "$prefix/bin/sonar-render" "$tmp/installed"
for f in frame_000000.png frame_000001.png; do
  cmp -s "$tmp/ref/$f" "$tmp/installed/$f" || fail "installed sonar-render: $f differs"
done

zip=$prefix/share/sonarsim/blender/sonar_sim.zip
[ "$(stat -c %a "$zip")" = 644 ] || fail "zip mode $(stat -c %a "$zip")"
recorded=$(recorded_renderer "$zip")
[ "$recorded" = "$prefix/bin/sonar-render" ] || fail "zip records $recorded"

(cd "$tmp" && PYTHONPATH=$prefix/lib/python3/dist-packages /usr/bin/python3 -m textures scale --sonar didson300 --range 2.92 \
   >"$tmp/scale.json") || fail "python3 -m textures from the install"
grep -q '"' "$tmp/scale.json" || fail "python3 -m textures printed nothing"
# The installed sonarsim (not the checkout's) reads the installed renderer's dataset.
(cd "$tmp" && PYTHONPATH=$prefix/lib/python3/dist-packages /usr/bin/python3 -c '
import sys, sonarsim
assert sonarsim.__file__.startswith(sys.argv[1]), sonarsim.__file__
ds = sonarsim.Dataset(sys.argv[2])
assert len(ds) == 2 and ds[1].polar.shape == (ds.sonar["range_bins"], ds.sonar["beams"]), (len(ds), ds[1].polar.shape)
' "$prefix/lib/python3/dist-packages" "$tmp/installed") || fail "the installed sonarsim does not read the installed renderer's frames"

# The .deb.
(cd "$tmp" && cpack --config "$build/CPackConfig.cmake" -B "$tmp/pkg" >"$tmp/cpack.log" 2>&1) ||
  { cat "$tmp/cpack.log"; fail "cpack"; }
deb=$(ls "$tmp"/pkg/sonarsim_*.deb)
depends=$(dpkg-deb -f "$deb" Depends)
echo "Depends: $depends"
for d in libembree libtbb libopenexr libpng python3-numpy; do
  grep -q "$d" <<<"$depends" || fail "the .deb does not depend on $d"
done
apt-get install --simulate -o Debug::NoLocking=1 "$deb" >"$tmp/apt.log" 2>&1 || { cat "$tmp/apt.log"; fail "dependencies do not resolve"; }
dpkg-deb -x "$deb" "$tmp/root"
[ "$(recorded_renderer "$tmp/root/usr/share/sonarsim/blender/sonar_sim.zip")" = /usr/bin/sonar-render ] ||
  fail "the .deb's zip does not record /usr/bin/sonar-render"
render "$tmp/root/usr" "$tmp/root/usr/bin/sonar-render" "$tmp/deb"
for f in frame_000000.png frame_000001.png; do
  cmp -s "$tmp/ref/$f" "$tmp/deb/$f" || fail "the .deb's sonar-render: $f differs"
done
echo "install and .deb: OK ($(basename "$deb"))"
