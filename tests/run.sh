#!/usr/bin/env bash
# run.sh: builds the project and runs the whole test suite.
#
#   tests/run.sh                   # everything (what CI runs)
#   tests/run.sh --no-sanitizers   # the main suite only (local iterations)
#
# 1. pipelines/setup.sh --tests (packages, meson setup, ninja of BUILD_DIR;
#    without --tests when the sanitizer stage is left out).
# 2. meson test -C BUILD_DIR --print-errorlogs --num-processes 2: every suite
#    of the normal build.
# 3. tests/reliability/run-sanitizers.sh --fuzz: a clang build with
#    AddressSanitizer + UndefinedBehaviorSanitizer and libFuzzer
#    (FUZZ_BUILD_DIR, default build-fuzz) runs the element and reliability
#    suites again, and each fuzz target for 25 s of libFuzzer.
#
# Then it counts the results of both runs (BUILD_DIR/meson-logs/testlog.json
# and FUZZ_BUILD_DIR/meson-logs/sanitizers-all.json; a test of the second
# run is named with a "sanitizers/" prefix). Its last line is
#
#   N passed, N failed
#
# where OK and EXPECTEDFAIL count as passed and everything else (FAIL,
# TIMEOUT, ERROR, UNEXPECTEDPASS and also SKIP) as failed. A stage that could
# not run at all (its build failed) counts as one failed test. Exits non-zero
# when any test failed or when no test ran. With --no-sanitizers step 3 is
# left out, and the last line says so before the counts.
#
# Environment:
#   BUILD_DIR       build folder (default: build, relative to the repository root)
#   FUZZ_BUILD_DIR  the sanitizer and fuzzing build (default: build-fuzz)
set -uo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT" || exit 1
export BUILD_DIR=${BUILD_DIR:-build}
export FUZZ_BUILD_DIR=${FUZZ_BUILD_DIR:-build-fuzz}

sanitizers=1
while (($#)); do
  case $1 in
    --no-sanitizers) sanitizers=0 ;;
    -h|--help) awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; exit 0 ;;
    *) echo "run.sh: unknown argument $1" >&2; exit 2 ;;
  esac
  shift
done

setup_args=()
((sanitizers)) && setup_args=(--tests)
if ! bash pipelines/setup.sh "${setup_args[@]}"; then
  echo "run.sh: pipelines/setup.sh failed; no tests ran" >&2
  echo "0 passed, 0 failed"
  exit 1
fi

testlog=$BUILD_DIR/meson-logs/testlog.json
rm -f "$testlog"
meson test -C "$BUILD_DIR" --print-errorlogs --num-processes 2
meson_rc=$?

fuzzlog=
fuzz_rc=0
if ((sanitizers)); then
  fuzzlog=$FUZZ_BUILD_DIR/meson-logs/sanitizers-all.json
  rm -f "$fuzzlog"
  bash tests/reliability/run-sanitizers.sh --fuzz
  fuzz_rc=$?
fi

python3 - "$testlog" "$meson_rc" "$fuzzlog" "$fuzz_rc" <<'PY'
import json, os, sys

passed, failed = [], []

def count(path, rc, prefix, stage):
    ran, bad = 0, 0
    if os.path.exists(path):
        with open(path) as f:
            for line in f:
                try:
                    t = json.loads(line)
                except ValueError:
                    continue
                if not isinstance(t, dict):
                    continue
                ran += 1
                name, result = prefix + t.get("name", "?"), t.get("result", "?")
                ok = result in ("OK", "EXPECTEDFAIL")
                bad += not ok
                (passed if ok else failed).append((name, result))
    if ran == 0:
        # Nothing ran: the stage's build or set-up failed.
        failed.append((stage, "ran no test, exit code %d" % rc))
    elif rc != 0 and bad == 0:
        failed.append((stage, "exit code %d" % rc))

count(sys.argv[1], int(sys.argv[2]), "", "meson test")
skipped_sanitizers = not sys.argv[3]
if not skipped_sanitizers:
    count(sys.argv[3], int(sys.argv[4]), "sanitizers/", "run-sanitizers.sh --fuzz")
for name, result in failed:
    print("run.sh: not passed: %s (%s)" % (name, result))
if skipped_sanitizers:
    print("run.sh: the sanitizer and fuzzing stage was left out (--no-sanitizers)")
print("%d passed, %d failed" % (len(passed), len(failed)))
sys.exit(1 if failed or not passed else 0)
PY
