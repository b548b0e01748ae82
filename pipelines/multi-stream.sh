#!/usr/bin/env bash
# multi-stream.sh: runs several video streams through one GStreamer
# pipeline, in one process, with one usvpose element per stream, each with
# its own properties, pose log and annotated video.
#
#   pipelines/multi-stream.sh OUT_DIR INPUT [PROPERTY=VALUE ...] [INPUT [PROPERTY=VALUE ...] ...]
#
#   OUT_DIR         output folder (created); stream N (from 1, in the order
#                   given) writes OUT_DIR/streamN.poses.jsonl and, unless
#                   VIDEO=none, OUT_DIR/streamN.mp4 (annotated H.264)
#   INPUT           a video file or a URI (rtsp://, file://, …), as for
#                   pipelines/transcode.sh
#   PROPERTY=VALUE  usvpose properties for the INPUT before them, e.g.
#                   algorithm=histogramming 'roi=<X,Y,W,H>'
#
# For two inputs the pipeline is (one branch per input, each in its own
# streaming thread behind a queue):
#   filesrc location=IN1 ! decodebin ! queue ! videoconvert
#     ! usvpose name=usvpose1 pose-log=OUT_DIR/stream1.poses.jsonl ...
#     ! videoconvert ! x264enc ! h264parse ! mp4mux ! filesink location=OUT_DIR/stream1.mp4
#   filesrc location=IN2 ! decodebin ! queue ! videoconvert
#     ! usvpose name=usvpose2 pose-log=OUT_DIR/stream2.poses.jsonl ...
#     ! videoconvert ! x264enc ! h264parse ! mp4mux ! filesink location=OUT_DIR/stream2.mp4
#
# The elements share nothing: each has its own selection, track, frame
# counter and log. The run ends when every stream has ended; an error in any
# stream stops all of them (gst-launch's rule). With live inputs, Ctrl-C
# sends end-of-stream to all and the MP4 files end cleanly.
#
# Environment:
#   VIDEO      mp4 (default) or none: with none each branch ends in fakesink
#              and only the pose logs are written
#   BITRATE    H.264 bit rate per stream, kbit/s (default 2000)
#   BUILD_DIR  build folder (default: build, relative to the repository root)
set -euo pipefail

. "$(dirname "${BASH_SOURCE[0]}")/common.sh"

if (($# < 2)) || [[ $1 == -h || $1 == --help ]]; then
  usvpose_usage "${BASH_SOURCE[0]}" >&2
  exit 2
fi

out_dir=$1
shift
video=${VIDEO:-mp4}
bitrate=${BITRATE:-2000}
if [[ $video != mp4 && $video != none ]]; then
  echo "multi-stream.sh: VIDEO must be mp4 or none, got '$video'" >&2
  exit 2
fi
[[ $bitrate =~ ^[0-9]+$ ]] || { echo "multi-stream.sh: BITRATE must be a number" >&2; exit 2; }
usvpose_find_plugin multi-stream.sh
mkdir -p "$out_dir"

# A property is NAME=VALUE with a property-like NAME; anything else starts
# a new input.
is_property() { [[ $1 =~ ^[a-z][a-z0-9-]*= && $1 != *://* ]]; }

words=()
n=0
branch_props=()
flush_branch() {
  ((n > 0)) || return 0
  words+=(! usvpose name="usvpose$n" pose-log="$out_dir/stream$n.poses.jsonl" "${branch_props[@]}")
  if [[ $video == mp4 ]]; then
    words+=(! videoconvert ! x264enc speed-preset=faster bitrate="$bitrate" key-int-max=30
            ! h264parse ! mp4mux ! filesink location="$out_dir/stream$n.mp4")
  else
    words+=(! fakesink)
  fi
  branch_props=()
}

for a in "$@"; do
  if is_property "$a"; then
    if ((n == 0)); then
      echo "multi-stream.sh: '$a' comes before any input" >&2
      exit 2
    fi
    branch_props+=("$a")
    continue
  fi
  flush_branch
  n=$((n + 1))
  src=()
  usvpose_source src "$a" || { echo "multi-stream.sh: input $n: $USVPOSE_SOURCE_ERROR" >&2; exit 1; }
  words+=("${src[@]}" ! queue ! videoconvert)
done
flush_branch

echo "multi-stream.sh: $n streams -> $out_dir/stream{1..$n}.poses.jsonl" >&2
set -x
gst-launch-1.0 -e "${words[@]}"
