#!/usr/bin/env bash
# rtsp-view.sh: shows a live RTSP stream (e.g. a drone's camera) with the
# usvpose overlay in a window.
#
#   pipelines/rtsp-view.sh URL [PROPERTY=VALUE ...]
#
#   URL             rtsp://... stream location
#   PROPERTY=VALUE  usvpose properties, e.g. algorithm=histogramming
#                   pose-log=poses.jsonl (see docs/element.md)
#
# The pipeline:
#   rtspsrc location=URL latency=200 ! decodebin ! videoconvert
#     ! usvpose ... ! videoconvert ! autovideosink
#
# It is pipelines/live-view.sh with algorithm=thresholding unless you give
# another: thresholding needs no selection (algorithm=hybrid, the element's
# default, needs none either, and takes a click or a drag as a hint). With
# algorithm=histogramming, click and drag a box around the boat in the
# window to select it (the element takes the selection from the video
# sink's mouse events and builds the hue model from the box). Needs a
# display and a windowing video sink (Debian: gstreamer1.0-x or
# gstreamer1.0-gl). Stop with Ctrl-C.
#
# When the server goes away mid-stream the last line says so ("the RTSP
# server closed the connection") and the script exits 1; the pose log is
# complete up to the last frame received. pipelines/rtsp-serve.py serves a
# file as such a stream on this machine.
#
# Environment (as for live-view.sh):
#   SINK          the video sink (default autovideosink), e.g. "fakesink"
#   LAUNCH        the pipeline runner (default "gst-launch-1.0 -e")
#   RTSP_LATENCY  rtspsrc jitter buffer, ms (default 200)
#   RTSP_OPTS     more rtspsrc properties, e.g. "protocols=tcp"
#   BUILD_DIR     build folder (default: build, relative to the repository root)
set -euo pipefail

if (($# < 1)) || [[ $1 == -h || $1 == --help ]]; then
  sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed -e '$d' -e 's/^# \{0,1\}//' >&2
  exit 2
fi
if [[ $1 != rtsp://* && $1 != rtsps://* && $1 != rtspt://* ]]; then
  echo "rtsp-view.sh: expected an rtsp:// URL, got '$1'" >&2
  exit 2
fi

url=$1
shift
USVPOSE_SCRIPT_NAME=rtsp-view.sh exec bash "$(dirname "${BASH_SOURCE[0]}")/live-view.sh" \
  "$url" algorithm=thresholding "$@"
