"""speed.sh when a measurement fails: the benchmark must say which one and
why, go on with the others, write the table with that cell empty (—) and
exit non-zero. Runs it small (320x192, 12 frames, one run each, no 4K) with
a gst-launch-1.0 in front of the real one that fails cvtracker's CSRT
pipeline and passes everything else through.

meson runs it (tests/bench/meson.build) with BUILD_DIR, USVPOSE_SOURCE_ROOT
and USVPOSE_WORK set."""

import os
import shutil
import stat
import subprocess
import sys

ROOT = os.environ["USVPOSE_SOURCE_ROOT"]
WORK = os.environ["USVPOSE_WORK"]

real = shutil.which("gst-launch-1.0")
if not real:
    print("gst-launch-1.0 is not installed")
    sys.exit(1)
shutil.rmtree(WORK, ignore_errors=True)
fake_bin = os.path.join(WORK, "bin")
os.makedirs(fake_bin)
fake = os.path.join(fake_bin, "gst-launch-1.0")
with open(fake, "w") as f:
    f.write("""#!/bin/sh
case " $* " in
  *" algorithm=CSRT "*) echo "ERROR: pipeline doesn't want to preroll (made to fail)." >&2; exit 1 ;;
esac
exec %s "$@"
""" % real)
os.chmod(fake, os.stat(fake).st_mode | stat.S_IXUSR)

env = dict(os.environ, PATH=fake_bin + os.pathsep + os.environ["PATH"])
out = os.path.join(WORK, "out")
cmd = ["bash", os.path.join(ROOT, "tests/bench/speed.sh"), "--size", "320x192", "--frames", "12",
       "--frames-4k", "0", "--repeat", "1", "--scene", "trial1", "--out", out]
p = subprocess.run(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                   timeout=600)
print(p.stdout)
print(p.stderr, file=sys.stderr)

problems = []
if p.returncode == 0:
    problems.append("speed.sh exited 0 although a pipeline failed")
if "FAILED: cvtracker-CSRT-320x192: the pipeline failed" not in p.stderr:
    problems.append("stderr does not name the failed measurement")
if "made to fail" not in p.stderr:
    problems.append("stderr does not quote the end of the failed run's log")
md = open(os.path.join(out, "speed.md")).read() if os.path.exists(os.path.join(out, "speed.md")) else ""
if not md:
    problems.append("no speed.md")


def row(name):
    for line in md.splitlines():
        if line.startswith("| " + name + " |"):
            return [c.strip() for c in line.strip("|").split("|")][1:]
    problems.append("no row '%s' in speed.md" % name)
    return []


csrt = row("cvtracker CSRT")
if csrt and csrt[0] != "—":
    problems.append("the failed CSRT row has a figure: %s" % csrt)
# The element's and the core's rows give the size first, then ms/frame.
for name, at in (("hybrid (default)", 1), ("thresholding", 1), ("histogramming", 1),
                 ("hybrid, searching", 1), ("reference (the paper's pipeline)", 1),
                 ("cvtracker KCF", 0)):
    cells = row(name)
    if cells and (len(cells) <= at + 2 or "—" in cells[at:at + 3]):
        problems.append("'%s' lacks a figure although it ran: %s" % (name, cells))
if "1 measurement(s) failed" not in md:
    problems.append("speed.md does not say a measurement failed")

for msg in problems:
    print("test_speed: " + msg, file=sys.stderr)
sys.exit(1 if problems else 0)
