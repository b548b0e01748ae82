#!/usr/bin/env bash
# run-suite.sh: the benchmark. Runs usvpose with each algorithm, and OpenCV's
# CSRT and KCF trackers (gst-plugins-bad's cvtracker) as a reference, over
# every benchmark scene, scores the pose logs against the ground truth,
# compares thresholding with histogramming, pools every system's frames over
# the scenes and seeds and writes the results with plots.
#
#   tests/bench/run-suite.sh [--quick] [--scenes A,B] [--out DIR]
#                            [--width W --height H --frames N]
#                            [--seed S | --seeds S1,S2,...]
#                            [--results FILE] [--images DIR] [--repeat N] [--no-setup]
#
#   --quick        check the runner itself: 320x192, 24 frames, results in
#                  the output folder (docs/ is not touched)
#   --scenes A,B   only these scenes (default: all of usvpose-scene --list)
#   --out DIR      clips, ground truth, pose logs and scores; clips are kept
#                  and reused while the scene's options are unchanged
#                  (default: out/bench, with --quick out/bench-quick)
#   --width W, --height H, --frames N, --seed S
#                  passed to usvpose-scene (default: the generator's own)
#   --seeds S1,S2  run the whole suite once per seed (a comma list of
#                  numbers), with seed S's clips, logs and scores in DIR/seedS/
#                  and usvpose-scene given --width, --height, --frames (those
#                  given, in that order) and then --seed S; the report pools
#                  every seed. Not with --seed
#   --results FILE the Markdown report (default: docs/results.md; with
#                  --quick DIR/results.md). A report that already has the
#                  markers <!-- results:begin --> and <!-- results:end -->
#                  keeps what is outside them; only the part between is
#                  rewritten
#   --images DIR   the plots (default: docs/images/results; with --quick
#                  DIR/images); with --seeds, of the first seed only
#   --repeat N     run each pipeline N times and keep the fastest time
#                  (default 1; the log is the same each time)
#   --no-setup     don't run pipelines/setup.sh (the build is up to date)
#
# The systems, each run over every scene (and seed):
#   thresholding   usvpose algorithm=thresholding, every property at its default
#   histogramming  usvpose algorithm=histogramming roi=<the central third of
#                  the truth's box in the first visible frame>
#   hybrid         usvpose algorithm=hybrid, no roi, every property at its
#                  default; skipped with a note when the build's usvpose has
#                  no such algorithm (gst-inspect-1.0 usvpose does not list it).
#                  When usvpose has a camera-pitch property, PyGObject's
#                  GStreamer is there and the truth has the camera columns
#                  (camera_pitch, camera_roll, camera_hfov, camera_altitude),
#                  it runs through tests/bench/camera-feed.py, which sends the
#                  truth's camera of each frame as an in-stream usvpose-camera
#                  event before it (its time includes the Python start);
#                  otherwise as the others, with a note
#   CSRT, KCF      cvtracker algorithm=CSRT / KCF started on the truth's box in
#                  the first visible frame (tests/bench/cvtracker-log.py writes
#                  its box as a pose log; no theta, no confidence); skipped
#                  with a note when cvtracker (Debian: gstreamer1.0-opencv) or
#                  PyGObject's GStreamer (python3-gst-1.0) is not installed
#
# Steps, per seed and scene:
#   1. usvpose-scene NAME --out DIR writes DIR/NAME.mp4 and DIR/NAME.gt.csv
#      (without the generator in the build, the sample clip of
#      usvpose-sample stands in as the one scene "sample"); DIR/NAME.params
#      holds "generator=scene <md5 of usvpose-scene> <its options>", and a
#      clip whose params match is reused
#   2. decode only, for the time the decoder takes:
#        filesrc ! qtdemux ! h264parse ! avdec_h264 ! fakesink
#      (when it fails, the decode time and the element-alone rates are
#      left unknown, and the run exits non-zero)
#   3. for algorithm=thresholding, histogramming and hybrid:
#        filesrc ! qtdemux ! h264parse ! avdec_h264
#          ! usvpose algorithm=ALG [roi=<x,y,w,h>] pose-log=DIR/NAME.ALG.jsonl
#          ! fakesink
#      timed with the wall clock. Histogramming needs a selection: the
#      central third (in width and in height) of the ground truth's bounding
#      box in the first frame where the boat is visible plays the user's
#      drag; the element applies it to the stream's first frame
#   4. for CSRT and KCF: cvtracker-log.py --clip DIR/NAME.mp4 --algorithm ALG
#      --box <the truth's box in the first visible frame> --init-frame <that
#      frame> --log DIR/NAME.ALG.jsonl (lower-case ALG), timed with the wall
#      clock (the Python start included); the box is widened to at least
#      2 x 2 px like the selection (CSRT aborts on a 1 px wide box); the
#      frames before the first
#      visible one are dropped before the tracker, which reports no box for
#      the frame it starts on (a lost frame in the log)
#   5. usvpose-score scores the logs (--seconds: the wall-clock time of
#      steps 3-4): thresholding and histogramming together (compared, and
#      plotted into the images folder), each other system alone; every score
#      also as per-frame CSV (DIR/NAME.*.frames.csv) for pooling
# then writes the report: the paper's Table 3 beside ours, each scene's
# tables and plot (the first seed), the systems pooled over every scene and
# seed, hybrid against the targets of issue 9, and hybrid per scene and seed.
# OUT/summary.tsv and OUT/systems.tsv list every run.
#
# It is a benchmark: it prints figures and does not judge them (the targets
# table only says whether each figure is within its target). It exits
# non-zero only when something could not run (a build, a clip, a pipeline,
# the scorer), after writing what it could; a system that is not installed or
# not built is skipped with a note, not a failure.
#
# Environment:
#   BUILD_DIR  build folder (default: build, relative to the repository root)
#   PYTHON     python3 with PyGObject for cvtracker-log.py (default: the
#              first of /usr/bin/python3 and python3 that imports gi)
set -euo pipefail

usage() { sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed -e '$d' -e 's/^# \{0,1\}//'; }

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
cd "$ROOT"
export BUILD_DIR=${BUILD_DIR:-build}
build=$BUILD_DIR
[[ $build == /* ]] || build=$ROOT/$build

quick=0 setup=1 repeat=1 scenes_arg= out= results= images= seeds_arg=
scene_opts=()
while (($#)); do
  case $1 in
    --quick) quick=1 ;;
    --no-setup) setup=0 ;;
    --scenes|--out|--results|--images|--repeat|--width|--height|--frames|--seed|--seeds)
      (($# >= 2)) || { echo "run-suite.sh: $1 needs a value" >&2; exit 2; }
      case $1 in
        --scenes) scenes_arg=$2 ;;
        --out) out=$2 ;;
        --results) results=$2 ;;
        --images) images=$2 ;;
        --repeat) [[ $2 =~ ^[1-9][0-9]*$ ]] || { echo "run-suite.sh: --repeat: expected a count >= 1, got '$2'" >&2; exit 2; }
          repeat=$2 ;;
        --seeds) [[ $2 =~ ^[0-9]+(,[0-9]+)*$ ]] || { echo "run-suite.sh: --seeds: expected a comma list of numbers, got '$2'" >&2; exit 2; }
          seeds_arg=$2 ;;
        *) [[ $2 =~ ^[0-9]+$ ]] || { echo "run-suite.sh: $1: expected a number, got '$2'" >&2; exit 2; }
           scene_opts+=("$1" "$2") ;;
      esac
      shift ;;
    -h|--help) usage; exit 0 ;;
    *) echo "run-suite.sh: unknown option '$1' (--help shows the options)" >&2; exit 2 ;;
  esac
  shift
done

if [[ -n $seeds_arg && " ${scene_opts[*]:-} " == *" --seed "* ]]; then
  echo "run-suite.sh: --seed and --seeds exclude each other" >&2
  exit 2
fi

if ((quick)); then
  out=${out:-out/bench-quick}
  # Only what was not given explicitly.
  for pair in "--width 320" "--height 192" "--frames 24"; do
    set -- $pair
    [[ " ${scene_opts[*]:-} " == *" $1 "* ]] || scene_opts+=("$1" "$2")
  done
  results=${results:-$out/results.md}
  images=${images:-$out/images}
else
  out=${out:-out/bench}
  results=${results:-docs/results.md}
  images=${images:-docs/images/results}
fi
mkdir -p "$out" "$images" "$(dirname "$results")"
out=$(cd "$out" && pwd)
images=$(cd "$images" && pwd)

t_start=$EPOCHREALTIME
load_start=$(cut -d' ' -f1-3 /proc/loadavg 2>/dev/null || echo unknown)
if ((setup)); then
  bash pipelines/setup.sh
fi

score_bin=$build/tests/bench/score/usvpose-score
scene_bin=$build/tests/bench/scene/usvpose-scene
sample_bin=$build/tests/sample/usvpose-sample
for f in "$score_bin" "$build/gst/libgstusvpose.so"; do
  if [[ ! -e $f ]]; then
    echo "run-suite.sh: $f is missing; build with pipelines/setup.sh (BUILD_DIR=$BUILD_DIR)" >&2
    exit 1
  fi
done
export GST_PLUGIN_PATH=$build/gst${GST_PLUGIN_PATH:+:$GST_PLUGIN_PATH}
export GST_REGISTRY_1_0=$out/registry.bin
if ! gst-inspect-1.0 usvpose >/dev/null 2>&1; then
  echo "run-suite.sh: the usvpose element is not found in $build/gst" >&2
  exit 1
fi

# The systems beside thresholding and histogramming, and why one is left out.
extra_systems=() skip_notes=()
# (The listing is read whole first: grep -q stopping early would fail the
# pipeline under pipefail.)
usvpose_inspect=$(gst-inspect-1.0 usvpose 2>/dev/null || true)
if grep -Eq '\([0-9]+\): hybrid[[:space:]]' <<<"$usvpose_inspect"; then
  extra_systems+=(hybrid)
else
  skip_notes+=("hybrid: not run: this build's usvpose has no algorithm=hybrid (gst-inspect-1.0 usvpose does not list it)")
  echo "run-suite.sh: ${skip_notes[-1]}" >&2
fi
# python3 with PyGObject's GStreamer, for cvtracker-log.py and camera-feed.py.
py=
for c in ${PYTHON:-/usr/bin/python3 python3}; do
  if "$c" -c 'import gi; gi.require_version("Gst", "1.0"); from gi.repository import Gst' 2>/dev/null; then
    py=$c
    break
  fi
done
if gst-inspect-1.0 cvtracker >/dev/null 2>&1; then
  if [[ -n $py ]]; then
    extra_systems+=(csrt kcf)
  else
    skip_notes+=("CSRT, KCF: not run: no python3 with PyGObject's GStreamer bindings (Debian: python3-gst-1.0) for tests/bench/cvtracker-log.py")
    echo "run-suite.sh: ${skip_notes[-1]}" >&2
  fi
else
  skip_notes+=("CSRT, KCF: not run: the cvtracker element is not installed (Debian: gstreamer1.0-opencv)")
  echo "run-suite.sh: ${skip_notes[-1]}" >&2
fi
# hybrid gets the true camera of every frame (camera-feed.py: an in-stream
# usvpose-camera event before each frame, from the truth's camera columns)
# when the element has the camera properties and PyGObject is there; each
# scene's truth must also have the camera columns.
camera_feed=0 camera_note=
if [[ " ${extra_systems[*]:-} " != *" hybrid "* ]]; then
  :
elif ! grep -Eq '^[[:space:]]+camera-pitch[[:space:]]*:' <<<"$usvpose_inspect"; then
  camera_note="hybrid: run without the true camera: this build's usvpose has no camera-pitch property (gst-inspect-1.0 usvpose does not list it), so no heading or ground figures from the camera"
elif [[ -z $py ]]; then
  camera_note="hybrid: run without the true camera: no python3 with PyGObject's GStreamer bindings (Debian: python3-gst-1.0) for tests/bench/camera-feed.py"
else
  camera_feed=1
fi
[[ -n $camera_note ]] && { skip_notes+=("$camera_note"); echo "run-suite.sh: $camera_note" >&2; }
feed_py=$ROOT/tests/bench/camera-feed.py
tracker_py=$ROOT/tests/bench/cvtracker-log.py

generator=scene
if [[ -x $scene_bin ]]; then
  mapfile -t all_scenes < <("$scene_bin" --list)
  ((${#all_scenes[@]})) || { echo "run-suite.sh: usvpose-scene --list printed no scene" >&2; exit 1; }
else
  echo "run-suite.sh: $scene_bin is not built; the sample clip stands in as the scene 'sample'" >&2
  generator=sample
  all_scenes=(sample)
  [[ -x $sample_bin ]] || { echo "run-suite.sh: $sample_bin is missing too" >&2; exit 1; }
fi
# One-line summaries for the report (name, frames, text), when the generator
# gives them.
describe=$out/scenes.txt
if [[ $generator == scene ]]; then
  gen_sum=$(md5sum <"$scene_bin" | cut -d' ' -f1)
  "$scene_bin" --describe >"$describe" 2>/dev/null || : >"$describe"
else
  gen_sum=$(md5sum <"$sample_bin" | cut -d' ' -f1)
  echo "sample - the built-in sample clip of usvpose-sample (a red boat on textured water, always in view)" >"$describe"
fi

if [[ -n $scenes_arg ]]; then
  IFS=, read -ra scenes <<<"$scenes_arg"
  for s in "${scenes[@]}"; do
    [[ " ${all_scenes[*]} " == *" $s "* ]] || {
      echo "run-suite.sh: unknown scene '$s' (known: ${all_scenes[*]})" >&2
      exit 2
    }
  done
else
  scenes=("${all_scenes[@]}")
fi

elapsed() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.3f", b - a }'; }

# The first visible frame of a ground truth and its box, as
# "frame bx by bw bh" (empty fields when the truth has no box).
first_visible() {
  awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
           $c["visible"] == 1 {
             printf "%s %s %s %s %s\n", $c["frame"],
               (c["bx"] ? $c["bx"] : ""), (c["by"] ? $c["by"] : ""),
               (c["bw"] ? $c["bw"] : ""), (c["bh"] ? $c["bh"] : ""); exit }' "$1"
}

# The central third of a box (at least 2 x 2 px), as x,y,w,h.
central_third() {
  awk -v x="$1" -v y="$2" -v w="$3" -v h="$4" 'BEGIN {
    cw = int(w / 3 + 0.5); if (cw < 2) cw = 2
    ch = int(h / 3 + 0.5); if (ch < 2) ch = 2
    printf "%d,%d,%d,%d\n", int(x + w / 2 - cw / 2 + 0.5), int(y + h / 2 - ch / 2 + 0.5), cw, ch }'
}

# Runs a command --repeat times (its log removed before each run) and sets
# best_s to the fastest wall-clock time; on a failed run best_s is empty and
# it returns 1.
timed_best() {
  local log=$1 err=$2 k t t0
  shift 2
  best_s=
  for ((k = 0; k < repeat; k++)); do
    rm -f "$log"
    t0=$EPOCHREALTIME
    if "$@" >/dev/null 2>"$err"; then
      t=$(elapsed "$t0" "$EPOCHREALTIME")
      if [[ -z $best_s ]] || awk -v a="$t" -v b="$best_s" 'BEGIN { exit !(a < b) }'; then
        best_s=$t
      fi
    else
      best_s=
      return 1
    fi
  done
}

# The runs: one per seed (without --seeds, one in the output folder itself,
# with the options as given).
run_seeds=() run_dirs=()
if [[ -n $seeds_arg ]]; then
  IFS=, read -ra run_seeds <<<"$seeds_arg"
  # usvpose-scene's options in a fixed order: --width, --height, --frames,
  # then --seed (the clip cache compares them as text).
  base_opts=()
  for o in --width --height --frames; do
    for ((i = 0; i < ${#scene_opts[@]}; i += 2)); do
      [[ ${scene_opts[i]} == "$o" ]] && base_opts=("${base_opts[@]}" "$o" "${scene_opts[i+1]}")
    done
  done
  for sd in "${run_seeds[@]}"; do run_dirs+=("$out/seed$sd"); done
else
  seed_given=default
  for ((i = 0; i < ${#scene_opts[@]}; i += 2)); do
    [[ ${scene_opts[i]} == --seed ]] && seed_given=${scene_opts[i+1]}
  done
  run_seeds=("$seed_given")
  run_dirs=("$out")
fi

summary=$out/summary.tsv
systems=$out/systems.tsv
printf 'seed\tdir\tscene\tstatus\twidth\theight\tframes\tfirst_visible\troi\tgen_s\tdecode_s\tthresholding_s\thistogramming_s\tscore_json\tscore_md\tplot\tnote\n' >"$summary"
printf 'seed\tscene\tsystem\tstatus\tseconds\tscore_json\tpart\tscore_md\tframes_csv\tnote\n' >"$systems"
failures=0

for ((ri = 0; ri < ${#run_seeds[@]}; ri++)); do
seed=${run_seeds[ri]} dir=${run_dirs[ri]}
if [[ -n $seeds_arg ]]; then
  run_opts=("${base_opts[@]}" --seed "$seed")
  echo "=== seed $seed ($dir)"
else
  run_opts=("${scene_opts[@]}")
fi
mkdir -p "$dir"
for name in "${scenes[@]}"; do
  echo "== $name"
  clip=$dir/$name.mp4 gt=$dir/$name.gt.csv params=$dir/$name.params
  # A clip is reused while the generator (the same binary) and its options
  # are the same.
  want="generator=$generator $gen_sum ${run_opts[*]:-}"
  gen_s=cached note=
  if [[ ! -s $clip || ! -s $gt || ! -f $params || $(cat "$params") != "$want" ]]; then
    rm -f "$clip" "$gt" "$params"
    t0=$EPOCHREALTIME
    if [[ $generator == scene ]]; then
      ok=1; "$scene_bin" "$name" --out "$dir" "${run_opts[@]}" || ok=0
    else
      ok=1
      "$sample_bin" --out "$clip" --truth "$dir/sample.truth.csv" "${run_opts[@]}" || ok=0
      if ((ok)); then
        # The sample's truth (frame,x,y,theta,...) in the scene format: the boat
        # is always visible; no box (the selection is the sample's own).
        awk -F, 'NR == 1 { print "frame,visible,x,y,theta,heading,bx,by,bw,bh,area"; next }
                 { printf "%s,1,%s,%s,%s,,,,,,\n", $1, $2, $3, $4 }' "$dir/sample.truth.csv" >"$gt"
      fi
    fi
    t1=$EPOCHREALTIME
    if ((!ok)) || [[ ! -s $clip || ! -s $gt ]]; then
      echo "run-suite.sh: $name: generating the clip failed" >&2
      printf '%s\t%s\t%s\tno clip\t\t\t\t\t\t\t\t\t\t\t\t\t\n' "$seed" "$dir" "$name" >>"$summary"
      failures=$((failures + 1))
      continue
    fi
    gen_s=$(elapsed "$t0" "$t1")
    echo "$want" >"$params"
  fi

  frames=$(($(wc -l <"$gt") - 1))

  fv= bx= by= bw= bh=
  read -r fv bx by bw bh < <(first_visible "$gt") || true
  roi=
  if [[ $generator == sample ]]; then
    roi=$("$sample_bin" --print-roi "${run_opts[@]}")
    note="selection: usvpose-sample --print-roi"
  elif [[ -n ${fv:-} && -n ${bw:-} ]]; then
    roi=$(central_third "$bx" "$by" "$bw" "$bh")
    ((fv == 0)) || note="the boat first shows in frame $fv; the selection is applied to frame 0"
  else
    note="the boat is never visible: no selection"
  fi

  decode_pipeline=(filesrc "location=$clip" ! qtdemux ! h264parse ! avdec_h264)
  decode_s=
  for ((k = 0; k < repeat; k++)); do
    t0=$EPOCHREALTIME
    if ! gst-launch-1.0 -v "${decode_pipeline[@]}" ! fakesink >"$dir/$name.decode.out" 2>&1; then
      # A failed decode's time is not the decoder's: no time, so the
      # element-alone rates are unknown, and the run counts as failed.
      decode_s=
      echo "run-suite.sh: $name: the decode-only run failed (see $dir/$name.decode.out); its time and the element-alone rates are unknown" >&2
      note="${note:+$note; }the decode-only run failed: decode time and element-alone rates unknown"
      failures=$((failures + 1))
      break
    fi
    t=$(elapsed "$t0" "$EPOCHREALTIME")
    if [[ -z $decode_s ]] || awk -v a="$t" -v b="$decode_s" 'BEGIN { exit !(a < b) }'; then
      decode_s=$t
    fi
  done
  # The decoded size, from the caps that -v prints.
  width= height=
  read -r width height < <(grep -m1 -o 'video/x-raw.*' "$dir/$name.decode.out" |
    sed -n 's/.*width=(int)\([0-9]*\).*height=(int)\([0-9]*\).*/\1 \2/p') || true
  width=${width:-} height=${height:-}

  declare -A secs=()
  ran=1
  for alg in thresholding histogramming; do
    log=$dir/$name.$alg.jsonl
    props=(algorithm=$alg "pose-log=$log")
    [[ $alg == histogramming && -n $roi ]] && props+=("roi=<$roi>")
    if timed_best "$log" "$dir/$name.$alg.err" \
        gst-launch-1.0 -q "${decode_pipeline[@]}" ! usvpose "${props[@]}" ! fakesink; then
      secs[$alg]=$best_s
      echo "   $alg: ${secs[$alg]} s ($(grep -c '"tracking"' "$log" || true) of $frames frames tracking)"
    else
      echo "run-suite.sh: $name: the $alg pipeline failed; see $dir/$name.$alg.err" >&2
      secs[$alg]=
      ran=0
      break
    fi
  done

  # hybrid, CSRT, KCF: each run and scored alone.
  for sys in "${extra_systems[@]}"; do
    log=$dir/$name.$sys.jsonl err=$dir/$name.$sys.err label=$sys
    sys_note= status=ok t=
    score_args=()
    case $sys in
      hybrid)
        if ((camera_feed)) && [[ $(head -n1 "$gt") == *camera_pitch*camera_roll*camera_hfov*camera_altitude* ]]; then
          # The same pipeline with the truth's camera sent before each frame.
          if timed_best "$log" "$err" "$py" "$feed_py" --clip "$clip" --truth "$gt" \
              --log "$log" --set algorithm=hybrid; then
            t=$best_s
            sys_note="given the true camera of each frame (camera-feed.py)"
            # With the camera's position it sent its compass heading too: the
            # element's angles on the water are then from north.
            [[ $(head -n1 "$gt") == *camera_yaw*camera_x*camera_y* ]] && score_args=(--from-north)
          else
            status=failed
          fi
        else
          ((camera_feed)) && sys_note="run without the true camera: the truth has no camera columns"
          if timed_best "$log" "$err" gst-launch-1.0 -q "${decode_pipeline[@]}" \
              ! usvpose algorithm=hybrid "pose-log=$log" ! fakesink; then
            t=$best_s
          else
            status=failed
          fi
        fi ;;
      csrt|kcf)
        label=${sys^^}
        if [[ -z ${fv:-} || -z ${bw:-} ]]; then
          status=skipped sys_note="no first box: the boat is never visible, or the truth has no box"
        elif timed_best "$log" "$err" "$py" "$tracker_py" --clip "$clip" --log "$log" \
            --algorithm "$label" --box "$bx,$by,$bw,$bh" --init-frame "$fv"; then
          t=$best_s
          sys_note="started on frame $fv with the truth's box $bx,$by,$bw,$bh (as given to cvtracker: $(sed -n 's/.* with box //p' "$err"))"
        else
          status=failed
        fi ;;
    esac
    sjson=$dir/$name.$sys.score.json smd=$dir/$name.$sys.score.md sframes=$dir/$name.$sys.frames.csv
    if [[ $status == failed ]]; then
      echo "run-suite.sh: $name: the $label run failed; see $err" >&2
      failures=$((failures + 1))
    elif [[ $status == ok ]]; then
      echo "   $label: $t s ($(grep -c '"tracking"' "$log" || true) of $frames frames tracking)"
      if ! "$score_bin" --truth "$gt" --poses "$log" --label "$label" --seconds "$t" \
          "${score_args[@]}" --json-out "$sjson" --markdown-out "$smd" --frames-out "$sframes" >/dev/null; then
        echo "run-suite.sh: $name: scoring $label failed" >&2
        status="score failed"
        failures=$((failures + 1))
      fi
    fi
    printf '%s\t%s\t%s\t%s\t%s\t%s\t\t%s\t%s\t%s\n' "$seed" "$name" "$label" "$status" "$t" \
      "$sjson" "$smd" "$sframes" "$sys_note" >>"$systems"
  done

  if ((!ran)); then
    printf '%s\t%s\t%s\tpipeline failed\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t\t\t\t%s\n' "$seed" \
      "$dir" "$name" "$width" "$height" "$frames" "${fv:-}" "$roi" "$gen_s" "$decode_s" \
      "${secs[thresholding]}" "${secs[histogramming]}" "$note" >>"$summary"
    for alg in thresholding histogramming; do
      printf '%s\t%s\t%s\tfailed\t%s\t\t\t\t\t\n' "$seed" "$name" "$alg" "${secs[$alg]}" >>"$systems"
    done
    failures=$((failures + 1))
    unset secs
    continue
  fi

  json=$dir/$name.score.json md=$dir/$name.score.md pframes=$dir/$name.pair.frames.csv
  # The plots of the first seed only (the report shows that seed's scenes).
  png= plot_args=()
  if ((ri == 0)); then
    png=$images/$name.png
    plot_args=(--plot "$png" --title "$name: ${width}x${height}, $frames frames")
  fi
  if "$score_bin" --truth "$gt" \
      --poses "$dir/$name.thresholding.jsonl" --label thresholding --seconds "${secs[thresholding]}" \
      --compare "$dir/$name.histogramming.jsonl" --compare-label histogramming \
      --compare-seconds "${secs[histogramming]}" \
      --json-out "$json" --markdown-out "$md" --frames-out "$pframes" "${plot_args[@]}" >/dev/null; then
    status=ok
  else
    echo "run-suite.sh: $name: scoring failed" >&2
    status="score failed"
    failures=$((failures + 1))
  fi
  printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$seed" "$dir" \
    "$name" "$status" "$width" "$height" "$frames" "${fv:-}" "$roi" "$gen_s" "$decode_s" \
    "${secs[thresholding]}" "${secs[histogramming]}" "$json" "$md" "$png" "$note" >>"$summary"
  printf '%s\t%s\tthresholding\t%s\t%s\t%s\ta\t%s\t%s\t\n' "$seed" "$name" "$status" \
    "${secs[thresholding]}" "$json" "$md" "$pframes" >>"$systems"
  printf '%s\t%s\thistogramming\t%s\t%s\t%s\tb\t%s\t%s\t%s\n' "$seed" "$name" "$status" \
    "${secs[histogramming]}" "$json" "$md" "$pframes" "${roi:+selection $roi}" >>"$systems"
  unset secs
done
done

total_s=$(elapsed "$t_start" "$EPOCHREALTIME")
load_end=$(cut -d' ' -f1-3 /proc/loadavg 2>/dev/null || echo unknown)
commit=$(git -C "$ROOT" rev-parse --short HEAD 2>/dev/null || echo unknown)
dirty=$(git -C "$ROOT" status --porcelain --untracked-files=no 2>/dev/null | head -c1)
[[ -n $dirty ]] && commit="$commit (with uncommitted changes)"
cpu=$(awk -F': *' '/^model name/ { print $2; exit }' /proc/cpuinfo 2>/dev/null || true)
command="tests/bench/run-suite.sh"
((quick)) && command+=" --quick"
[[ -n $scenes_arg ]] && command+=" --scenes $scenes_arg"
((repeat > 1)) && command+=" --repeat $repeat"
for ((i = 0; i < ${#scene_opts[@]}; i += 2)); do
  [[ $quick == 1 && " --width 320 --height 192 --frames 24 " == *" ${scene_opts[i]} ${scene_opts[i+1]} "* ]] ||
    command+=" ${scene_opts[i]} ${scene_opts[i+1]}"
done
[[ -n $seeds_arg ]] && command+=" --seeds $seeds_arg"
skip_text=$(printf '%s\n' "${skip_notes[@]}")

python3 - "$summary" "$results" "$images" "$generator" "$commit" "$(nproc)" "${cpu:-unknown}" \
  "$total_s" "$command" "$describe" "$load_start" "$load_end" "$systems" "$seeds_arg" \
  "$skip_text" <<'PY'
import bisect, csv, json, math, os, re, sys

(summary, results, images, generator, commit, ncpu, cpu, total_s, command, describe,
 load_start, load_end, systems_tsv, seeds_arg, skip_text) = sys.argv[1:16]
skip_notes = [l for l in skip_text.split("\n") if l.strip()]
about = {}
for line in open(describe):
    m = re.match(r"(\S+)\s+(?:\d+ frames|-)\s+(.*)", line.rstrip("\n"))
    if m:
        about[m.group(1)] = m.group(2)
all_rows = list(csv.DictReader(open(summary), delimiter="\t"))
sys_rows = list(csv.DictReader(open(systems_tsv), delimiter="\t"))
seeds = []
for r in all_rows + sys_rows:
    if r["seed"] not in seeds:
        seeds.append(r["seed"])
multi = bool(seeds_arg)
# The two-algorithm tables and the per-scene sections: the first seed.
first_seed = seeds[0] if seeds else ""
rows = [r for r in all_rows if r["seed"] == first_seed]
res_dir = os.path.dirname(os.path.abspath(results))

# The paper's Table 3 (Dufek & Murphy): per trial, thresholding / histogramming.
PAPER = {
    "ex_mean": [(440, 15), (15, 8), (311, 7), (100, 43)],
    "ex_median": [(51, 13), (9, 6), (10, 6), (47, 27)],
    "ex_sd": [(434, 9), (51, 5), (385, 4), (126, 44)],
    "etheta_mean": [(0.462, 0.134), (0.178, 0.180), (0.480, 0.365), (0.141, 0.183)],
    "etheta_median": [(0.243, 0.076), (0.099, 0.119), (0.271, 0.147), (0.037, 0.044)],
    "etheta_sd": [(0.485, 0.163), (0.260, 0.202), (0.477, 0.427), (0.251, 0.325)],
    "update_rate_hz": [(5, 7), (6, 8), (2, 3), (11, 14)],
}
TRIALS = [
    "1: lake, handheld camera 2 m up, up to 85° from nadir, boat up to 23 m",
    "2: flood water, moving drone 5–15 m up, boat up to 70 m",
    "3: lake, static drone 30 m up, boat up to 100 m, clouds",
    "4: indoor, close viewpoints all around a still boat, 640p RTSP",
]
METRICS = [
    ("ex_mean", "e_x mean (px)", 2), ("ex_median", "e_x median (px)", 2),
    ("ex_sd", "e_x SD (px)", 2), ("etheta_mean", "e_θ mean (rad)", 3),
    ("etheta_median", "e_θ median (rad)", 3), ("etheta_sd", "e_θ SD (rad)", 3),
    ("update_rate_hz", "update rate (poses/s)", 1),
    ("process_rate_hz", "processing rate (frames/s)", 1),
]

def num(v, d):
    return "—" if v is None else ("%.*f" % (d, v))

def pair(a, b, d):
    return "%s / %s" % (num(a, d), num(b, d))

def paper_cell(k, i):
    if k not in PAPER:
        return ""
    t, h = PAPER[k][i]
    d = 3 if k.startswith("etheta") else 0
    return "%s / %s" % (num(t, d), num(h, d))

scored = []
for r in rows:
    if r["status"] == "ok":
        with open(r["score_json"]) as f:
            r["score"] = json.load(f)
        with open(r["score_md"]) as f:
            r["md"] = f.read()
        scored.append(r)

def rel(p):
    return os.path.relpath(p, res_dir)

L = []
w = L.append
w("<!-- results:begin -->")
w("<!-- Written by %s; everything down to results:end is replaced when it runs again. -->" % command)
w("")
w("Run: `%s`, commit %s, %s cores (%s); %s s in all; load average (1, 5, 15 min) "
  "%s at the start, %s at the end — on a shared machine the times, and so the rates, "
  "are only as good as that." % (command, commit, ncpu, cpu, total_s, load_start, load_end))
if generator == "sample":
    w("")
    w("**The benchmark scene generator (`usvpose-scene`) was not built: the only scene is "
      "the built-in sample clip of `usvpose-sample`.** Its truth has no visibility or box "
      "(the boat is always in view), so lost, false and re-acquisition figures say little.")
w("")

# ---------------------------------------------------------------------------
# Every system, pooled over the scenes and seeds, from the per-frame CSVs.
SYSTEMS = ["thresholding", "histogramming", "hybrid", "CSRT", "KCF"]

def read_frames(path, label):
    with open(path) as f:
        return [r for r in csv.DictReader(f) if r["label"] == label]

runs = {}  # (seed, scene, system) -> frames, score, seconds
for r in sys_rows:
    if r["status"] != "ok":
        continue
    with open(r["score_json"]) as f:
        js = json.load(f)
    if r["part"] == "b":
        js = js["compare"]["b"]
    runs[(r["seed"], r["scene"], r["system"])] = {
        "frames": read_frames(r["frames_csv"], r["system"]), "score": js,
        "seconds": float(r["seconds"]) if r["seconds"] else None}
sys_notes = {}
for r in sys_rows:
    if r["status"] != "ok":
        sys_notes.setdefault(r["system"], []).append(
            "%s%s: %s%s" % (r["scene"], " (seed %s)" % r["seed"] if multi else "", r["status"],
                            ", " + r["note"] if r["note"] else ""))

def auroc(pos, neg):
    if not pos or not neg:
        return None
    neg = sorted(neg)
    wins = 0.0
    for v in pos:
        lo, hi = bisect.bisect_left(neg, v), bisect.bisect_right(neg, v)
        wins += lo + 0.5 * (hi - lo)
    return wins / (len(pos) * len(neg))

def mean(v):
    return sum(v) / len(v) if v else None

def median(v):
    if not v:
        return None
    v = sorted(v)
    h = len(v) // 2
    return v[h] if len(v) % 2 else (v[h - 1] + v[h]) / 2

def pct(a, b):
    return 100.0 * a / b if b else None

def fnum(f, k):
    """A per-frame CSV number, or None (empty, or a column an older scorer
    did not write)."""
    v = f.get(k)
    return float(v) if v else None

def pool(items):
    ex, et, con, coff, reacq = [], [], [], [], []
    n = vis = inv = lost = false = tracked = off = 0
    secs, timed = 0.0, True
    # The heading and the water (the scorer's reports_* say whether the log
    # gives them at all: not reported, rather than 0).
    eh, eg, egp, egt, egh, geo, geop = [], [], [], [], [], [], []
    moving = moving_h = 0
    rep_h = any(it["score"].get("reports_heading") for it in items)
    rep_g = any(it["score"].get("reports_ground") for it in items)
    rep_geo = any(it["score"].get("reports_geo") for it in items)
    for it in items:
        for f in it["frames"]:
            if f["visible"] == "1" and f["tracking"] == "1":
                h = fnum(f, "eheading")
                if h is not None:
                    eh.append(h)
                if f.get("moving") == "1":
                    moving += 1
                    moving_h += h is not None
                for k, lst in (("eground", eg), ("eground_pct", egp), ("eground_theta", egt),
                               ("eground_heading", egh), ("egeo", geo), ("egeo_pct", geop)):
                    v = fnum(f, k)
                    if v is not None:
                        lst.append(v)
            v, t, on = f["visible"] == "1", f["tracking"] == "1", f["on_target"] == "1"
            n += 1
            vis += v
            inv += not v
            lost += v and not t
            false += t and not v
            if v and t:
                tracked += 1
                off += not on
                if f["ex"]:
                    ex.append(float(f["ex"]))
                if f["etheta"]:
                    et.append(float(f["etheta"]))
            if t and f["confidence"]:
                (con if on else coff).append(float(f["confidence"]))
        reacq += it["score"].get("reacquire_frames", [])
        if it["seconds"]:
            secs += it["seconds"]
        else:
            timed = False
    ge = [c for c in con if c >= 0.5], [c for c in coff if c >= 0.5]
    finite = [r for r in reacq if r is not None]
    return {
        "runs": len(items), "frames": n, "visible": vis, "invisible": inv, "scored": len(ex),
        "ex_mean": mean(ex), "ex_median": median(ex), "etheta_mean": mean(et),
        "etheta_n": len(et), "lost": lost, "lost_pct": pct(lost, vis), "false": false,
        "false_pct": pct(false, inv), "tracked": tracked, "off": off,
        "off_pct": pct(off, tracked), "reacq_n": len(reacq),
        "reacq_never": len(reacq) - len(finite),
        "reacq_worst": None if len(finite) < len(reacq) or not reacq else max(finite),
        "reacq_worst_finite": max(finite) if finite else None,
        "conf_n": len(con) + len(coff), "conf_ge": len(ge[0]) + len(ge[1]),
        "conf_on_pct": pct(len(ge[0]), len(ge[0]) + len(ge[1])), "auroc": auroc(con, coff),
        "fps": n / secs if timed and secs > 0 else None,
        "reports_heading": rep_h, "reports_ground": rep_g, "reports_geo": rep_geo,
        "heading_n": len(eh), "heading_median": median(eh),
        "moving": moving, "moving_heading": moving_h,
        "heading_coverage_pct": pct(moving_h, moving) if rep_h else None,
        "heading_flips_pct": pct(sum(1 for v in eh if v > math.pi / 2), len(eh)),
        "ground_n": len(eg), "ground_mean": mean(eg), "ground_pct_mean": mean(egp),
        "ground_theta_mean": mean(egt), "ground_theta_n": len(egt),
        "ground_heading_median": median(egh), "ground_heading_n": len(egh),
        "geo_n": len(geo), "geo_mean": mean(geo), "geo_pct_mean": mean(geop),
    }

scene_names = []
for r in all_rows:
    if r["scene"] not in scene_names:
        scene_names.append(r["scene"])
pooled = {}
for sy in SYSTEMS:
    items = [v for (sd, sc, s2), v in runs.items() if s2 == sy]
    pooled[sy] = pool(items) if items else None

def f_or(v, d, suffix=""):
    return "—" if v is None else "%.*f%s" % (d, v, suffix)

def frac_cell(p, a, b):
    return "—" if p[b] == 0 else "%.2f (%d / %d)" % (100.0 * p[a] / p[b], p[a], p[b])

def reacq_cell(p):
    if not p["reacq_n"]:
        return "— (never visible)"
    if p["reacq_never"] == p["reacq_n"]:
        return "never (%d appearances)" % p["reacq_n"]
    if p["reacq_never"]:
        return "never (%d of %d appearances; otherwise at most %s)" % (
            p["reacq_never"], p["reacq_n"], f_or(p["reacq_worst_finite"], 0))
    return "%d (%d appearances)" % (p["reacq_worst"], p["reacq_n"])

def heading_cell(p, v):
    return v if p["reports_heading"] else "not reported"

def ground_cell(p, v):
    return v if p["reports_ground"] else "not reported"

def geo_cell(p):
    """The latitude/longitude error: mean m (% of range)."""
    if not p["reports_geo"]:
        return "not reported"
    return "—" if not p["geo_n"] else "%.3f (%s)" % (p["geo_mean"], f_or(p["geo_pct_mean"], 2, " %"))

POOL_ROWS = [
    ("runs (scene × seed)", lambda p: str(p["runs"])),
    ("frames (visible / not visible)", lambda p: "%d (%d / %d)" % (p["frames"], p["visible"], p["invisible"])),
    ("e_x mean (px)", lambda p: f_or(p["ex_mean"], 2)),
    ("e_x median (px)", lambda p: f_or(p["ex_median"], 2)),
    ("e_θ mean (rad)", lambda p: f_or(p["etheta_mean"], 3) if p["etheta_n"] or not p["scored"]
        else "— (no θ)"),
    ("lost, % of visible frames", lambda p: frac_cell(p, "lost", "visible")),
    ("tracked while not visible, % of invisible frames", lambda p: frac_cell(p, "false", "invisible")),
    ("off target, % of tracked frames (visible and tracking)", lambda p: frac_cell(p, "off", "tracked")),
    ("worst frames to re-acquire", reacq_cell),
    ("tracking frames with a confidence", lambda p: str(p["conf_n"]) if p["conf_n"] else "— (no confidence)"),
    ("on target at confidence ≥ 0.5, %", lambda p: "—" if not p["conf_ge"] else
        "%.2f (of %d)" % (p["conf_on_pct"], p["conf_ge"])),
    ("confidence AUROC, on vs off target", lambda p: f_or(p["auroc"], 3)),
    ("frames/s, whole pipeline (pooled)", lambda p: f_or(p["fps"], 1)),
    ("heading error median (rad)", lambda p: heading_cell(p, f_or(p["heading_median"], 3))),
    ("heading coverage while moving > 0.5 m/s, %", lambda p: heading_cell(
        p, "—" if p["heading_coverage_pct"] is None else "%.1f (%d / %d)" % (
            p["heading_coverage_pct"], p["moving_heading"], p["moving"]))),
    ("heading flips (error > π/2), % of frames with a heading",
        lambda p: heading_cell(p, f_or(p["heading_flips_pct"], 1))),
    ("ground position error mean, m (% of range)", lambda p: ground_cell(
        p, "—" if not p["ground_n"] else "%.3f (%s)" % (
            p["ground_mean"], f_or(p["ground_pct_mean"], 2, " %")))),
    ("ground axis error mean (rad)", lambda p: ground_cell(p, f_or(p["ground_theta_mean"], 3))),
    ("ground heading error median (rad)",
        lambda p: ground_cell(p, f_or(p["ground_heading_median"], 3))),
    ("geodetic position error mean, m (% of range)", geo_cell),
]

def pooled_table():
    w("| | " + " | ".join(SYSTEMS) + " |")
    w("|---|" + "---:|" * len(SYSTEMS))
    for label, f in POOL_ROWS:
        w("| %s | %s |" % (label, " | ".join(
            f(pooled[sy]) if pooled[sy] else "not run" for sy in SYSTEMS)))

def targets_table():
    h, c = pooled.get("hybrid"), pooled.get("CSRT")
    w("| target (issue 9) | hybrid | within |")
    w("|---|---:|---|")
    def line(label, value, ok):
        w("| %s | %s | %s |" % (label, value, "—" if ok is None else ("yes" if ok else "**no**")))
    def le(v, lim):
        return None if v is None else v <= lim
    def ge(v, lim):
        return None if v is None else v >= lim
    line("mean e_x ≤ 3 px", f_or(h["ex_mean"], 2, " px"), le(h["ex_mean"], 3))
    line("median e_x ≤ 2 px", f_or(h["ex_median"], 2, " px"), le(h["ex_median"], 2))
    line("mean e_θ ≤ 0.10 rad", f_or(h["etheta_mean"], 3, " rad"), le(h["etheta_mean"], 0.10))
    line("lost ≤ 2 % of visible frames", f_or(h["lost_pct"], 2, " %"), le(h["lost_pct"], 2))
    line("tracked while not visible ≤ 5 % of invisible frames",
         f_or(h["false_pct"], 2, " %") if h["invisible"] else "— (no invisible frame)",
         le(h["false_pct"], 5))
    line("off target ≤ 1 % of tracked frames", f_or(h["off_pct"], 2, " %"), le(h["off_pct"], 1))
    rq = h["reacq_worst"]
    line("re-acquire within 15 frames (worst appearance)",
         reacq_cell(h), None if not h["reacq_n"] else (rq is not None and rq <= 15))
    line("on target at confidence ≥ 0.5 ≥ 99 %", f_or(h["conf_on_pct"], 2, " %"),
         ge(h["conf_on_pct"], 99))
    line("confidence AUROC ≥ 0.95", f_or(h["auroc"], 3), ge(h["auroc"], 0.95))
    if c:
        line("mean e_x below CSRT's (%s)" % f_or(c["ex_mean"], 2, " px"), f_or(h["ex_mean"], 2, " px"),
             None if h["ex_mean"] is None or c["ex_mean"] is None else h["ex_mean"] < c["ex_mean"])
        line("lost % below CSRT's (" + f_or(c["lost_pct"], 2, " %") + ")",
             f_or(h["lost_pct"], 2, " %"),
             None if h["lost_pct"] is None or c["lost_pct"] is None else h["lost_pct"] < c["lost_pct"])
    else:
        line("better than CSRT (mean e_x and lost %)", "— (CSRT not run)", None)

def hybrid_rows():
    w("| scene | seed | frames (visible) | e_x mean (px) | e_x median (px) | e_θ mean (rad) | lost % | tracked not visible % | off target % | re-acquire (frames, per appearance) | on target at conf ≥ 0.5 % | AUROC | frames/s |")
    w("|---|---|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|")
    for sd in seeds:
        for sc in scene_names:
            it = runs.get((sd, sc, "hybrid"))
            if not it:
                continue
            p = pool([it])
            re_ = ", ".join("never" if v is None else str(v) for v in it["score"]["reacquire_frames"]) or "—"
            w("| %s | %s | %d (%d) | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
                sc, sd, p["frames"], p["visible"], f_or(p["ex_mean"], 2), f_or(p["ex_median"], 2),
                f_or(p["etheta_mean"], 3), f_or(p["lost_pct"], 1), f_or(p["false_pct"], 1),
                f_or(p["off_pct"], 1), re_, f_or(p["conf_on_pct"], 1), f_or(p["auroc"], 3),
                f_or(p["fps"], 1)))

def hybrid_ground_rows():
    w("| scene | seed | e_θ mean, image (rad) | ground axis error mean (rad) | ground heading error median (rad) | ground position error mean, m (% of range) | heading error median (rad) | heading coverage while moving, % | heading flips % |")
    w("|---|---|---:|---:|---:|---:|---:|---:|---:|")
    for sd in seeds:
        for sc in scene_names:
            it = runs.get((sd, sc, "hybrid"))
            if not it:
                continue
            p = pool([it])
            w("| %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
                sc, sd, f_or(p["etheta_mean"], 3),
                ground_cell(p, f_or(p["ground_theta_mean"], 3)),
                ground_cell(p, f_or(p["ground_heading_median"], 3)),
                ground_cell(p, "—" if not p["ground_n"] else "%.3f (%s)" % (
                    p["ground_mean"], f_or(p["ground_pct_mean"], 2, " %"))),
                heading_cell(p, f_or(p["heading_median"], 3)),
                heading_cell(p, f_or(p["heading_coverage_pct"], 1)),
                heading_cell(p, f_or(p["heading_flips_pct"], 1))))

def per_scene_systems():
    w("| scene | " + " | ".join(SYSTEMS) + " |")
    w("|---|" + "---:|" * len(SYSTEMS))
    for sc in scene_names:
        cells = []
        for sy in SYSTEMS:
            items = [v for (sd, s1, s2), v in runs.items() if s1 == sc and s2 == sy]
            if not items:
                cells.append("—")
                continue
            p = pool(items)
            cells.append("%s / %s / %s" % (f_or(p["ex_mean"], 1), f_or(p["lost_pct"], 0),
                                           f_or(p["off_pct"], 0)))
        w("| %s | %s |" % (sc, " | ".join(cells)))

w("### All systems, pooled over every scene%s" % (" and seed" if multi else ""))
w("")
w("Every frame of every scene%s in one sample per system: e_x and e_θ over the frames where "
  "the boat is visible and the system tracks, each rate over its own frames. thresholding "
  "with every property at its default; histogramming given the central third of the truth's "
  "box in the first visible frame; hybrid with no selection and every property at its "
  "default; CSRT and KCF (OpenCV's trackers, gst-plugins-bad's `cvtracker`) started on the "
  "truth's whole box in the first visible frame — they report no angle (no e_θ) and no "
  "confidence, and nothing for the frame they start on (one lost frame, re-acquired after 1, "
  "per clip). Off target: visible and tracking, the centre outside the truth's box; for the "
  "confidence a tracking frame while the boat is not visible is off target too." % (
      (" and seed (" + ", ".join(seeds) + ")") if multi else ""))
w("")
pooled_table()
w("")
for note in skip_notes:
    w("- " + note + ".")
for sy in SYSTEMS:
    for note in sys_notes.get(sy, []):
        w("- %s: %s." % (sy, note))
if skip_notes or sys_notes:
    w("")
w("### hybrid against the targets of issue 9")
w("")
if pooled.get("hybrid"):
    w("Pooled as above. *within* only says whether the figure is inside the target.")
    w("")
    targets_table()
    w("")
    w("#### hybrid per scene%s" % (" and seed" if multi else ""))
    w("")
    hybrid_rows()
    w("")
    w("#### hybrid on the image and on the water, per scene%s" % (" and seed" if multi else ""))
    w("")
    w("The image axis error e_θ beside the errors of the pose on the water (the ground frame "
      "of docs/scenes.md: from the camera's nadir point, x forward, y right), over the frames "
      "where the boat is visible and hybrid tracks; the heading coverage over those where the "
      "boat also moves faster than 0.5 m/s, flips: heading error > π/2. *not reported*: the "
      "pose log gives no such field.%s" % (
          " hybrid was given the true camera of each frame (camera-feed.py)." if any(
              r["system"] == "hybrid" and "true camera of each frame" in r["note"]
              for r in sys_rows) else " hybrid was not given the camera (see the notes above)."))
    w("")
    hybrid_ground_rows()
else:
    w("hybrid was not run (%s)." % ("; ".join(n.split(": ", 1)[1] for n in skip_notes
                                             if n.startswith("hybrid")) or "no run succeeded"))
w("")
w("### All systems per scene")
w("")
w("Each cell: e_x mean (px) / lost (%% of visible frames) / off target (%% of tracked frames)%s." %
  (", pooled over the seeds" if multi else ""))
w("")
per_scene_systems()
w("")
w("### The paper's Table 3 beside ours")
w("")
if multi:
    w("Seed %s only (the tables above pool every seed)." % first_seed)
    w("")
w("Each cell is thresholding / histogramming. The paper's figures are from its four "
  "field trials; ours from the synthetic scene made after each (`trialN`), scored on the "
  "frames where the boat is visible and the element tracks.")
w("")

def metric_rows(cols):
    """cols: list of (header, kind, data): kind 'paper' (trial index) or 'ours' (row)."""
    head = [""] + [c[0] for c in cols]
    w("| " + " | ".join(head) + " |")
    w("|---|" + "---:|" * (len(head) - 1))
    for k, label, d in METRICS:
        cells = [label]
        for _, kind, data in cols:
            if kind == "paper":
                cells.append(paper_cell(k, data))
            else:
                a, b = data["score"], data["score"]["compare"]["b"]
                cells.append(pair(a.get(k), b.get(k), d))
        w("| " + " | ".join(cells) + " |")
    for label, f in EXTRA:
        cells = [label]
        for _, kind, data in cols:
            cells.append("" if kind == "paper" else
                         "%s / %s" % (f(data["score"]), f(data["score"]["compare"]["b"])))
        w("| " + " | ".join(cells) + " |")

EXTRA = [
    ("scored frames (of visible)", lambda m: "%d (%d)" % (m["scored_frames"], m["visible_frames"])),
    ("lost frames", lambda m: str(m["lost_frames"])),
    ("false frames", lambda m: str(m["false_frames"])),
    ("off-target frames", lambda m: str(m["off_target_frames"])),
]
by_name = {r["scene"]: r for r in scored}
cols = []
for i in range(4):
    cols.append(("paper %d" % (i + 1), "paper", i))
    r = by_name.get("trial%d" % (i + 1))
    if r:
        cols.append(("ours: trial%d" % (i + 1), "ours", r))
others = [r for r in scored if not re.fullmatch(r"trial[1-4]", r["scene"])]
metric_rows(cols)
w("")
w("Paper trials: " + "; ".join(TRIALS) + ".")
w("")
if others:
    w("### The other scenes")
    w("")
    w("Conditions the paper did not test (below); cells again thresholding / histogramming.")
    w("")
    metric_rows([(r["scene"], "ours", r) for r in others])
    w("")
w("| scene | what it shows |")
w("|---|---|")
for r in rows:
    w("| %s | %s |" % (r["scene"], about.get(r["scene"], "")))
w("")
w("### Thresholding against histogramming")
w("")
w("H: thresholding's error is lower than histogramming's (the paper found the "
  "opposite). F: two-tailed F-test for equal variances; t: one-tailed (left) Welch "
  "t-test with Satterthwaite's degrees of freedom.")
w("")
w("| scene | error | F | df | p (F) | t | df | p (t) |")
w("|---|---|---:|---:|---:|---:|---:|---:|")

def fp(p):
    if p is None:
        return "—"
    return "%.2e" % p if 0 < p < 1e-4 else "%.4f" % p

for r in scored:
    c = r["score"]["compare"]
    for key, label in (("ex", "e_x"), ("etheta", "e_θ")):
        t = c[key]
        df = "—" if t["f_df1"] is None else "%d, %d" % (t["f_df1"], t["f_df2"])
        w("| %s | %s | %s | %s | %s | %s | %s | %s |" % (
            r["scene"], label, num(t["f"], 3), df, fp(t["f_p"]), num(t["t"], 3),
            num(t["t_df"], 1), fp(t["t_p"])))
w("")
w("### Runs")
w("")
w("Wall-clock seconds: the scene generator (cached: the clip was reused), decoding "
  "alone, and each algorithm's whole pipeline (decoding included); the update and "
  "processing rates above divide by the latter. \"Element alone\" divides the frames "
  "by the difference of the pipeline's time and the decode-only time: a rough figure "
  "from two single runs.")
w("")
w("| scene | seed | status | size | frames | first visible | selection (x,y,w,h) | generate (s) | decode (s) | thresholding (s) | histogramming (s) | hybrid (s) | CSRT (s) | KCF (s) | element alone, T / H (frames/s) | note |")
w("|---|---|---|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---|")
sys_secs = {(r["seed"], r["scene"], r["system"]): (r["seconds"] if r["status"] == "ok" else r["status"])
            for r in sys_rows}

def element_rate(r, alg):
    # Frames per second of the element alone: the pipeline's time less the
    # decode-only run's (a rough figure: both are single wall-clock runs).
    # Without a decode time (the decode-only run failed) it is unknown.
    if not r["decode_s"]:
        return "unknown"
    try:
        d = float(r[alg + "_s"]) - float(r["decode_s"])
        return "%.1f" % (int(r["frames"]) / d) if d > 0 else "—"
    except ValueError:
        return "—"

for r in all_rows:
    size = "%sx%s" % (r["width"], r["height"]) if r["width"] else ""
    w("| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s / %s | %s |" % (
        r["scene"], r["seed"], r["status"], size, r["frames"], r["first_visible"], r["roi"] or "—",
        r["gen_s"], r["decode_s"] or "unknown", r["thresholding_s"], r["histogramming_s"],
        *(sys_secs.get((r["seed"], r["scene"], sy), "—") or "—" for sy in ("hybrid", "CSRT", "KCF")),
        element_rate(r, "thresholding"), element_rate(r, "histogramming"), r["note"]))
w("")
w("### Per scene")
if multi:
    w("")
    w("Seed %s." % first_seed)
for r in scored:
    w("")
    w("#### %s" % r["scene"])
    w("")
    if about.get(r["scene"]):
        w(about[r["scene"]] + ".")
        w("")
    w(r["md"].rstrip())
    w("")
    w("![%s: error over time](%s)" % (r["scene"], rel(r["plot"])))
w("")
w("<!-- results:end -->")
generated = "\n".join(L) + "\n"

TEMPLATE = """# Benchmark results

What `usvpose` achieves today on the benchmark scenes, measured by
`tests/bench/run-suite.sh`. These numbers are the baseline that later work on
robustness and speed has to beat.

%s"""
text = None
if os.path.exists(results):
    old = open(results).read()
    m = re.search(r"<!-- results:begin -->.*?<!-- results:end -->\n?", old, re.S)
    if m:
        text = old[:m.start()] + generated + old[m.end():]
if text is None:
    text = TEMPLATE % generated
with open(results, "w") as f:
    f.write(text)
print("run-suite.sh: wrote %s (%d of %d scenes scored%s)" % (
    results, len(scored), len(rows), ", seed %s; %d seeds in all" % (first_seed, len(seeds)) if multi else ""))
PY

echo "run-suite.sh: outputs in $out; plots in $images; $total_s s"
if ((failures)); then
  echo "run-suite.sh: $failures scene(s) could not be run or scored" >&2
  exit 1
fi
