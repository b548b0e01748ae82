#!/usr/bin/env bash
# run-fuzz.sh: fuzzes one target for a bounded time.
#
#   tests/fuzz/run-fuzz.sh FUZZER SEED_DIR WORK_DIR SECONDS [libFuzzer options...]
#
# FUZZER is a libFuzzer binary of a build configured with -Dfuzzing=true
# (tests/fuzz/meson.build says how). New inputs go to WORK_DIR (created; the
# seeds in SEED_DIR are read, never written); a crash is saved as
# WORK_DIR/crash-* and fails the run. The meson test 'fuzz-frame' /
# 'fuzz-props' calls this for 25 s; for a longer run:
#
#   tests/fuzz/run-fuzz.sh build-fuzz/tests/fuzz/fuzz-frame tests/fuzz/corpus/frame \
#       build-fuzz/tests/fuzz/work-frame 600
set -euo pipefail
fuzzer=$1 seeds=$2 work=$3 seconds=$4
shift 4
mkdir -p "$work"
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:fast_unwind_on_malloc=0}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$here/../reliability/lsan.supp:print_suppressions=0}
# -error_exitcode=1: libFuzzer's default, 77, is what meson reads as a
# skipped test.
exec "$fuzzer" -max_total_time="$seconds" -timeout=20 -rss_limit_mb=4096 -print_final_stats=1 \
  -error_exitcode=1 \
  -artifact_prefix="$work/" "$@" "$work" "$seeds"
