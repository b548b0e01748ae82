#!/usr/bin/env bash
# transcode.sh: runs usvpose over any video file GStreamer can decode and
# writes an annotated H.264 MP4 plus (optionally) the JSON Lines pose log.
#
#   pipelines/transcode.sh IN OUT.mp4 [LOG.jsonl] [PROPERTY=VALUE ...]
#
#   IN              input file (any container/codec decodebin handles; audio
#                   tracks are ignored), or a URI (file://, rtsp://, …)
#   OUT.mp4         annotated output video
#   LOG.jsonl       pose log, one JSON object per frame ("" or "-" for none)
#   PROPERTY=VALUE  further usvpose properties, e.g. algorithm=histogramming
#                   'roi=<X,Y,W,H>' (see docs/element.md)
#
# The pipeline:
#   filesrc ! decodebin ! videoconvert ! usvpose ... ! progressreport
#     ! videoconvert ! x264enc ! h264parse ! mp4mux ! filesink
#
# Every PROGRESS seconds (of wall-clock time) it prints a line with the
# position and the duration of the input, e.g.
#   progress (00:00:10): 40 / 120 seconds (33.3 %)
# and, when the whole input is done, a last one at 100 %. A live source
# (rtsp://) has no duration; stop it with Ctrl-C, which ends the MP4 cleanly.
#
# An input that isn't a video file ("not a video file", "no video stream",
# "cannot read") is refused in one line before anything is written; a
# pipeline that fails removes the outputs it left empty. Either exits 1.
#
# The element is taken from the build folder (GST_PLUGIN_PATH=BUILD_DIR/gst)
# when it has been built there (pipelines/setup.sh), else from the system.
#
# Environment:
#   PROGRESS   seconds between progress lines (default 5; 0: none)
#   BITRATE    H.264 bit rate, kbit/s (default 4000)
#   BUILD_DIR  build folder (default: build, relative to the repository root)
set -euo pipefail

. "$(dirname "${BASH_SOURCE[0]}")/common.sh"

if (($# < 2)) || [[ $1 == -h || $1 == --help ]]; then
  usvpose_usage "${BASH_SOURCE[0]}" >&2
  exit 2
fi

in=$1 out=$2
shift 2
log=
if (($#)) && [[ $1 != *=* ]]; then
  log=$1
  shift
fi
[[ $log == - ]] && log=

progress=${PROGRESS:-5}
bitrate=${BITRATE:-4000}
if ! [[ $progress =~ ^[0-9]+$ && $bitrate =~ ^[0-9]+$ ]]; then
  echo "transcode.sh: PROGRESS and BITRATE must be whole numbers" >&2
  exit 2
fi

src=()
usvpose_source src "$in" || { echo "transcode.sh: $USVPOSE_SOURCE_ERROR" >&2; exit 1; }
usvpose_find_plugin transcode.sh

props=()
[[ -n $log ]] && props+=("pose-log=$log")
props+=("$@")
report=()
((progress > 0)) && report=(! progressreport name=progress update-freq="$progress")

cmd=(gst-launch-1.0 -e
     "${src[@]}" ! videoconvert
     ! usvpose "${props[@]}" "${report[@]}"
     ! videoconvert ! x264enc speed-preset=faster bitrate="$bitrate" key-int-max=30
     ! h264parse ! mp4mux ! filesink location="$out")
echo "+ ${cmd[*]}" >&2

# progressreport's own line at the end gives the last frame's start in whole
# seconds (4 / 5 seconds, 80 % for a 5 s clip); a run that reached the end of
# a file has done all of it, and the last line says so.
set +e
stdbuf -oL -eL "${cmd[@]}" 2>&1 | {
  trap '' INT  # Ctrl-C is for gst-launch (EOS); keep reading its output
  total='' interrupted=0
  while IFS= read -r line; do
    printf '%s\n' "$line"
    if [[ $line =~ ^progress\ \(.*\):\ [0-9]+\ /\ ([0-9]+)\ seconds ]]; then
      total=${BASH_REMATCH[1]}
    fi
    [[ $line == *"handling interrupt"* || $line == *"Forcing EOS"* ]] && interrupted=1
    if [[ $line == "Got EOS from element"* && -n $total ]] && ((!interrupted)); then
      printf 'progress (%02d:%02d:%02d): %s / %s seconds (100.0 %%)\n' \
        $((SECONDS / 3600)) $((SECONDS / 60 % 60)) $((SECONDS % 60)) "$total" "$total"
    fi
  done
}
rc=${PIPESTATUS[0]}
set -e
if ((rc != 0)); then
  # A run that failed before its first frame leaves empty files behind.
  for f in "$out" "$log"; do
    if [[ -n $f && -f $f && ! -s $f ]]; then rm -f -- "$f"; fi
  done
  echo "transcode.sh: error: the pipeline failed (exit code $rc); see the messages above" >&2
fi
exit "$rc"
