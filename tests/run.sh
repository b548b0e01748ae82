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
# Then tests/count-tests.py counts the results of both runs
# (BUILD_DIR/meson-logs/testlog.json and
# FUZZ_BUILD_DIR/meson-logs/sanitizers-all.json; a test of the second run is
# named with a "sanitizers/" prefix) against tests/expected-tests.txt, the
# list of every test each stage must run. Its last line is
#
#   N passed, N failed
#
# where OK and EXPECTEDFAIL count as passed and everything else (FAIL,
# TIMEOUT, ERROR, UNEXPECTEDPASS and also SKIP) as failed, and so does a
# listed test that did not run (its suite was not built: an optional
# package was missing at configure time) or a test that ran but is not
# listed. Test cases a program left out (GST_CHECKS_IGNORE) are reported as
# skipped, apart. A stage that could not run at all (its build failed)
# counts as one failed test. Exits non-zero when any test failed or when no
# test ran. With --no-sanitizers step 3 is left out (and its tests are not
# expected), and a line says so before the counts.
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

stages=(--log "meson test" "$meson_rc" "$testlog" "")
if ((sanitizers)); then
  fuzzlog=$FUZZ_BUILD_DIR/meson-logs/sanitizers-all.json
  rm -f "$fuzzlog"
  bash tests/reliability/run-sanitizers.sh --fuzz
  stages+=(--log "run-sanitizers.sh --fuzz" $? "$fuzzlog" "sanitizers/")
else
  echo "run.sh: the sanitizer and fuzzing stage was left out (--no-sanitizers)"
fi
python3 tests/count-tests.py --label run.sh --bare-total --expect tests/expected-tests.txt \
  "${stages[@]}"
