"""run-suite.sh when the decode-only run fails: the element-alone rate must
not be computed from the time of a failed run. Runs the runner's quick mode
on one scene with a gst-launch-1.0 in front of the real one that fails the
decode-only pipeline (the one without usvpose) and passes everything else
through; the runner must exit non-zero, say why, leave the decode time empty
and print the element-alone rates as unknown, while the usvpose pipelines
still ran.

The same run checks hybrid's camera feed and the heading and ground
figures of the report: a gst-inspect-1.0 in front of the real one lists a
camera-pitch property for usvpose, so the runner runs hybrid through
camera-feed.py, and a python3 in front of the real one (PYTHON) runs the real
camera-feed.py and then writes into its pose log, on the tracking lines,
the truth's heading + 0.1 rad and its ground pose off by known amounts
(ground_x + 0.3 m, ground_y + 0.4 m: 0.5 m; ground_theta and ground_heading,
from north as the element gives them with the camera's compass heading,
+ 0.05 rad; ground_speed + 0.2 m/s) and its latitude and longitude 1 m off
(the truth's world point 0.6 m further north and 0.8 m further east, by the
benchmark's geodesy): the report must show those errors.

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


# Runs the real camera-feed.py, then puts the truth's heading and ground pose,
# off by known amounts, into the tracking lines of the pose log it wrote.
ORACLE = """import csv, json, math, subprocess, sys
args = sys.argv[1:]
rc = subprocess.call([sys.executable, %r] + args)
if rc:
    sys.exit(rc)
truth = {int(r["frame"]): r for r in csv.DictReader(open(args[args.index("--truth") + 1]))}
log = args[args.index("--log") + 1]
lines = [json.loads(l) for l in open(log) if l.strip()]
def fold(a):
    return math.atan2(math.sin(a), math.cos(a))
A, F = 6378137.0, 1 / 298.257223563
E2 = F * (2 - F)
W = math.sqrt(1 - E2 * math.sin(math.radians(45)) ** 2)
M, N = A * (1 - E2) / W ** 3, A / W
def geodetic(north, east):
    return (45 + math.degrees(north / M), 14 + math.degrees(east / (N * math.cos(math.radians(45)))))
for p in lines:
    t = truth[p["frame"]]
    if p["state"] == "tracking" and t["visible"] == "1":
        p.update(heading=fold(float(t["heading"]) + 0.1),
                 ground_x=float(t["ground_x"]) + 0.3, ground_y=float(t["ground_y"]) + 0.4,
                 # from north, as the element gives them with the camera's
                 # compass heading (-camera_yaw in the benchmark's world)
                 ground_theta=float(t["ground_theta"]) - math.radians(float(t["camera_yaw"])) + 0.05,
                 ground_heading=fold(float(t["ground_heading"]) - math.radians(float(t["camera_yaw"])) + 0.05),
                 ground_speed=float(t["speed"]) + 0.2)
        lat, lon = geodetic(float(t["world_x"]) + 0.6, -float(t["world_y"]) + 0.8)
        p.update(latitude=lat, longitude=lon)
with open(log, "w") as f:
    for p in lines:
        f.write(json.dumps(p) + "\\n")
"""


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
    real_inspect = shutil.which("gst-inspect-1.0")
    inspect = os.path.join(shim_dir, "gst-inspect-1.0")
    with open(inspect, "w") as f:
        f.write("#!/bin/sh\n"
                "%s \"$@\"; rc=$?\n"
                "case \" $* \" in *\" usvpose \"*) echo '  camera-pitch        : (the test adds it)' ;; esac\n"
                "exit $rc\n" % real_inspect)
    oracle = os.path.join(shim_dir, "oracle.py")
    with open(oracle, "w") as f:
        f.write(ORACLE % os.path.join(ROOT, "tests", "bench", "camera-feed.py"))
    python = os.path.join(shim_dir, "python3")
    with open(python, "w") as f:
        f.write("#!/bin/sh\n"
                "case \"$1\" in */camera-feed.py) shift; exec /usr/bin/python3 %s \"$@\" ;; esac\n"
                "exec /usr/bin/python3 \"$@\"\n" % oracle)
    for p in (inspect, python):
        os.chmod(p, os.stat(p).st_mode | stat.S_IXUSR)
    env = dict(os.environ)
    env["PATH"] = shim_dir + os.pathsep + env["PATH"]
    env["PYTHON"] = python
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

    # hybrid through camera-feed.py, and the heading and ground figures.
    with open(os.path.join(out, "systems.tsv")) as f:
        hyb = [r for r in csv.DictReader(f, delimiter="\t") if r["system"] == "hybrid"]
    if len(hyb) != 1 or hyb[0]["status"] != "ok" or "true camera" not in hyb[0]["note"]:
        fail("systems.tsv: hybrid did not run with the camera feed: %r" % hyb)
    with open(os.path.join(out, "trial1.hybrid.frames.csv")) as f:
        frames = [r for r in csv.DictReader(f) if r["tracking"] == "1" and r["visible"] == "1"]
    if not frames:
        fail("hybrid tracked no frame")
    with open(os.path.join(out, "trial1.gt.csv")) as f:
        ranges = {r["frame"]: float(r["range"]) for r in csv.DictReader(f)}
    for r in frames:
        if abs(float(r["egeo"]) - 1.0) > 1e-4 or \
                abs(float(r["egeo_pct"]) - 100.0 / ranges[r["frame"]]) > 1e-3:
            fail("trial1.hybrid.frames.csv: not the latitude/longitude error written into the "
                 "log: %r" % r)
        if abs(float(r["eground"]) - 0.5) > 1e-4 or abs(float(r["eground_theta"]) - 0.05) > 1e-4 \
                or abs(float(r["espeed"]) - 0.2) > 1e-4 or abs(float(r["eheading"]) - 0.1) > 1e-4:
            fail("trial1.hybrid.frames.csv: not the errors written into the log: %r" % r)
    with open(os.path.join(out, "results.md")) as f:
        report = f.read()
    rows = [l for l in report.splitlines() if l.startswith("| trial1 | default | ")
            and l.count("|") == 10]
    if len(rows) != 1:
        fail("results.md: no hybrid row of the image-and-water table:\n" + report)
    cells = [c.strip() for c in rows[0].split("|")[1:-1]]
    # scene, seed, e_theta, ground axis, ground heading, ground position, heading, coverage, flips
    if cells[3] != "0.050" or cells[4] != "0.050" or not cells[5].startswith("0.500 (") \
            or cells[6] != "0.100" or cells[7] != "100.0" or cells[8] != "0.0":
        fail("results.md: the hybrid image-and-water row is %r" % cells)
    for label, want in (("heading error median (rad)", "0.100"),
                        ("ground axis error mean (rad)", "0.050"),
                        ("ground heading error median (rad)", "0.050")):
        line = [l for l in report.splitlines() if l.startswith("| %s |" % label)
                and l.count("|") == 7]  # the pooled table: five systems
        # thresholding, histogramming, hybrid, CSRT, KCF
        if len(line) != 1 or [c.strip() for c in line[0].split("|")[1:-1]][1:4] != \
                ["not reported", "not reported", want]:
            fail("results.md: pooled row %r: %r" % (label, line))
    geo_pct = sum(100.0 / ranges[r["frame"]] for r in frames) / len(frames)
    label = "geodetic position error mean, m (% of range)"
    line = [l for l in report.splitlines() if l.startswith("| %s |" % label) and l.count("|") == 7]
    want = "1.000 (%.2f %%)" % geo_pct
    if len(line) != 1 or [c.strip() for c in line[0].split("|")[1:-1]][1:4] != \
            ["not reported", "not reported", want]:
        fail("results.md: pooled row %r: %r, expected hybrid %r" % (label, line, want))
    print("ok: hybrid ran with the camera feed; the report's heading, ground and geodetic "
          "figures are the errors written into its log")


if __name__ == "__main__":
    main()
