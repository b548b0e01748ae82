#!/usr/bin/env bash
# live-view.sh: shows a video source with the usvpose overlay in a window,
# where click-and-drag with the left mouse button selects the boat.
#
#   pipelines/live-view.sh SOURCE [PROPERTY=VALUE ...]
#
#   SOURCE          rtsp://… (a drone's stream), another URI (file://,
#                   http://, v4l2:///dev/video0 …) or a video file
#   PROPERTY=VALUE  usvpose properties (see docs/element.md), e.g.
#                   pose-log=poses.jsonl post-messages=true hue-min=165;
#                   algorithm=histogramming is set first, so a drag selects
#                   the boat's colours; algorithm=thresholding overrides it
#
# The pipeline (rtspsrc for rtsp://, uridecodebin for other URIs):
#   filesrc location=SOURCE ! decodebin ! videoconvert
#     ! usvpose algorithm=histogramming ... ! videoconvert ! autovideosink
#
# In the window, drag a rectangle around the boat. The video sink sends the
# mouse events upstream (GstNavigation); usvpose turns the drag into its roi
# property, builds the hue model from it and tracks the boat from the next
# frame on. A click without a drag selects nothing; drag again to reselect.
# Needs a display and a windowing sink (Debian: gstreamer1.0-x for
# xvimagesink/ximagesink, or gstreamer1.0-gl): without SINK, DISPLAY or
# WAYLAND_DISPLAY it stops at once with "no display". Ctrl-C stops (the pipeline
# gets end-of-stream first, so the pose log and any recording end cleanly).
#
# When the source fails or an RTSP server goes away, the script says so on
# its last line and exits 1; the pose log stays complete up to the last
# frame received. (rtspsrc reports a vanished server as an error over UDP,
# but over TCP only as a warning followed by end-of-stream; the script
# treats both as an error.)
#
# Environment:
#   SINK          the video sink and its properties (default autovideosink);
#                 e.g. SINK="fakesink sync=true" to run without a display
#   LAUNCH        the program that runs the pipeline (default
#                 "gst-launch-1.0 -e"); e.g. LAUNCH="gst-launch-1.0 -e -m"
#                 prints every bus message, including usvpose's
#   RTSP_LATENCY  rtspsrc jitter buffer, ms (default 200)
#   RTSP_OPTS     more rtspsrc properties, e.g. "protocols=tcp"
#   BUILD_DIR     build folder (default: build, relative to the repository root)
set -euo pipefail

. "$(dirname "${BASH_SOURCE[0]}")/common.sh"
me=${USVPOSE_SCRIPT_NAME:-live-view.sh}

if (($# < 1)) || [[ $1 == -h || $1 == --help ]]; then
  usvpose_usage "${BASH_SOURCE[0]}" >&2
  exit 2
fi

source_arg=$1
shift
for a in "$@"; do
  if [[ $a != *=* ]]; then
    echo "$me: expected PROPERTY=VALUE, got '$a'" >&2
    exit 2
  fi
done

# autovideosink without a display falls back to DirectFB's dfbvideosink,
# which segfaults in GStreamer 1.22 (docs/pipelines.md); say what to do.
if [[ -z ${SINK:-} && -z ${DISPLAY:-} && -z ${WAYLAND_DISPLAY:-} ]]; then
  echo "$me: no display: use transcode.sh, or set DISPLAY (or SINK=\"fakesink sync=true\")" >&2
  exit 1
fi

usvpose_find_plugin "$me"
src=()
usvpose_source src "$source_arg" || { echo "$me: $USVPOSE_SOURCE_ERROR" >&2; exit 1; }

log=
for a in "$@"; do
  [[ $a == pose-log=* ]] && log=${a#pose-log=}
done

read -r -a sink <<<"${SINK:-autovideosink}"
read -r -a launch <<<"${LAUNCH:-gst-launch-1.0 -e}"
cmd=("${launch[@]}" "${src[@]}" ! videoconvert
     ! usvpose algorithm=histogramming "$@"
     ! videoconvert ! "${sink[@]}")
echo "+ ${cmd[*]}" >&2

# Run it, passing its output through (line-buffered) while watching for the
# end of an RTSP stream and the first error.
status=$(mktemp) pidfile=$(mktemp)
trap 'rm -f "$status" "$pidfile"' EXIT
set +e
# The pipeline writes its pid first (exec keeps it), so that the reader can
# stop it if it hangs after the server went away: over TCP rtspsrc only
# warns and sends EOS, which a busy pipeline does not always finish on.
stdbuf -oL -eL bash -c 'echo $$ >"$0"; exec "$@"' "$pidfile" "${cmd[@]}" 2>&1 | {
  trap '' INT  # Ctrl-C is for the pipeline (EOS); keep reading its output
  closed=0 error='' detail='' want_detail=0 eos=0 late=0
  while IFS= read -r line; do
    printf '%s\n' "$line"
    if ((want_detail)) && [[ $line != "Additional debug info:"* && $line != *"): "* ]]; then
      detail=$line
      want_detail=0
    fi
    case $line in
      *"The server closed the connection"*)
        if ((!closed)); then
          pid=$(cat "$pidfile")
          grace=${CLOSED_GRACE:-5}
          # EOS (gst-launch -e on SIGINT) after the grace period, then kill.
          (sleep "$grace"; kill -INT "$pid" 2>/dev/null; sleep "$grace"; kill -KILL "$pid" 2>/dev/null) \
            </dev/null >/dev/null 2>&1 &
        fi
        closed=1 ;;
      "Got EOS from element "*) eos=1 ;;
      "ERROR: from element "*)
        if ((eos)) && [[ $line == *"GstRTSPSrc:"*": Could not write to resource."* ]]; then
          # After end-of-stream: the server ended the session as its stream
          # ended, before rtspsrc's PAUSE and TEARDOWN reached it. Every
          # frame came; nothing failed but the goodbye.
          late=1
        elif [[ -z $error ]]; then
          error=${line#ERROR: from element }
          want_detail=1
        fi
        ;;
    esac
  done
  printf '%s\n%s\n%s\n%s\n' "$closed" "$error" "$detail" "$late" >"$status"
}
rc=${PIPESTATUS[0]}
set -e
{ read -r closed; read -r error; read -r detail; read -r late; } <"$status" || closed=0
# The only error was the server's session ending before rtspsrc's teardown,
# after end-of-stream: the stream itself ended as it should.
if ((rc != 0)) && [[ -z $error && ${late:-0} == 1 ]]; then
  echo "$me: note: the server had already ended the session when the stream ended; every frame was received." >&2
  rc=0
fi

summary=
if [[ -n $log && -f $log ]]; then
  lines=$(wc -l <"$log")
  summary=" The pose log $log has $lines complete lines, one per frame received."
fi
if [[ $closed == 1 ]]; then
  echo "$me: error: the RTSP server closed the connection; the stream stopped.$summary" >&2
  exit 1
fi
if ((rc != 0)); then
  if [[ -n $error ]]; then
    element=${error%%: *}
    element=${element##*:}
    message=${error#*: }
    echo "$me: error: the pipeline stopped: $element: ${message%.}${detail:+ ($detail)}.$summary" >&2
  else
    echo "$me: error: the pipeline stopped with exit code $rc.$summary" >&2
  fi
  exit 1
fi
[[ -n $summary ]] && echo "$me:$summary" >&2
exit 0
