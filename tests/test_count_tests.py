"""tests/count-tests.py on made-up meson logs: a listed test that did not
run fails the count, so does one that ran unlisted or was skipped by meson;
the entries of a stage that was not run are not expected; test cases left
out by GST_CHECKS_IGNORE are reported as skipped, not passed."""

import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
COUNT = os.path.join(HERE, "count-tests.py")


def fail(message):
    print("FAIL: " + message, flush=True)
    sys.exit(1)


def log(path, tests):
    with open(path, "w") as f:
        for name, result, stdout in tests:
            f.write(json.dumps({"name": "usvpose:s / " + name, "result": result,
                                "stdout": stdout}) + "\n")
    return path


def run(d, expected, stages):
    exp = os.path.join(d, "expected.txt")
    with open(exp, "w") as f:
        f.write("# a comment\n\n" + "\n".join(expected) + "\n")
    args = [sys.executable, COUNT, "--expect", exp]
    for i, (prefix, tests) in enumerate(stages):
        args += ["--log", "stage%d" % i, "0", log(os.path.join(d, "log%d.json" % i), tests), prefix]
    p = subprocess.run(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    print("$ count-tests.py ... ->", p.returncode)
    print(p.stdout)
    return p.returncode, p.stdout.splitlines()


def expect(cond, message):
    if not cond:
        fail(message)


def main():
    with tempfile.TemporaryDirectory() as d:
        ok = [("a", "OK", ""), ("b", "OK", "")]
        rc, out = run(d, ["a", "b", "s/a"], [("", ok)])
        expect(rc == 0 and out[-1] == "2 passed, 0 failed",
               "all listed tests passed (the s/ stage not run): passes")
        rc, out = run(d, ["a", "b", "c"], [("", ok)])
        expect(rc == 1 and out[-1] == "2 passed, 1 failed" and
               any("not passed: c (did not run" in l for l in out),
               "a listed test that did not run fails")
        rc, out = run(d, ["a"], [("", ok)])
        expect(rc == 1 and any("not passed: b (ran but is not listed" in l for l in out),
               "a test that is not listed fails")
        rc, out = run(d, ["a", "b", "s/a"], [("", ok), ("s/", [])])
        expect(rc == 1 and any("not passed: s/a (did not run" in l for l in out),
               "a stage that ran nothing misses its tests")
        rc, out = run(d, ["a", "b"], [("", [("a", "OK", ""), ("b", "SKIP", "")])])
        expect(rc == 1 and out[-1] == "1 passed, 1 failed", "meson's SKIP is not a pass")
        skipped = "Running suite(s): x\nusvpose-check: skipped test_8k_frames (GST_CHECKS_IGNORE)\n"
        rc, out = run(d, ["a", "b"], [("", [("a", "OK", skipped), ("b", "OK", "")])])
        expect(rc == 0 and "skipped: a/test_8k_frames (GST_CHECKS_IGNORE)" in out and
               "1 skipped" in out and out[-1] == "2 passed, 0 failed",
               "an ignored case is reported as skipped")
    print("ok")


if __name__ == "__main__":
    main()
