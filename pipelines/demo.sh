#!/usr/bin/env bash
# demo.sh: the end-to-end demo. Builds everything, renders the built-in sample
# clip (a red boat on water), runs usvpose over it with every property at its
# default (the hybrid algorithm, no selection: the element finds the boat by
# itself), and summarises the pose log.
#
#   pipelines/demo.sh
#   pipelines/demo.sh --help   # prints this and does nothing else
#
# Steps:
#   1. pipelines/setup.sh (packages, meson setup, ninja)
#   2. usvpose-sample renders OUT_DIR/sample.mp4 and the ground truth
#      OUT_DIR/sample.truth.csv
#   3. pipelines/transcode.sh runs
#        ... ! usvpose pose-log=OUT_DIR/sample.poses.jsonl ! ...
#      writing OUT_DIR/sample-annotated.mp4
#   4. prints where the outputs are and a one-line summary of the log
#
# Environment:
#   OUT_DIR    output folder (default: out, relative to the repository root)
#   BUILD_DIR  build folder (default: build, relative to the repository root)
set -euo pipefail

. "$(dirname "${BASH_SOURCE[0]}")/common.sh"
if (($#)); then
  usvpose_usage "${BASH_SOURCE[0]}" >&2
  [[ $1 == -h || $1 == --help ]] || echo "demo.sh: takes no arguments, got $1" >&2
  exit 2
fi

ROOT=$USVPOSE_ROOT
cd "$ROOT"
export BUILD_DIR=${BUILD_DIR:-build}
OUT_DIR=${OUT_DIR:-out}

bash pipelines/setup.sh

mkdir -p "$OUT_DIR"
video=$OUT_DIR/sample.mp4
truth=$OUT_DIR/sample.truth.csv
annotated=$OUT_DIR/sample-annotated.mp4
log=$OUT_DIR/sample.poses.jsonl

"$BUILD_DIR/tests/sample/usvpose-sample" --out "$video" --truth "$truth"

bash pipelines/transcode.sh "$video" "$annotated" "$log"

echo
echo "demo.sh: outputs in $OUT_DIR/:"
echo "  $video  (input clip)"
echo "  $truth  (ground truth: frame,x,y,theta,hull_x,hull_y)"
echo "  $annotated  (annotated video)"
echo "  $log  (pose log, JSON Lines)"
python3 - "$log" "$truth" <<'PY'
import csv, json, math, sys

log_path, truth_path = sys.argv[1], sys.argv[2]
poses = []
with open(log_path) as f:
    for line in f:
        if line.strip():
            poses.append(json.loads(line))
tracking = [p for p in poses if p.get("state") == "tracking"]

# Ground truth by frame index; the log's pts (ns) gives the frame at 30 fps.
truth = {}
with open(truth_path) as f:
    for row in csv.DictReader(f):
        truth[int(row["frame"])] = (float(row["x"]), float(row["y"]))
errors = []
for p in tracking:
    if p.get("pts") is None or p.get("x") is None:
        continue
    t = truth.get(round(p["pts"] * 30 / 1e9))
    if t:
        errors.append(math.hypot(p["x"] - t[0], p["y"] - t[1]))
extra = ""
if errors:
    errors.sort()
    extra = ", centre error vs truth: median %.2f px, max %.2f px" % (
        errors[len(errors) // 2], errors[-1])
print("summary: %d frames in the log, %d tracking%s" % (len(poses), len(tracking), extra))
PY
