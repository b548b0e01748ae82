# shellcheck shell=bash
# common.sh: shared by the scripts in pipelines/ (sourced, not run).
#
#   usvpose_find_plugin NAME   puts BUILD_DIR/gst on GST_PLUGIN_PATH when the
#                              element was built there, and exits with a
#                              message naming the script NAME when GStreamer
#                              can't find usvpose at all
#   usvpose_source ARRAY INPUT fills the array named ARRAY with the
#                              gst-launch words of a decoding source for
#                              INPUT, which is one of
#                                rtsp://…, rtsps://…, rtspt://…  rtspsrc ! decodebin
#                                any other URI (file://, http://, v4l2://…)
#                                                                uridecodebin
#                                a file name                     filesrc ! decodebin
#                              A file is checked first (videocheck.py); when
#                              it can't be read or holds no video it returns
#                              1 with the reason in USVPOSE_SOURCE_ERROR
#                              (one line, for the caller to print)
#
# Environment (read here):
#   BUILD_DIR     build folder (default: build, relative to the repository root)
#   RTSP_LATENCY  rtspsrc's jitter buffer in ms (default 200)
#   RTSP_OPTS     more rtspsrc properties, e.g. "protocols=tcp" (default none)

USVPOSE_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD_DIR=${BUILD_DIR:-build}
[[ $BUILD_DIR == /* ]] || BUILD_DIR=$USVPOSE_ROOT/$BUILD_DIR

usvpose_find_plugin() {
  local name=$1
  if [[ -d $BUILD_DIR/gst ]]; then
    export GST_PLUGIN_PATH=$BUILD_DIR/gst${GST_PLUGIN_PATH:+:$GST_PLUGIN_PATH}
  fi
  if ! gst-inspect-1.0 usvpose >/dev/null 2>&1; then
    echo "$name: the usvpose element was not found (GST_PLUGIN_PATH=${GST_PLUGIN_PATH:-})." >&2
    echo "  Build it with pipelines/setup.sh, or install it with meson install -C build." >&2
    exit 1
  fi
}

usvpose_source() {
  local -n _words=$1
  local input=$2 opts=()
  case $input in
    rtsp://* | rtsps://* | rtspt://*)
      read -r -a opts <<<"${RTSP_OPTS:-}"
      _words=(rtspsrc location="$input" latency="${RTSP_LATENCY:-200}" "${opts[@]}" ! decodebin)
      ;;
    *://*)
      _words=(uridecodebin uri="$input")
      ;;
    *)
      if [[ ! -r $input || -d $input ]]; then
        USVPOSE_SOURCE_ERROR="cannot read $input"
        return 1
      fi
      local why py=/usr/bin/python3
      [[ -x $py ]] || py=python3
      # Only a reason on stdout counts: should the check itself fail (no
      # PyGObject), the pipeline still gets its try.
      why=$("$py" "$USVPOSE_ROOT/pipelines/videocheck.py" "$input" 2>/dev/null) || true
      if [[ -n $why ]]; then
        USVPOSE_SOURCE_ERROR=$why
        return 1
      fi
      _words=(filesrc location="$input" ! decodebin)
      ;;
  esac
}

# Prints the comment block at the top of script $1 (its usage).
usvpose_usage() {
  sed -n '2,/^set -euo/p' "$1" | sed -e '$d' -e 's/^# \{0,1\}//'
}
