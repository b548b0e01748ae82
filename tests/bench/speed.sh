#!/usr/bin/env bash
# speed.sh: the speed benchmark (issue 11). Measures how fast usvpose is on
# one core, against what it has to beat, and prints the figures as a
# Markdown table (also written to OUT/speed.md). It is a benchmark: it
# judges no figure; it exits non-zero only when something could not run
# (a tool missing, a clip not made, a pipeline or the harness failing),
# after reporting what it could.
#
#   tests/bench/speed.sh [--frames N] [--frames-4k N] [--scene NAME]
#                        [--repeat R] [--core C] [--out DIR] [--size WxH]
#
#   --frames N      frames of the clip (default 90)
#   --frames-4k N   of those, the first N upscaled to twice the width and
#                   height, 3840x2160 (default 30; 0 leaves 4K out)
#   --scene NAME    the usvpose-scene scene (default trial3)
#   --repeat R      runs of each measurement, the fastest kept (default 3)
#   --core C        the CPU every measurement is pinned to (default 0)
#   --out DIR       clips, raw frames, logs and the table (default out/speed);
#                   the clip and the raw frames are reused while the options
#                   they were made with are unchanged
#   --size WxH      the clip's size (default 1920x1080; another size is for
#                   checking the script itself)
#
# Input, made once and cached in OUT:
#   1. usvpose-scene NAME --width 1920 --height 1080 --frames N renders the
#      clip (OUT/NAME.mp4, H.264, and its truth OUT/NAME.gt.csv);
#   2. it is decoded once (qtdemux ! h264parse ! avdec_h264) to raw I420,
#      OUT/NAME-1920x1080.i420;
#   3. its first --frames-4k frames are upscaled with videoscale (bilinear)
#      to OUT/NAME-3840x2160.i420: the 4K figures are of upscaled 1080p
#      frames, not of a 4K render (softer, so the colour maps can differ).
#
# Measurements, each pinned to one core (taskset -c C) with OpenCV on one
# thread (OPENCV_FOR_THREADS_NUM=1; the harness calls cv::setNumThreads(1)),
# each run R times and the best kept. Each gives the wall clock and the CPU
# time (user + system of the process; the harness: of its thread), which
# other work sharing the core does not lengthen; the ratios are of CPU times:
#   - the element alone: the time gst-launch-1.0 reports from PLAYING to EOS
#     of
#       filesrc ! rawvideoparse (I420) ! usvpose algorithm=A overlay=0 ! fakesink
#     less that of the same pipeline with identity for usvpose, per frame
#     (and the slowest run's); the CPU time of the whole run less that of a
#     run on the first 2 frames (filesrc num-buffers=2), per other frame, so
#     that loading the plugins is left out, less the same of identity;
#     A = hybrid (the default), thresholding, histogramming (roi = the
#     truth's box in the first frame where the boat is visible);
#   - the vision core alone (build/tests/bench/speed/usvpose-speed, linked
#     to the core library): PoseEstimator::process on the same frames for
#     each algorithm, and hybrid with reset() before every frame (every frame
#     a whole-frame search: the boat is never acquired); the allocations per
#     frame after a 10-frame warm-up (a counting operator new / malloc), and
#     the peak RSS of the process;
#   - the reference: the paper's per-frame pipeline (GaussianBlur 21x21,
#     BGR to HSV, equalizeHist of V, the two red inRange or-ed, erode,
#     dilate, findContours, the largest contour, moments, fitEllipse) with
#     the element's default parameters, on the same frames converted to BGR
#     outside the timing (the conversion is timed apart, and so is the core's
#     own conversion, usvpose::to_bgr);
#   - gst-plugins-bad's cvtracker (KCF, CSRT, MedianFlow), started on the same
#     box, draw-rect=false, behind videoconvert to RGB (the format it takes),
#     on the 1920x1080 frames only; its time includes the conversion (usvpose
#     converts I420 itself), the conversion alone is listed too;
#   - filesrc ! decodebin ! usvpose ! fakesink (every property at its
#     default) against filesrc ! decodebin ! fakesink on the 1920x1080 clip:
#     the extra cost of the element in a decoding pipeline, in percent (CPU
#     times of the whole process, its start included; and in the steady
#     state: less the same pipelines stopped after their first frames by
#     identity eos-after behind the decoder).
#
# OUT/speed.tsv holds every raw figure (key, value), OUT/logs every run's
# output.
#
# Environment:
#   BUILD_DIR  build folder (default: build, relative to the repository root)
set -euo pipefail

usage() { sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed -e '$d' -e 's/^# \{0,1\}//'; }

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
cd "$ROOT"
build=${BUILD_DIR:-build}
[[ $build == /* ]] || build=$ROOT/$build

frames=90 frames4k=30 scene=trial3 repeat=3 core=0 out=out/speed W=1920 H=1080
while (($#)); do
  case $1 in
    --frames|--frames-4k|--scene|--repeat|--core|--out|--size)
      (($# >= 2)) || { echo "speed.sh: $1 needs a value" >&2; exit 2; }
      case $1 in
        --scene) scene=$2 ;;
        --out) out=$2 ;;
        --size) [[ $2 =~ ^([0-9]+)x([0-9]+)$ ]] && ((BASH_REMATCH[1] % 2 == 0 && BASH_REMATCH[2] % 2 == 0 &&
                  BASH_REMATCH[1] >= 32 && BASH_REMATCH[2] >= 32)) ||
                  { echo "speed.sh: --size: expected WxH, even, at least 32x32, got '$2'" >&2; exit 2; }
                W=${BASH_REMATCH[1]} H=${BASH_REMATCH[2]} ;;
        *) [[ $2 =~ ^[0-9]+$ ]] || { echo "speed.sh: $1: expected a number, got '$2'" >&2; exit 2; }
           case $1 in
             --frames) frames=$2 ;;
             --frames-4k) frames4k=$2 ;;
             --repeat) repeat=$2 ;;
             --core) core=$2 ;;
           esac ;;
      esac
      shift ;;
    -h|--help) usage; exit 0 ;;
    *) echo "speed.sh: unknown option '$1' (--help shows the options)" >&2; exit 2 ;;
  esac
  shift
done
((frames >= 12)) || { echo "speed.sh: --frames: at least 12 (10 are the allocation warm-up)" >&2; exit 2; }
((repeat >= 1)) || { echo "speed.sh: --repeat: at least 1" >&2; exit 2; }
((frames4k <= frames)) || { echo "speed.sh: --frames-4k can't exceed --frames ($frames)" >&2; exit 2; }

scene_bin=$build/tests/bench/scene/usvpose-scene
speed_bin=$build/tests/bench/speed/usvpose-speed
for f in "$scene_bin" "$speed_bin" "$build/gst/libgstusvpose.so"; do
  if [[ ! -x $f && ! -e $f ]]; then
    echo "speed.sh: $f is missing; build first (meson setup $build && ninja -C $build)" >&2
    exit 1
  fi
done
for tool in gst-launch-1.0 gst-inspect-1.0 taskset md5sum /usr/bin/python3; do
  command -v "$tool" >/dev/null || { echo "speed.sh: $tool is not installed" >&2; exit 1; }
done
if ! taskset -c "$core" true 2>/dev/null; then
  echo "speed.sh: can't pin to CPU $core (taskset -c $core failed); pick another with --core" >&2
  exit 1
fi

mkdir -p "$out/logs"
out=$(cd "$out" && pwd)
export GST_PLUGIN_PATH=$build/gst${GST_PLUGIN_PATH:+:$GST_PLUGIN_PATH}
export GST_REGISTRY_1_0=$out/registry.bin
if ! gst-inspect-1.0 usvpose >/dev/null 2>&1; then
  echo "speed.sh: the usvpose element is not found in $build/gst" >&2
  exit 1
fi
t_start=$EPOCHREALTIME

failures=()
fail() {
  failures+=("$1")
  echo "speed.sh: FAILED: $1" >&2
}

# results: one "key<TAB>value" a line, read by the table writer at the end.
results=$out/speed.tsv
: >"$results"
put() { printf '%s\t%s\n' "$1" "$2" >>"$results"; }

one_core=(taskset -c "$core" env OPENCV_FOR_THREADS_NUM=1)

# measure KEY LABEL [--short] PIPELINE...: runs gst-launch-1.0 with the
# pipeline R times on one core and records under KEY the fastest
# PLAYING-to-EOS time in seconds (gst-launch's "Execution ended after"),
# under KEY.worst the slowest and under KEY.cpu the least CPU time (user +
# system, the whole process: what the pipeline cost the core, whatever else
# ran on it meanwhile). With --short (a pipeline that starts with filesrc
# giving one frame a buffer) it also runs the pipeline R times on the first
# $short_frames frames only (filesrc num-buffers) and records the least CPU
# time of those under KEY.cpu_short: the difference is the CPU time of the
# other frames, without the process's start (loading the plugins) and the
# first frames. A failed run is reported with its command and the end of its
# log, and the function fails.
short_frames=2
measure() {
  local key=$1 label=$2
  shift 2
  if [[ $1 == --short ]]; then
    shift
    [[ $1 == filesrc ]] || { fail "$label: --short needs a pipeline starting with filesrc"; return 1; }
    measure_runs "$key" "$label" full "$@" || return 1
    measure_runs "$key.short" "$label.short" short filesrc num-buffers=$short_frames "${@:2}" ||
      return 1
    return 0
  fi
  measure_runs "$key" "$label" full "$@"
}

measure_runs() {
  local key=$1 label=$2 kind=$3
  shift 3
  local best= worst= cpu_best= i log t cpu
  for ((i = 1; i <= repeat; i++)); do
    log=$out/logs/$label.$i.log
    local TIMEFORMAT='%3U %3S'
    if ! { time "${one_core[@]}" gst-launch-1.0 "$@" >"$log" 2>&1; } 2>"$log.cpu"; then
      fail "$label: the pipeline failed (gst-launch-1.0 $*); the end of $log:"
      tail -n 5 "$log" | sed 's/^/    /' >&2
      return 1
    fi
    t=$(sed -n 's/^Execution ended after \([0-9]*\):\([0-9]*\):\([0-9.]*\)$/\1 \2 \3/p' "$log" |
        awk '{ printf "%.6f", $1 * 3600 + $2 * 60 + $3 }')
    cpu=$(awk 'NF == 2 { printf "%.3f", $1 + $2 }' "$log.cpu")
    if [[ -z $t || -z $cpu ]]; then
      fail "$label: no \"Execution ended after\" line from gst-launch-1.0 in $log, or no CPU time"
      return 1
    fi
    if [[ -z $best ]] || awk -v a="$t" -v b="$best" 'BEGIN { exit !(a < b) }'; then best=$t; fi
    if [[ -z $worst ]] || awk -v a="$t" -v b="$worst" 'BEGIN { exit !(a > b) }'; then worst=$t; fi
    if [[ -z $cpu_best ]] || awk -v a="$cpu" -v b="$cpu_best" 'BEGIN { exit !(a < b) }'; then
      cpu_best=$cpu
    fi
  done
  if [[ $kind == short ]]; then
    put "${key%.short}.cpu_short" "$cpu_best"
    put "${key%.short}.wall_short" "$best"
  else
    put "$key" "$best"
    put "$key.worst" "$worst"
    put "$key.cpu" "$cpu_best"
  fi
}

# Runs the harness on one core; sets harness_line to its key=value line.
harness_line=
harness() {
  local label=$1
  shift
  local log=$out/logs/$label.log
  harness_line=
  if ! "${one_core[@]}" "$speed_bin" --repeat "$repeat" "$@" >"$log" 2>&1; then
    fail "$label: usvpose-speed $* failed; the end of $log:"
    tail -n 5 "$log" | sed 's/^/    /' >&2
    return 1
  fi
  harness_line=$(grep '^mode=' "$log" | tail -n 1) || true
  if [[ -z $harness_line ]]; then
    fail "$label: usvpose-speed printed no figures (see $log)"
    return 1
  fi
}

# What a cached file was made from: kept in FILE.params, compared before
# reuse.
fresh() { [[ -s $1 && -f $1.params && $(cat "$1.params") == "$2" ]]; }

clip=$out/$scene.mp4 truth=$out/$scene.gt.csv
raw=$out/$scene-${W}x$H.i420
fs=$((W * H * 3 / 2))

# 1. The clip.
gen_params="scene $(md5sum <"$scene_bin" | cut -d' ' -f1) $scene --width $W --height $H --frames $frames"
if fresh "$clip" "$gen_params" && [[ -s $truth ]]; then
  echo "speed.sh: reusing $clip"
else
  echo "speed.sh: rendering $scene, ${W}x$H, $frames frames (a few minutes)..."
  rm -f "$clip" "$clip.params"
  if ! "$scene_bin" "$scene" --out "$out" --width $W --height $H --frames "$frames" \
      >"$out/logs/render.log" 2>&1; then
    echo "speed.sh: usvpose-scene $scene failed; the end of $out/logs/render.log:" >&2
    tail -n 5 "$out/logs/render.log" | sed 's/^/    /' >&2
    exit 1
  fi
  echo "$gen_params" >"$clip.params"
fi

# 2. Decoded once to raw I420.
raw_params="decoded $(md5sum <"$clip" | cut -d' ' -f1)"
if fresh "$raw" "$raw_params"; then
  echo "speed.sh: reusing $raw"
else
  echo "speed.sh: decoding $clip to raw I420"
  rm -f "$raw" "$raw.params"
  if ! gst-launch-1.0 -q filesrc location="$clip" ! qtdemux ! h264parse ! avdec_h264 \
      ! videoconvert ! video/x-raw,format=I420,width=$W,height=$H ! filesink location="$raw" \
      >"$out/logs/decode.log" 2>&1; then
    echo "speed.sh: decoding $clip failed; the end of $out/logs/decode.log:" >&2
    tail -n 5 "$out/logs/decode.log" | sed 's/^/    /' >&2
    exit 1
  fi
  echo "$raw_params" >"$raw.params"
fi
size=$(stat -c %s "$raw")
n=$((size / fs))
if ((n < 12 || size % fs)); then
  echo "speed.sh: $raw holds $size bytes, not a whole number (>= 12) of ${W}x$H I420 frames" >&2
  exit 1
fi
((frames4k <= n)) || frames4k=$n

# The selection (histogramming) and the trackers' first box: the truth's box
# in the first frame where the boat is visible.
read -r first_visible bx by bw bh < <(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
  $c["visible"] == 1 { print $c["frame"], $c["bx"], $c["by"], $c["bw"], $c["bh"]; exit }' "$truth") || true
if [[ -z ${bh:-} ]]; then
  echo "speed.sh: the boat is never visible in $truth" >&2
  exit 1
fi
((bw >= 2)) || bw=2
((bh >= 2)) || bh=2
put scene "$scene"
put size "${W}x$H"
put frames "$n"
put first_visible "$first_visible"
put box "$bx,$by,$bw,$bh"
put repeat "$repeat"
put short_frames "$short_frames"
put core "$core"

# 3. 4K: the first frames upscaled.
sizes=("${W}x$H")
if ((frames4k > 0)); then
  W4=$((2 * W)) H4=$((2 * H))
  raw4=$out/$scene-${W4}x$H4.i420
  up_params="upscaled videoscale $frames4k frames of $raw_params"
  if fresh "$raw4" "$up_params"; then
    echo "speed.sh: reusing $raw4"
  else
    echo "speed.sh: upscaling $frames4k frames to ${W4}x$H4 with videoscale"
    rm -f "$raw4" "$raw4.params"
    if ! gst-launch-1.0 -q filesrc location="$raw" blocksize=$fs num-buffers="$frames4k" \
        ! rawvideoparse format=i420 width=$W height=$H framerate=30/1 \
        ! videoscale ! video/x-raw,width=$W4,height=$H4 ! filesink location="$raw4" \
        >"$out/logs/upscale.log" 2>&1; then
      echo "speed.sh: upscaling failed; the end of $out/logs/upscale.log:" >&2
      tail -n 5 "$out/logs/upscale.log" | sed 's/^/    /' >&2
      exit 1
    fi
    echo "$up_params" >"$raw4.params"
  fi
  if (($(stat -c %s "$raw4") != frames4k * W4 * H4 * 3 / 2)); then
    echo "speed.sh: $raw4 is not $frames4k frames of ${W4}x$H4 I420" >&2
    exit 1
  fi
  sizes+=("${W4}x$H4")
  put size_up "${W4}x$H4"
  put frames_4k "$frames4k"
fi

# The element alone, per size and algorithm; the vision core and the
# reference per size and mode.
for sz in "${sizes[@]}"; do
  w=${sz%x*} h=${sz#*x}
  f=$out/$scene-$sz.i420
  count=$n
  [[ $sz == "${W}x$H" ]] || count=$frames4k
  scale=$((w / W))
  roi="$((bx * scale)),$((by * scale)),$((bw * scale)),$((bh * scale))"
  src=(filesrc location="$f" blocksize=$((w * h * 3 / 2)) ! rawvideoparse format=i420 width="$w"
       height="$h" framerate=30/1)
  echo "speed.sh: $sz, $count frames: pipelines"
  measure "identity.$sz" "identity-$sz" --short "${src[@]}" ! identity ! fakesink || true
  for alg in hybrid thresholding histogramming; do
    extra=()
    [[ $alg == histogramming ]] && extra=(roi="<$roi>")
    measure "element.$alg.$sz" "usvpose-$alg-$sz" --short "${src[@]}" ! usvpose algorithm=$alg \
      overlay=0 "${extra[@]}" ! fakesink || true
  done
  echo "speed.sh: $sz: the vision core and the reference (usvpose-speed)"
  bt=()
  ((h >= 720)) && bt=(--bt709)
  for mode in hybrid hybrid-search thresholding histogramming reference convert to-bgr; do
    extra=()
    [[ $mode == histogramming ]] && extra=(--roi "$roi")
    if harness "core-$mode-$sz" --raw "$f" --width "$w" --height "$h" --frames "$count" \
        --mode "$mode" "${bt[@]}" "${extra[@]}"; then
      put "core.$mode.$sz" "$harness_line"
    fi
  done
done

# cvtracker, at the clip's size only.
sz=${W}x$H
src=(filesrc location="$raw" blocksize=$fs ! rawvideoparse format=i420 width=$W height=$H
     framerate=30/1)
if gst-inspect-1.0 cvtracker >/dev/null 2>&1; then
  echo "speed.sh: $sz: cvtracker"
  measure "videoconvert.$sz" "videoconvert-$sz" --short "${src[@]}" ! videoconvert \
    ! video/x-raw,format=RGB ! fakesink || true
  for alg in KCF CSRT MedianFlow; do
    measure "cvtracker.$alg.$sz" "cvtracker-$alg-$sz" --short "${src[@]}" ! videoconvert \
      ! video/x-raw,format=RGB ! cvtracker algorithm=$alg draw-rect=false \
      object-initial-x="$bx" object-initial-y="$by" object-initial-width="$bw" \
      object-initial-height="$bh" ! fakesink || true
  done
else
  put cvtracker_missing "the cvtracker element is not installed (Debian: gstreamer1.0-opencv)"
  echo "speed.sh: cvtracker is not installed (Debian: gstreamer1.0-opencv); left out" >&2
fi

# The element behind decodebin, every property at its default.
echo "speed.sh: $sz: decodebin with and without usvpose"
# Each also stopped after its first frames (identity eos-after behind the
# decoder), so that the steady state can be told from the start: OpenCV's
# libraries take a while to load.
measure decodebin "decodebin-$sz" filesrc location="$clip" ! decodebin ! fakesink || true
measure_runs decodebin.short "decodebin-$sz.short" short filesrc location="$clip" ! decodebin \
  ! identity eos-after=$short_frames ! fakesink || true
measure decodebin_usvpose "decodebin-usvpose-$sz" filesrc location="$clip" ! decodebin \
  ! usvpose ! fakesink || true
measure_runs decodebin_usvpose.short "decodebin-usvpose-$sz.short" short filesrc \
  location="$clip" ! decodebin ! identity eos-after=$short_frames ! usvpose ! fakesink || true

put cpu "$(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -n 1)"
put cpus "$(nproc --all)"
put load "$(cut -d' ' -f1-3 /proc/loadavg)"
put seconds "$(awk -v a="$t_start" -v b="$EPOCHREALTIME" 'BEGIN { printf "%.0f", b - a }')"
put failures "${#failures[@]}"

/usr/bin/python3 - "$results" "$out/speed.md" <<'PY'
import sys

rows = [l.rstrip("\n").split("\t", 1) for l in open(sys.argv[1]) if "\t" in l]
r = dict(rows)
out = sys.argv[2]
n = int(r["frames"])
n4 = int(r.get("frames_4k", 0))
base = r["size"]
sizes = [base] + ([r["size_up"]] if n4 else [])
frames_of = {base: n}
if n4:
    frames_of[r["size_up"]] = n4
SHORT = int(r["short_frames"])
L = []
w = L.append


def label(sz):
    return sz.replace("x", "×")


def core(mode, sz):
    line = r.get("core.%s.%s" % (mode, sz))
    if not line:
        return None
    return dict(kv.split("=", 1) for kv in line.split())


def core_ms(mode, sz, kind="ms_per_frame"):
    c = core(mode, sz)
    return float(c[kind]) if c else None


def less(key, base_key, sz, kind=""):
    """ms/frame of pipeline `key` less pipeline `base_key`: kind "" the fastest
    wall-clock runs, ".cpu" the least CPU times, ".worst" the slowest run of
    `key` less the fastest of `base_key`, ".steady" the fastest wall-clock runs
    after the first frames (as ".cpu" does). None when either is missing."""
    if kind in (".cpu", ".steady"):
        # CPU (or, .steady, the wall clock): each pipeline's frames after the
        # first SHORT (its full run less its short run: no process start, no
        # first frames).
        full, short = (".cpu", ".cpu_short") if kind == ".cpu" else ("", ".wall_short")
        vals = [r.get(k) for k in (key + full, key + short, base_key + full, base_key + short)]
        if None in vals:
            return None
        a, a0, b, b0 = map(float, vals)
        return ((a - a0) - (b - b0)) * 1000.0 / (frames_of[sz] - SHORT)
    a = r.get(key + kind)
    b = r.get(base_key)
    if a is None or b is None:
        return None
    return (float(a) - float(b)) * 1000.0 / frames_of[sz]


def ms(v):
    return "—" if v is None else "%.1f" % v


def fps(v):
    return "—" if v is None or v <= 0 else "%.1f" % (1000.0 / v)


def ratio(a, b):
    return "—" if a is None or b is None or a <= 0 or b <= 0 else "%.2f×" % (a / b)


w("Scene `%s` (usvpose-scene), %d frames at %s decoded once to raw I420%s. "
  "Every figure on one core (`taskset -c %s`, OpenCV on one thread), the best of %s runs. "
  "CPU: %s (%s logical CPUs); load average at the end %s; %s s in all." % (
      r["scene"], n, label(base),
      "; %s: its first %d frames upscaled with videoscale (not a render at that size)" % (
          label(sizes[-1]), n4) if n4 else "",
      r["core"], r["repeat"], r["cpu"], r["cpus"], r["load"], r["seconds"]))
w("")
w("*ms/frame*: wall clock, the fastest run; *CPU ms/frame*: the least CPU time (user + "
  "system) of the runs, which other work sharing the core does not lengthen (for a pipeline: "
  "the whole run less a run on its first %d frames, over the other frames, so that the "
  "process's start and the first frames are left out); *slowest*: the "
  "slowest run's wall clock, to show how far that other work moved the figures. The ratios "
  "(*vs reference*, *hybrid / it*) are of CPU times." % SHORT)
w("")
w("**The element alone**: `filesrc ! rawvideoparse ! usvpose algorithm=A overlay=0 ! fakesink` "
  "less the same pipeline with `identity`, per frame; wall clock from PLAYING to EOS as "
  "gst-launch-1.0 reports it, CPU time of the whole gst-launch-1.0 process. histogramming's "
  "selection: the truth's box in frame %s, %s (scaled with the frame). *vs reference*: over "
  "the paper's pipeline (below) at the same size." % (r["first_visible"], r["box"]))
w("")
w("*steady*: the wall clock after the first %d frames (each pipeline's fastest run less its "
  "fastest run on its first %d frames), as for the CPU time: hybrid's first frames are "
  "whole-frame searches, which weigh on a short clip's mean." % (SHORT, SHORT))
w("")
w("| algorithm | size | ms/frame | fps | steady ms/frame | steady fps | CPU ms/frame | vs reference | slowest ms/frame |")
w("|---|---|---:|---:|---:|---:|---:|---:|---:|")
element_cpu = {}
for alg in ("hybrid", "thresholding", "histogramming"):
    for sz in sizes:
        k, b = "element.%s.%s" % (alg, sz), "identity.%s" % sz
        v, c, st = less(k, b, sz), less(k, b, sz, ".cpu"), less(k, b, sz, ".steady")
        element_cpu[(alg, sz)] = c
        w("| %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
            alg + (" (default)" if alg == "hybrid" else ""), label(sz), ms(v), fps(v), ms(st),
            fps(st), ms(c),
            ratio(c, core_ms("reference", sz, "cpu_ms_per_frame")), ms(less(k, b, sz, ".worst"))))
for sz in sizes:
    v = r.get("identity.%s" % sz)
    c = r.get("identity.%s.cpu" % sz)
    w("| *identity pipeline* | %s | %s | | | | %s | | |" % (
        label(sz), "%.3f s in all" % float(v) if v else "—", "%.3f s in all" % float(c) if c else "—"))
w("")
w("**The vision core alone** (`usvpose-speed`: `PoseEstimator::process` on the raw frames, "
  "`cv::setNumThreads(1)`; CPU time of the thread). *poses*: frames with a pose (tracking). "
  "*searching*: hybrid with `reset()` before every frame, so every frame is a whole-frame "
  "search and the boat is never acquired. *reference*: the paper's per-frame pipeline with "
  "the element's defaults (GaussianBlur 21×21, BGR→HSV, equalizeHist of V, inRange hue 0–10 "
  "and 160–179 with S 58–255, V 81–255, or, erode 2×2 ×2, dilate 16×16 ×2, findContours, "
  "largest contour, moments, fitEllipse) on frames converted to BGR outside the timing; that "
  "conversion is the *cvtColor* row; the core's own conversion, inside its figures, the "
  "*to_bgr* row. Allocations at %s: per frame, over the first pass after a 10-frame warm-up; "
  "≥ 64 KiB: how many of them are that large; peak RSS of the process (a frame buffer of the "
  "file included)." % label(base))
w("")
w("| mode | size | ms/frame | fps | CPU ms/frame | poses | vs reference | allocations/frame | "
  "bytes/frame | ≥ 64 KiB/frame | peak RSS (MiB) |")
w("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
modes = [("hybrid", "hybrid, tracking"), ("hybrid-search", "hybrid, searching"),
         ("thresholding", "thresholding"), ("histogramming", "histogramming"),
         ("reference", "reference (the paper's pipeline)"),
         ("convert", "cvtColor I420→BGR"), ("to-bgr", "to_bgr (the core's I420→BGR)")]
for mode, name in modes:
    for sz in sizes:
        c = core(mode, sz)
        if not c:
            w("| %s | %s |%s" % (name, label(sz), " — |" * 9))
            continue
        v, cpu = float(c["ms_per_frame"]), float(c["cpu_ms_per_frame"])
        poses = "—" if mode in ("convert", "to-bgr") else "%s of %s" % (c["tracking"], c["frames"])
        vs = "1" if mode == "reference" else ratio(cpu, core_ms("reference", sz, "cpu_ms_per_frame"))
        if sz == base:
            alloc = ["%.1f" % float(c["allocs_per_frame"]), "%.0f" % float(c["bytes_per_frame"]),
                     "%.2f" % float(c["big_per_frame"]), "%.0f" % (int(c["peak_rss_kib"]) / 1024.0)]
        else:
            alloc = [""] * 4
        w("| %s | %s | %s | %s | %s | %s | %s | %s |" % (
            name, label(sz), ms(v), fps(v), ms(cpu), poses, vs, " | ".join(alloc)))
w("")
sz = base
if "cvtracker_missing" in r:
    w("cvtracker: not run: %s." % r["cvtracker_missing"])
else:
    w("**gst-plugins-bad's cvtracker** at %s, started on the same box, `draw-rect=false`, "
      "behind `videoconvert ! video/x-raw,format=RGB` (it takes RGB only; usvpose converts I420 "
      "itself, inside its time): each less the identity pipeline; *alone*: less the "
      "videoconvert pipeline instead. *hybrid / it*: the element's hybrid CPU time (above) over "
      "the tracker's with its conversion." % label(sz))
    w("")
    w("| system | ms/frame (with videoconvert) | fps | CPU ms/frame | CPU ms/frame alone | hybrid / it |")
    w("|---|---:|---:|---:|---:|---:|")
    k, b = "videoconvert.%s" % sz, "identity.%s" % sz
    w("| videoconvert I420→RGB | %s | %s | %s | — | — |" % (
        ms(less(k, b, sz)), fps(less(k, b, sz)), ms(less(k, b, sz, ".cpu"))))
    for alg in ("KCF", "CSRT", "MedianFlow"):
        k = "cvtracker.%s.%s" % (alg, sz)
        v, c = less(k, b, sz), less(k, b, sz, ".cpu")
        w("| cvtracker %s | %s | %s | %s | %s | %s |" % (
            alg, ms(v), fps(v), ms(c), ms(less(k, "videoconvert.%s" % sz, sz, ".cpu")),
            ratio(element_cpu.get(("hybrid", sz)), c)))
w("")
w("**Behind decodebin** (`filesrc ! decodebin ! usvpose ! fakesink`, every property at its "
  "default, so the overlay is drawn, against `filesrc ! decodebin ! fakesink`; the H.264 clip "
  "at %s, the decoder on the same one core; *CPU*: of the whole process, its start "
  "included):" % label(base))
w("")
w("| pipeline | s | ms/frame | CPU s | CPU ms/frame |")
w("|---|---:|---:|---:|---:|")
for key, name in (("decodebin", "decodebin ! fakesink"),
                  ("decodebin_usvpose", "decodebin ! usvpose ! fakesink")):
    v, c = r.get(key), r.get(key + ".cpu")
    w("| %s | %s | %s | %s | %s |" % (
        name, "%.3f" % float(v) if v else "—", "%.1f" % (float(v) * 1000 / n) if v else "—",
        "%.3f" % float(c) if c else "—", "%.1f" % (float(c) * 1000 / n) if c else "—"))
if "decodebin" in r and "decodebin_usvpose" in r:
    a, b = float(r["decodebin"]), float(r["decodebin_usvpose"])
    ca, cb = float(r["decodebin.cpu"]), float(r["decodebin_usvpose.cpu"])
    w("| **extra cost of usvpose** | %+.0f %% | %.1f | %+.0f %% | %.1f |" % (
        (b - a) / a * 100, (b - a) * 1000 / n, (cb - ca) / ca * 100, (cb - ca) * 1000 / n))
w("")
steady = less("decodebin_usvpose", "decodebin", base, ".cpu")
if steady is not None and r.get("decodebin.cpu_short") is not None:
    dec = (float(r["decodebin.cpu"]) - float(r["decodebin.cpu_short"])) * 1000.0 / (n - SHORT)
    w("In the steady state (each run's CPU time less that of the same pipeline stopped after "
      "its first %d frames by `identity eos-after=%d` behind the decoder, over the other %d "
      "frames): decoding %.1f ms a frame, usvpose **%.1f ms more, %+.0f %%**." % (
          SHORT, SHORT, n - SHORT, dec, steady, steady / dec * 100 if dec > 0 else float("nan")))
    w("")
if int(r["failures"]):
    w("**%s measurement(s) failed** (see the log above); their cells are —." % r["failures"])
    w("")
text = "\n".join(L)
open(out, "w").write(text)
print(text)
PY
echo "speed.sh: wrote $out/speed.md (raw figures: $results; logs: $out/logs)"
if ((${#failures[@]})); then
  echo "speed.sh: ${#failures[@]} measurement(s) failed:" >&2
  printf '  %s\n' "${failures[@]}" >&2
  exit 1
fi
