#!/usr/bin/env bash
# run-sanitizers.sh: the test suite under AddressSanitizer + UndefinedBehavior-
# Sanitizer, a short libFuzzer run, or the element tests under valgrind
# memcheck.
#
#   tests/reliability/run-sanitizers.sh              # ASan+UBSan, every suite
#   tests/reliability/run-sanitizers.sh --quick      # ASan+UBSan: element, reliability, fuzz
#   tests/reliability/run-sanitizers.sh --suite reliability --suite element
#   tests/reliability/run-sanitizers.sh --valgrind   # valgrind, suites element + reliability
#   tests/reliability/run-sanitizers.sh --valgrind --suite reliability
#   tests/reliability/run-sanitizers.sh --fuzz       # clang: ASan+UBSan on element,
#                                                    # reliability, and 25 s of
#                                                    # libFuzzer per fuzz target
#
# ASan mode configures (once) and builds ASAN_BUILD_DIR (default build-asan)
# with meson's `-Db_sanitize=address,undefined -Db_lundef=false`, then runs
# `meson test` there. Leaks are checked (LeakSanitizer) in every test
# program that is itself built with the sanitizers; the suites that run
# programs that are not (install: gst-inspect-1.0 and cc; pipelines:
# gst-launch-1.0 and python3) get the ASan and UBSan runtimes preloaded, so
# memory errors in the plugin are still caught there, without leak checks of
# those programs. UBSan halts on the first report, so any report fails its
# test. tests/reliability/lsan.supp lists the few leaks that are GLib's and
# GStreamer's, not ours.
#
# Fuzz mode (what tests/run.sh runs after the main suite) is ASan mode
# built by clang (CC=clang CXX=clang++, Debian's clang and
# libclang-rt-14-dev) with -Dfuzzing=true in FUZZ_BUILD_DIR (default
# build-fuzz; llvm-symbolizer from llvm-14 names the functions in the
# reports): the fuzz suite there runs libFuzzer on each target for 25 s
# (tests/fuzz/meson.build) instead of replaying the seed corpus. Without
# --suite it runs the --quick suites.
#
# Valgrind mode configures (once) and builds VALGRIND_BUILD_DIR (default
# build-valgrind) as a plain debugoptimized build and runs the suites with
# meson's test setup 'valgrind' (tests/reliability/meson.build): memcheck
# with --leak-check=full, definite leaks and memory errors are errors, with
# GLib's glib.supp and tests/reliability/valgrind.supp. The 8K frames test
# (minutes under valgrind) and the H.264 files test (x264 and libav use
# instructions valgrind 3.19 cannot run) are skipped there; ASan covers them.
#
# GStreamer note: the plugin scanner (gst-plugin-scanner) is not built with
# ASan and can't load the instrumented plugin, so in ASan mode plugins are
# scanned in the test process (GST_REGISTRY_FORK=no); the registries the
# tests use are built once, before the run, without leak checks, so that
# the system's plugins (whose loading leaks) are not loaded during the tests.
#
# The last line is "sanitizers: N passed, N failed" (valgrind: "valgrind: ...");
# exits non-zero when a test failed or none ran.
#
# Environment: ASAN_BUILD_DIR, FUZZ_BUILD_DIR, VALGRIND_BUILD_DIR, NUM_PROCESSES (default 2),
# TIMEOUT_MULTIPLIER (default 4 for ASan, 30 for valgrind).
set -uo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
cd "$ROOT" || exit 1
HERE=tests/reliability

mode=asan
suites=()
quick_suites=(--suite element --suite reliability --suite fuzz)
while (($#)); do
  case $1 in
    --valgrind) mode=valgrind ;;
    --quick) suites+=("${quick_suites[@]}") ;;
    --fuzz) mode=fuzz ;;
    --suite) suites+=(--suite "$2"); shift ;;
    -h|--help) awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; exit 0 ;;
    *) echo "run-sanitizers.sh: unknown argument $1" >&2; exit 2 ;;
  esac
  shift
done
jobs=${NUM_PROCESSES:-2}
start=$(date +%s)

count_tests() {  # count-tests.py --log ... arguments
  python3 "$ROOT/tests/count-tests.py" "$@"
}

if [[ $mode == valgrind ]]; then
  command -v valgrind >/dev/null || { echo "run-sanitizers.sh: valgrind is not installed (apt-get install valgrind)" >&2; exit 1; }
  B=${VALGRIND_BUILD_DIR:-build-valgrind}
  [[ -f $B/build.ninja ]] || meson setup "$B" >/dev/null || exit 1
  ninja -C "$B" || exit 1
  ((${#suites[@]})) || suites=(--suite element --suite reliability)
  rm -f "$B/meson-logs/testlog-valgrind.json"
  meson test -C "$B" --no-rebuild --setup valgrind --print-errorlogs --num-processes "$jobs" \
    --timeout-multiplier "${TIMEOUT_MULTIPLIER:-30}" "${suites[@]}"
  count_tests --label valgrind --log "meson test --setup valgrind" $? \
    "$B/meson-logs/testlog-valgrind.json" ""
  rc=$?
  echo "valgrind: $(( $(date +%s) - start )) s"
  exit $rc
fi

setup_args=(-Db_sanitize=address,undefined -Db_lundef=false)
if [[ $mode == fuzz ]]; then
  for tool in clang clang++; do
    command -v $tool >/dev/null || { echo "run-sanitizers.sh: $tool is not installed (apt-get install clang libclang-rt-14-dev)" >&2; exit 1; }
  done
  B=${FUZZ_BUILD_DIR:-build-fuzz}
  export CC=clang CXX=clang++
  # clang's runtimes name functions through llvm-symbolizer; without it
  # the reports are bare addresses and lsan.supp's names match nothing.
  if [[ -z ${ASAN_SYMBOLIZER_PATH:-} ]]; then
    for s in llvm-symbolizer llvm-symbolizer-14 /usr/lib/llvm-14/bin/llvm-symbolizer; do
      if command -v "$s" >/dev/null; then ASAN_SYMBOLIZER_PATH=$(command -v "$s"); break; fi
    done
  fi
  [[ -n ${ASAN_SYMBOLIZER_PATH:-} ]] || { echo "run-sanitizers.sh: llvm-symbolizer is not installed (apt-get install llvm-14)" >&2; exit 1; }
  export ASAN_SYMBOLIZER_PATH
  setup_args+=(-Dfuzzing=true)
  ((${#suites[@]})) || suites=("${quick_suites[@]}")
  for s in "${suites[@]}"; do
    [[ $s == install || $s == pipelines ]] && { echo "run-sanitizers.sh: --fuzz runs programs built by clang only; suite $s needs the gcc ASan mode" >&2; exit 2; }
  done
else
  B=${ASAN_BUILD_DIR:-build-asan}
fi
if [[ ! -f $B/build.ninja ]]; then
  meson setup "$B" "${setup_args[@]}" >/dev/null || exit 1
else
  # A folder configured some other way (no sanitizers, another compiler,
  # no fuzzing) would quietly test something else.
  python3 - "$B" "$mode" <<'PY' || exit 1
import json, subprocess, sys
b, mode = sys.argv[1], sys.argv[2]
intro = lambda what: json.loads(subprocess.check_output(["meson", "introspect", what, b]))
opts = {o["name"]: o["value"] for o in intro("--buildoptions")}
# (fuzzing=true is only accepted by a compiler with libFuzzer: clang.)
want = {"b_sanitize": "address,undefined", "fuzzing": mode == "fuzz"}
bad = ["%s=%s" % (k, opts.get(k)) for k, v in want.items() if opts.get(k) != v]
if bad:
    sys.exit("run-sanitizers.sh: %s is configured for something else (%s); remove it or "
             "name another folder" % (b, ", ".join(bad)))
PY
fi
ninja -C "$B" || exit 1
built=$(date +%s)
# Logs of an earlier run must not be counted again.
rm -f "$B"/meson-logs/sanitizers{,-preload,-all}.json

export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
# Slow unwinding: Debian's GLib has no frame pointers, and the suppressions
# need whole allocation stacks.
export ASAN_OPTIONS=detect_leaks=1:fast_unwind_on_malloc=0:detect_stack_use_after_return=0
export LSAN_OPTIONS=suppressions=$ROOT/$HERE/lsan.supp:print_suppressions=0
export GST_REGISTRY_FORK=no

# The registries the tests name (GST_REGISTRY_1_0 in their environment),
# built now by an instrumented program with leak checks off.
scanner=$B/$HERE/rel-control
python3 - "$B" <<'PY' | while IFS=$'\t' read -r reg path; do
import json, subprocess, sys
tests = json.loads(subprocess.check_output(["meson", "introspect", "--tests", sys.argv[1]]))
seen = set()
for t in tests:
    env = t.get("env") or {}
    reg = env.get("GST_REGISTRY_1_0")
    if reg and reg not in seen:
        seen.add(reg)
        print("%s\t%s" % (reg, env.get("GST_PLUGIN_PATH_1_0", "")))
PY
  GST_REGISTRY_1_0=$reg GST_PLUGIN_PATH_1_0=$path ASAN_OPTIONS=detect_leaks=0 \
    GST_CHECKS=none-registry-only "$scanner" >/dev/null 2>&1 || true
done

if ((${#suites[@]})); then
  leak_suites=("${suites[@]}")
  preload_suites=()
else
  mapfile -t all < <(meson introspect --tests "$B" | python3 -c '
import json, sys
print("\n".join(sorted({s.split(":")[-1] for t in json.load(sys.stdin) for s in t["suite"]})))')
  leak_suites=() preload_suites=()
  for s in "${all[@]}"; do
    case $s in
      install|pipelines) preload_suites+=(--suite "$s") ;;
      *) leak_suites+=(--suite "$s") ;;
    esac
  done
fi

logs=()
meson test -C "$B" --no-rebuild --print-errorlogs --num-processes "$jobs" \
  --timeout-multiplier "${TIMEOUT_MULTIPLIER:-4}" --logbase sanitizers "${leak_suites[@]}"
stages=(--log "meson test" $? "$B/meson-logs/sanitizers.json" "")
logs+=("$B/meson-logs/sanitizers.json")
if ((${#preload_suites[@]})); then
  preload="$(gcc -print-file-name=libasan.so):$(gcc -print-file-name=libubsan.so)"
  ASAN_OPTIONS=detect_leaks=0:detect_stack_use_after_return=0 LD_PRELOAD=$preload \
    meson test -C "$B" --no-rebuild --print-errorlogs --num-processes "$jobs" \
    --timeout-multiplier "${TIMEOUT_MULTIPLIER:-4}" --logbase sanitizers-preload \
    "${preload_suites[@]}"
  stages+=(--log "meson test (preloaded)" $? "$B/meson-logs/sanitizers-preload.json" "")
  logs+=("$B/meson-logs/sanitizers-preload.json")
fi
# Both logs in one, for tests/run.sh.
cat "${logs[@]}" 2>/dev/null > "$B/meson-logs/sanitizers-all.json"
echo "sanitizers: build $(( built - start )) s, tests $(( $(date +%s) - built )) s"
count_tests --label sanitizers "${stages[@]}"
