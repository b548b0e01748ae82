"""run-suite.sh when the decode-only run fails: the element-alone rate must
not be computed from the time of a failed run. Runs the runner's quick mode
on one scene with a gst-launch-1.0 in front of the real one that fails the
decode-only pipeline (the one without usvpose) and passes everything else
through; the runner must exit non-zero, say why, leave the decode time empty
and print the element-alone rates as unknown, while the usvpose pipelines
still ran.

meson runs it (tests/bench/meson.build) with BUILD_DIR, USVPOSE_SOURCE_ROOT
and USVPOSE_WORK set."""

import csv
import os
import shutil
import stat
import subprocess
import sys

ROOT = os.environ["USVPOSE_SOURCE_ROOT"]
WORK = os.environ["USVPOSE_WORK"]


def fail(message):
    print("FAIL: " + message, flush=True)
    sys.exit(1)


def main():
    shutil.rmtree(WORK, ignore_errors=True)
    shim_dir = os.path.join(WORK, "bin")
    os.makedirs(shim_dir)
    real = shutil.which("gst-launch-1.0")
    if not real:
        fail("gst-launch-1.0 is not installed")
    shim = os.path.join(shim_dir, "gst-launch-1.0")
    with open(shim, "w") as f:
        f.write("#!/bin/sh\n"
                "# The decode-only run is the one without usvpose.\n"
                "case \" $* \" in *\" usvpose \"*) ;; *) echo 'shim: decoding failed' >&2; exit 1 ;; esac\n"
                "exec %s \"$@\"\n" % real)
    os.chmod(shim, os.stat(shim).st_mode | stat.S_IXUSR)
    env = dict(os.environ)
    env["PATH"] = shim_dir + os.pathsep + env["PATH"]
    out = os.path.join(WORK, "out")
    p = subprocess.run(["bash", os.path.join(ROOT, "tests", "bench", "run-suite.sh"), "--quick",
                        "--no-setup", "--scenes", "trial1", "--frames", "12", "--out", out],
                       env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                       timeout=240)
    print(p.stdout)
    if p.returncode == 0:
        fail("run-suite.sh exited 0 although the decode-only run failed")
    if "the decode-only run failed" not in p.stdout:
        fail("run-suite.sh did not say that the decode-only run failed")
    with open(os.path.join(out, "summary.tsv")) as f:
        rows = list(csv.DictReader(f, delimiter="\t"))
    if len(rows) != 1:
        fail("summary.tsv: %d rows, expected 1" % len(rows))
    r = rows[0]
    if r["decode_s"]:
        fail("summary.tsv: a decode time (%s) from a failed run" % r["decode_s"])
    try:
        float(r["thresholding_s"])
        float(r["histogramming_s"])
    except ValueError:
        fail("summary.tsv: the usvpose pipelines did not run (%s, %s)" %
             (r["thresholding_s"], r["histogramming_s"]))
    with open(os.path.join(out, "results.md")) as f:
        runs = [line for line in f if line.startswith("| trial1 |")]
    if not any("| unknown / unknown |" in line for line in runs):
        fail("results.md: the element-alone rates are not unknown:\n" + "".join(runs))
    print("ok: a failed decode-only run leaves the rates unknown and fails the run")


if __name__ == "__main__":
    main()
