#!/usr/bin/env python3
"""count-tests.py: counts the results in meson's JSON test logs.

    tests/count-tests.py [--label L] [--bare-total] --log STAGE RC PATH PREFIX ...

Each --log names a stage (a `meson test` run): its name, its exit code, the
testlog JSON it wrote (one object per line) and a prefix for its test names
in the output ("" for none). OK and EXPECTEDFAIL count as passed; everything
else (FAIL, TIMEOUT, ERROR, UNEXPECTEDPASS and also SKIP) as failed. A stage
whose log holds no test (its build or set-up failed) counts as one failed
test, and so does a stage that exited non-zero with no failed test.

Prints one "not passed" line per failed test, then "N passed, N failed" as
the last line; with --label L every line starts with "L: " (with
--bare-total, all but the last). Exits 1 when any test failed or none
passed, else 0. Used by tests/run.sh and tests/reliability/run-sanitizers.sh.
"""
import argparse
import json
import os
import sys


def count(stage, rc, path, prefix, passed, failed):
    ran = bad = 0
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
        failed.append((stage, "ran no test, exit code %d" % rc))
    elif rc != 0 and bad == 0:
        failed.append((stage, "exit code %d" % rc))


def main():
    ap = argparse.ArgumentParser(description="Counts meson test results.")
    ap.add_argument("--label", default="")
    ap.add_argument("--bare-total", action="store_true")
    ap.add_argument("--log", nargs=4, action="append", required=True,
                    metavar=("STAGE", "RC", "PATH", "PREFIX"))
    args = ap.parse_args()
    passed, failed = [], []
    for stage, rc, path, prefix in args.log:
        count(stage, int(rc), path, prefix, passed, failed)
    lead = args.label + ": " if args.label else ""
    for name, result in failed:
        print("%snot passed: %s (%s)" % (lead, name, result))
    total = "%d passed, %d failed" % (len(passed), len(failed))
    print(total if args.bare_total else lead + total)
    return 1 if failed or not passed else 0


if __name__ == "__main__":
    sys.exit(main())
