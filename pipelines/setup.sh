#!/usr/bin/env bash
# setup.sh: prepares a Debian bookworm machine to build and run usvpose.
#
#   pipelines/setup.sh           # what the pipelines and the build need
#   pipelines/setup.sh --tests   # and what tests/run.sh needs beyond that
#   pipelines/setup.sh --help    # prints this and does nothing else
#
# 1. Installs the Debian packages below that are missing (checked with
#    dpkg-query; only when something is missing does it run apt-get update and
#    apt-get install, through sudo when not root). With --tests also clang,
#    its sanitizer and libFuzzer runtimes and llvm-symbolizer, for the
#    fuzzing stage of tests/run.sh, and gst-plugins-bad's cvtracker
#    (gstreamer1.0-opencv), which the speed benchmark's test runs.
# 2. Configures the build folder with meson if it is not configured yet, and
#    reconfigures it when it is out of date (packages were just installed,
#    or a project option is not at its default).
# 3. Builds it with ninja.
#
# Environment:
#   BUILD_DIR  build folder (default: build, relative to the repository root)
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD_DIR=${BUILD_DIR:-build}

packages=(
  meson ninja-build g++ pkg-config python3
  libgstreamer1.0-dev libgstreamer-plugins-base1.0-dev
  gstreamer1.0-tools gstreamer1.0-plugins-base gstreamer1.0-plugins-good
  gstreamer1.0-plugins-ugly gstreamer1.0-plugins-bad gstreamer1.0-libav
  libopencv-core-dev libopencv-imgproc-dev libopencv-video-dev libopencv-calib3d-dev
  libgtest-dev
  # Python examples, the RTSP server and the pipelines tests (PyGObject;
  # python3-gst-1.0 lets Python read and set GstValueArray properties
  # such as roi); introspection data for the meta library
  python3-gi python3-gst-1.0 gir1.2-gstreamer-1.0 gir1.2-gst-plugins-base-1.0
  gir1.2-gst-rtsp-server-1.0 gobject-introspection libgirepository1.0-dev
  # video windows (ximagesink, xvimagesink) and, for the live view's test
  # in a real window, a virtual X server and a pointer driver
  gstreamer1.0-x xvfb xdotool
  # the benchmark scorer: reading pose logs, F and t distributions, plots
  libjson-glib-dev libboost-math-dev gnuplot-nox
)
while (($#)); do
  case $1 in
    # llvm-14 for llvm-symbolizer: clang's sanitizers need it to name the
    # functions in their reports (and the leak suppressions match names)
    # gstreamer1.0-opencv for gst-plugins-bad's cvtracker, which the speed
    # benchmark and its test (speed-fails) compare against
    --tests) packages+=(clang libclang-rt-14-dev llvm-14 gstreamer1.0-opencv) ;;
    -h | --help) sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed -e '$d' -e 's/^# \{0,1\}//' >&2; exit 2 ;;
    *) echo "setup.sh: unknown argument $1 (--help for usage)" >&2; exit 2 ;;
  esac
  shift
done

missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [[ $status == "install ok installed" ]] || missing+=("$p")
done

if ((${#missing[@]})); then
  echo "setup.sh: installing: ${missing[*]}"
  if [[ $(id -u) -eq 0 ]]; then
    sudo=()
  elif command -v sudo >/dev/null; then
    sudo=(sudo)
  else
    echo "setup.sh: not root and no sudo; install these packages first: ${missing[*]}" >&2
    exit 1
  fi
  export DEBIAN_FRONTEND=noninteractive
  "${sudo[@]}" apt-get update
  "${sudo[@]}" apt-get install -y --no-install-recommends "${missing[@]}"
fi

cd "$ROOT"
# A configured folder whose configuration is out of date is reconfigured:
# when packages were installed just now (meson looked for the optional
# dependencies before they were there, and left their tests out), or when a
# project option differs from its default in meson_options.txt (a folder
# set up with -Dtests=disabled or -Dfuzzing=true would build and test
# something else); those options are set back to their defaults.
stale=()
if [[ -f $BUILD_DIR/meson-private/coredata.dat ]]; then
  mapfile -t stale < <(python3 - "$BUILD_DIR" <<'PY'
import json, subprocess, sys
def user(where):
    out = subprocess.check_output(["meson", "introspect", "--buildoptions", where])
    return {o["name"]: o["value"] for o in json.loads(out) if o["section"] == "user"}
have, want = user(sys.argv[1]), user("meson.build")
for name, value in sorted(want.items()):
    if have.get(name) != value:
        v = str(value).lower() if isinstance(value, bool) else str(value)
        print("-D%s=%s" % (name, v))
PY
  ) || stale=()
  if ((${#stale[@]})); then
    echo "setup.sh: $BUILD_DIR has options other than the defaults; reconfiguring with ${stale[*]}"
  fi
  if ((${#missing[@]})); then
    echo "setup.sh: packages were installed; reconfiguring $BUILD_DIR so that meson finds them"
  fi
fi
if [[ -f $BUILD_DIR/build.ninja ]] && ((${#stale[@]} == 0 && ${#missing[@]} == 0)); then
  :  # configured; ninja re-runs meson itself when a meson.build changed
elif [[ -f $BUILD_DIR/meson-private/coredata.dat ]]; then
  meson setup --reconfigure "$BUILD_DIR" "${stale[@]}"
else
  meson setup "$BUILD_DIR"
fi
ninja -C "$BUILD_DIR"
