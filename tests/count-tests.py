#!/usr/bin/env python3
"""count-tests.py: counts the results in meson's JSON test logs.

    tests/count-tests.py [--label L] [--bare-total] [--expect FILE]
                         --log STAGE RC PATH PREFIX ...

Each --log names a stage (a `meson test` run): its name, its exit code, the
testlog JSON it wrote (one object per line) and a prefix for its test names
in the output ("" for none). A test is named by its meson name without the
project and suite ("core-units", not "usvpose:core / core-units"), after
the stage's prefix. OK and EXPECTEDFAIL count as passed; everything else
(FAIL, TIMEOUT, ERROR, UNEXPECTEDPASS and also SKIP) as failed. A stage
whose log holds no test (its build or set-up failed) counts as one failed
test, and so does a stage that exited non-zero with no failed test.

--expect FILE lists the tests that must run, one name a line as above
(blank lines and # comments aside; test names have no "/", so an entry
"P/name" belongs to the stage with prefix "P/", any other to the stage with
prefix ""); only the entries of the stages given are checked. A listed test that did not
run counts as failed ("did not run"), and so does a test that ran but is
not listed, so that the list cannot drift from the meson.build files: a
suite that vanishes because an optional package is missing fails the count.

Test cases a test program left out (the element tests print
"usvpose-check: skipped NAME (why)" for each case that GST_CHECKS or
GST_CHECKS_IGNORE leaves out; the valgrind setup ignores a few) are
reported as skipped, one line each and a count, neither passed nor failed.

Prints one "not passed" line per failed test and one "skipped" line per
skipped case, then "N skipped" when there are any, then "N passed, N failed"
as the last line; with --label L every line starts with "L: " (with
--bare-total, all but the last). Exits 1 when any test failed or none
passed, else 0. Used by tests/run.sh and tests/reliability/run-sanitizers.sh.
"""
import argparse
import json
import os
import re
import sys

SKIPPED = re.compile(r"^usvpose-check: skipped (\S+) \((.*)\)$", re.M)


def bare(name):
    # meson's JSON names are "project:suite / test" (or "project:suite+suite / test").
    return name.split(" / ", 1)[-1]


def count(stage, rc, path, prefix, passed, failed, skipped, ran):
    n = bad = 0
    if os.path.exists(path):
        with open(path) as f:
            for line in f:
                try:
                    t = json.loads(line)
                except ValueError:
                    continue
                if not isinstance(t, dict):
                    continue
                n += 1
                name, result = prefix + bare(t.get("name", "?")), t.get("result", "?")
                ran.add(name)
                ok = result in ("OK", "EXPECTEDFAIL")
                bad += not ok
                (passed if ok else failed).append((name, result))
                for case, why in SKIPPED.findall(t.get("stdout") or ""):
                    skipped.append(("%s/%s" % (name, case), why))
    if n == 0:
        failed.append((stage, "ran no test, exit code %d" % rc))
    elif rc != 0 and bad == 0:
        failed.append((stage, "exit code %d" % rc))


def read_expected(path):
    with open(path) as f:
        return [l.strip() for l in f if l.strip() and not l.lstrip().startswith("#")]


def stage_prefix(name):
    # Test names have no "/": the part up to the first one is a stage prefix.
    return name[:name.index("/") + 1] if "/" in name else ""


def check_expected(expected_file, prefixes, ran, failed):
    expected = read_expected(expected_file)
    wanted = {e for e in expected if stage_prefix(e) in prefixes}
    for name in sorted(wanted - ran):
        failed.append((name, "did not run; %s expects it" % expected_file))
    for name in sorted(ran - set(expected)):
        failed.append((name, "ran but is not listed in %s" % expected_file))


def main():
    ap = argparse.ArgumentParser(description="Counts meson test results.")
    ap.add_argument("--label", default="")
    ap.add_argument("--bare-total", action="store_true")
    ap.add_argument("--expect", metavar="FILE")
    ap.add_argument("--log", nargs=4, action="append", required=True,
                    metavar=("STAGE", "RC", "PATH", "PREFIX"))
    args = ap.parse_args()
    passed, failed, skipped, ran = [], [], [], set()
    for stage, rc, path, prefix in args.log:
        count(stage, int(rc), path, prefix, passed, failed, skipped, ran)
    if args.expect:
        check_expected(args.expect, {prefix for _, _, _, prefix in args.log}, ran, failed)
    lead = args.label + ": " if args.label else ""
    for name, result in failed:
        print("%snot passed: %s (%s)" % (lead, name, result))
    for name, why in skipped:
        print("%sskipped: %s (%s)" % (lead, name, why))
    if skipped:
        print("%s%d skipped" % (lead, len(skipped)))
    total = "%d passed, %d failed" % (len(passed), len(failed))
    print(total if args.bare_total else lead + total)
    return 1 if failed or not passed else 0


if __name__ == "__main__":
    sys.exit(main())
