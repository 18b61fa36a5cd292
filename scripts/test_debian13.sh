#!/usr/bin/env bash
# Runs scripts/test.sh (every test, without the sanitizer pass, which the
# host's run does) on Debian 13 ("trixie"), in a root made with debootstrap
# from this machine's Debian mirror. Extra arguments go to
# ctest, as with scripts/test.sh. Needs root (debootstrap, chroot, mounts): run
# as another user, it runs itself again with sudo.
#
# The root holds the base system and the project's packages (scripts/setup.sh
# run inside it). It is kept in $SONAR_ROOTS (default /var/tmp/sonarsim-roots)
# and reused while the suite, the mirror and scripts/setup.sh are the same;
# otherwise it is made anew, under a temporary name renamed into place once
# complete, so an interrupted run never leaves a root that looks ready. The
# checkout (tracked and untracked, not ignored, files) is copied in fresh for
# every run, and built and tested there from scratch.
#
# Environment: SONAR_DEBIAN_SUITE (default trixie), SONAR_DEBIAN_MIRROR
# (default: the URI this machine's apt sources use for Debian), SONAR_ROOTS.
set -euo pipefail
cd "$(dirname "$0")/.."
# debootstrap, chroot and the mounts need root: as another user, run again
# under sudo (as scripts/setup.sh installs with it).
if [ "$(id -u)" -ne 0 ]; then exec sudo --preserve-env=SONAR_DEBIAN_SUITE,SONAR_DEBIAN_MIRROR,SONAR_ROOTS "$0" "$@"; fi

suite=${SONAR_DEBIAN_SUITE:-trixie}
roots=${SONAR_ROOTS:-/var/tmp/sonarsim-roots}

# The Debian archive apt uses here: a deb822 "URIs:" or a one-line "deb" entry
# whose suite has no "-security" or "-updates" part.
debian_mirror() {
  local files=(/etc/apt/sources.list /etc/apt/sources.list.d/*.list /etc/apt/sources.list.d/*.sources)
  local f uri
  for f in "${files[@]}"; do
    [ -r "$f" ] || continue
    uri=$(awk '
      /^[[:space:]]*#/ { next }
      /^URIs:/ { uri = $2 }
      /^Suites:/ { for (i = 2; i <= NF; i++) if ($i !~ /-/ && uri ~ /\/debian\/?$/) { print uri; exit } }
      $1 == "deb" { u = $2; if ($2 ~ /^\[/) { for (i = 2; i <= NF && $i !~ /\]$/; i++); u = $(i + 1); s = $(i + 2) } else s = $3;
                    if (s !~ /-/ && u ~ /\/debian\/?$/) { print u; exit } }' "$f")
    if [ -n "$uri" ]; then echo "$uri"; return; fi
  done
  echo "test_debian13.sh: error: no Debian mirror in /etc/apt/sources.list*; set SONAR_DEBIAN_MIRROR" >&2
  return 1
}
mirror=${SONAR_DEBIAN_MIRROR:-$(debian_mirror)}

# Runs a command in root $1 with /proc, /sys, /dev and a fresh /dev/shm
# mounted; the mounts live in a mount namespace of their own and vanish with
# it, however the command ends.
in_root() {
  local root=$1
  shift
  cp /etc/resolv.conf "$root/etc/resolv.conf" 2>/dev/null || true
  unshare --mount --propagation private -- /bin/sh -euc '
    root=$1; shift
    mount -t proc proc "$root/proc"
    mount --rbind /sys "$root/sys"
    mount --rbind /dev "$root/dev"
    mount -t tmpfs -o mode=1777 shm "$root/dev/shm"
    exec chroot "$root" /usr/bin/env -i HOME=/root TERM="${TERM:-dumb}" LANG=C.UTF-8 \
      PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin CI="${CI:-}" "$@"' sh "$root" "$@"
}

key=$( { echo "$suite $mirror"; cat scripts/setup.sh; } | sha256sum | cut -c1-16)
root=$roots/$suite
if [ "$(cat "$root/.sonarsim-root" 2>/dev/null)" != "$key" ]; then
  command -v debootstrap >/dev/null || { echo "test_debian13.sh: error: debootstrap is not installed" >&2; exit 1; }
  echo "test_debian13.sh: making a Debian $suite root from $mirror in $root"
  mkdir -p "$roots"
  rm -rf "$root.new"
  start=$SECONDS
  debootstrap --variant=minbase "$suite" "$root.new" "$mirror" >"$roots/$suite.debootstrap.log" 2>&1 ||
    { tail -20 "$roots/$suite.debootstrap.log" >&2; exit 1; }
  echo "test_debian13.sh: base system in $((SECONDS - start)) s"
  mkdir -p "$root.new/opt/sonarsim-setup"
  cp scripts/setup.sh "$root.new/opt/sonarsim-setup/"
  in_root "$root.new" /usr/bin/env SONAR_TEST_PACKAGES=1 /opt/sonarsim-setup/setup.sh
  in_root "$root.new" apt-get clean
  echo "$key" >"$root.new/.sonarsim-root"
  rm -rf "$root"
  mv "$root.new" "$root"
  echo "test_debian13.sh: root ready in $((SECONDS - start)) s"
fi

# The checkout, copied in fresh.
work=/work/sonarsim
rm -rf "${root:?}$work"
mkdir -p "$root$work"
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  git ls-files -z --cached --others --exclude-standard | tar --null --ignore-failed-read -T - -cf - 2>/dev/null |
    tar -xf - -C "$root$work"
else  # a checkout without git (an unpacked archive): all but the build and output folders
  tar --exclude='./.git' --exclude='./build*' --exclude='./out' -cf - . | tar -xf - -C "$root$work"
fi
start=$SECONDS
status=0
# The sanitizer pass and the fuzz run are the host's (scripts/test.sh): they
# check the project's code, not the platform, and would double this run's
# time (the fuzz targets' corpus replay is part of the suite and runs here).
in_root "$root" /usr/bin/env SONAR_SKIP_SANITIZERS=1 SONAR_SKIP_FUZZ=1 /bin/bash -c 'cd "$1" && shift && scripts/test.sh "$@"' bash \
  "$work" "$@" || status=$?
echo "test_debian13.sh: Debian $suite build and tests in $((SECONDS - start)) s (exit $status)"
[ $status = 0 ] || exit $status

# The same frames rendered by this machine's build (scripts/test.sh's) and by
# the root's, e.g. Embree 3 against Embree 4: within the cross-ISA tolerance.
if [ -x build/renderer/sonar-render ]; then
  compare=$root/tmp/sonarsim-compare
  rm -rf "$compare" && mkdir -p "$compare"
  render_args=(--input examples/default --sonar didson300 --frames 0:20 --exr -q)
  build/renderer/sonar-render "${render_args[@]}" --out "$compare/host"
  in_root "$root" /bin/bash -c 'cd "$1" && shift && build/renderer/sonar-render "$@"' bash "$work" \
    "${render_args[@]}" --out /tmp/sonarsim-compare/root
  /usr/bin/python3 scripts/compare_renders.py "$compare/host" "$compare/root"
  rm -rf "$compare"
else
  echo "test_debian13.sh: no build/renderer/sonar-render here (run scripts/test.sh first): renders not compared"
fi

# The .deb made there, installed with apt as a user would, renders the
# installed example as the build folder's sonar-render does; then removed,
# so the kept root stays as setup.sh made it.
in_root "$root" /bin/bash -euc '
  cd "$1"
  trap "apt-get purge -y -qq sonarsim >/dev/null 2>&1 || true" EXIT
  rm -rf /tmp/sonarsim-deb && cpack --config build/CPackConfig.cmake -B /tmp/sonarsim-deb >/dev/null
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq /tmp/sonarsim-deb/sonarsim_*.deb >/dev/null
  example=/usr/share/sonarsim/examples/default
  /usr/bin/sonar-render --scene $example/scene.gltf --poses $example/poses.csv --sonar didson300 --frames 0:2 -q \
    --out /tmp/sonarsim-deb/installed
  build/renderer/sonar-render --scene $example/scene.gltf --poses $example/poses.csv --sonar didson300 --frames 0:2 -q \
    --out /tmp/sonarsim-deb/built
  for f in frame_000000.png frame_000001.png; do cmp /tmp/sonarsim-deb/installed/$f /tmp/sonarsim-deb/built/$f; done
  dpkg-query -W -f="\${Package} \${Version}: Depends \${Depends}\n" sonarsim
  echo "test_debian13.sh: the .deb installs with apt and renders the example alike"' bash "$work"
