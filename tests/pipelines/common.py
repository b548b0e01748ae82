"""Shared helpers of the pipelines tests (tests/pipelines/test_*.py).

The tests run the scripts in pipelines/ and the examples in pipelines/apps/
end to end, on sample clips rendered by usvpose-sample, and check their
outputs. meson sets the environment (tests/pipelines/meson.build):

  USVPOSE_SOURCE_ROOT, USVPOSE_BUILD_ROOT  the repository and the build folder
  BUILD_DIR                                the build folder, for the scripts
  USVPOSE_WORK                             scratch space, one folder per test
  PYTHON                                   Debian's python3 (with python3-gi)

Every child process runs under a timeout; a test never waits for ever.
"""

import csv
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time

if not os.environ.get("USVPOSE_BUILD_ROOT"):
    sys.exit("run the pipelines tests through meson: meson test -C BUILD_DIR --suite pipelines")
ROOT = os.environ.get("USVPOSE_SOURCE_ROOT") or os.path.dirname(
    os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.environ["USVPOSE_BUILD_ROOT"]
WORK = os.environ.get("USVPOSE_WORK") or os.path.join(BUILD, "tests", "pipelines", "work")
PYTHON = os.environ.get("PYTHON") or "/usr/bin/python3"
SAMPLE = os.path.join(BUILD, "tests", "sample", "usvpose-sample")
PIPELINES = os.path.join(ROOT, "pipelines")

_checks = {"passed": 0}


def env(**extra):
    e = dict(os.environ)
    e["BUILD_DIR"] = BUILD
    e.setdefault("GST_DEBUG_NO_COLOR", "1")
    e.update({k: str(v) for k, v in extra.items()})
    return e


def workdir(name):
    d = os.path.join(WORK, name)
    shutil.rmtree(d, ignore_errors=True)
    os.makedirs(d)
    return d


def fail(message):
    print("FAIL: " + message, flush=True)
    sys.exit(1)


def check(condition, message):
    if not condition:
        fail(message)
    _checks["passed"] += 1
    print("ok: " + message, flush=True)


def done():
    print("%d checks passed" % _checks["passed"], flush=True)
    sys.exit(0)


def run(cmd, timeout, **kw):
    """Runs cmd, returns CompletedProcess with text stdout+stderr merged in .out."""
    kw.setdefault("env", env())
    start = time.monotonic()
    try:
        p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                           timeout=timeout, **kw)
    except subprocess.TimeoutExpired as e:
        out = e.output.decode(errors="replace") if isinstance(e.output, bytes) else (e.output or "")
        print(out[-4000:])
        fail("timed out after %g s: %s" % (timeout, " ".join(cmd)))
    p.out = p.stdout
    p.elapsed = time.monotonic() - start
    return p


def show(p, lines=25):
    tail = p.out.splitlines()[-lines:]
    print("--- output (last %d lines) of: %s" % (len(tail), " ".join(p.args)))
    print("\n".join(tail))
    print("---", flush=True)


def render(path, frames, width=640, height=360, seed=1, hull=False):
    """Renders a sample clip; returns (truth {frame: (x, y, theta)}, roi in frame 0).
    x, y: the whole boat's centre (hull and motor), or with `hull` the red
    hull's, which is what the paper's algorithms find."""
    truth_path = path + ".truth.csv"
    p = run([SAMPLE, "--out", path, "--frames", str(frames), "--width", str(width),
             "--height", str(height), "--seed", str(seed), "--truth", truth_path,
             "--print-roi"], timeout=120)
    if p.returncode != 0:
        show(p)
        fail("usvpose-sample failed")
    roi = [int(v) for v in p.out.splitlines()[0].split(",")]
    truth = {}
    with open(truth_path) as f:
        for row in csv.DictReader(f):
            x, y = (row["hull_x"], row["hull_y"]) if hull else (row["x"], row["y"])
            truth[int(row["frame"])] = (float(x), float(y), float(row["theta"]))
    return truth, roi


LOG_FIELDS = ("frame", "pts", "state", "x", "y", "theta", "heading", "confidence",
              "width", "height")


def read_log(path, allow_partial_last=False):
    """The pose log as a list of dicts, after checking that every line is a
    complete JSON object with the log's fields, that the frames count from 0
    without a gap, and that the file ends with a newline (or, with
    allow_partial_last, at most the last line is cut off)."""
    with open(path, "rb") as f:
        data = f.read()
    lines = data.split(b"\n")
    last = lines.pop()  # after the final newline: b"" unless cut off
    if last and not allow_partial_last:
        fail("%s: the last line is incomplete: %r" % (path, last[:60]))
    poses = []
    for i, line in enumerate(lines):
        try:
            pose = json.loads(line)
        except ValueError:
            fail("%s: line %d is not JSON: %r" % (path, i + 1, line[:80]))
        if not isinstance(pose, dict) or any(k not in pose for k in LOG_FIELDS):
            fail("%s: line %d lacks fields: %r" % (path, i + 1, line[:80]))
        if pose["frame"] != i:
            fail("%s: line %d has frame %r, expected %d" % (path, i + 1, pose["frame"], i))
        poses.append(pose)
    return poses


def centre_errors(poses, truth, scale=1.0):
    """Distances from truth of the tracked poses; truth[frame] by the log's
    frame. With scale, the poses are of the picture scaled by scale both
    ways: pixel centres at integers, so x' = (x + 0.5) scale - 0.5."""
    errors = []
    for p in poses:
        if p["state"] == "tracking" and p["frame"] in truth:
            tx, ty, _ = truth[p["frame"]]
            errors.append(math.hypot(p["x"] - ((tx + 0.5) * scale - 0.5),
                                     p["y"] - ((ty + 0.5) * scale - 0.5)))
    return errors


def median(values):
    v = sorted(values)
    return v[len(v) // 2] if v else float("nan")


def inner_box(x, y, theta, width, height):
    """A box well inside the sample's red hull centred at (x, y) with axis
    theta, for a frame of width x height (hull semi-axes as usvpose-sample
    draws them: 40 x 14 px at 1280x720, scaled)."""
    k = min(width / 1280.0, height / 720.0)
    a, b = 40.0 * k, 14.0 * k
    c, s = math.cos(theta), math.sin(theta)
    ia, ib = 1 / (a * a), 1 / (b * b)
    A, C = c * c * ia + s * s * ib, s * s * ia + c * c * ib
    B = abs(c * s * (ia - ib))
    best = (0.0, 0.0)
    pmax = 1 / math.sqrt(A)
    for i in range(1, 1000):
        p = pmax * i / 1000
        disc = B * B * p * p - C * (A * p * p - 1)
        if disc < 0:
            continue
        q = (-B * p + math.sqrt(disc)) / C
        if q > 0 and p * q > best[0] * best[1]:
            best = (p, q)
    p, q = 0.7 * best[0], 0.7 * best[1]
    x0, x1 = math.ceil(x - p), math.floor(x + p)
    y0, y1 = math.ceil(y - q), math.floor(y + q)
    return [x0, y0, x1 - x0, y1 - y0]


class Process:
    """A background child we started, stopped by its own pid only."""

    def __init__(self, cmd, stdout_path, **kw):
        kw.setdefault("env", env())
        self.out_path = stdout_path
        self.out = open(stdout_path, "w")
        self.p = subprocess.Popen(cmd, stdout=self.out, stderr=subprocess.STDOUT, text=True,
                                  start_new_session=True, **kw)
        self.args = cmd

    @property
    def pid(self):
        return self.p.pid

    def output(self):
        self.out.flush()
        with open(self.out_path) as f:
            return f.read()

    def wait(self, timeout):
        try:
            return self.p.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            return None

    def kill(self, sig=signal.SIGKILL):
        if self.p.poll() is None:
            try:
                os.kill(self.p.pid, sig)
            except ProcessLookupError:
                pass
        self.p.wait(timeout=10)

    def stop(self):
        """Ends the child and everything it started (its own process group)."""
        if self.p.poll() is None:
            try:
                os.killpg(self.p.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            self.p.wait(timeout=10)
        self.out.close()


def wait_for(predicate, timeout, what):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.05)
    fail("timed out after %g s waiting for %s" % (timeout, what))


def count_lines(path):
    try:
        with open(path, "rb") as f:
            return f.read().count(b"\n")
    except FileNotFoundError:
        return 0


def children(pid):
    """pids whose parent is pid (from /proc)."""
    out = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open("/proc/%s/stat" % entry) as f:
                fields = f.read().rsplit(")", 1)[1].split()
            if int(fields[1]) == pid:
                out.append(int(entry))
        except (OSError, IndexError, ValueError):
            continue
    return out


def descendants(pid):
    todo, seen = [pid], []
    while todo:
        for c in children(todo.pop()):
            seen.append(c)
            todo.append(c)
    return seen


def cmdline(pid):
    try:
        with open("/proc/%d/cmdline" % pid, "rb") as f:
            return f.read().replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        return ""


def discover(path):
    """(codec description, frame count, width, height, audio streams) of a
    video file's first video stream, by decoding it (python3-gi)."""
    code = r"""
import sys, gi
gi.require_version("Gst", "1.0"); gi.require_version("GstPbutils", "1.0")
from gi.repository import Gst, GstPbutils
Gst.init(None)
info = GstPbutils.Discoverer.new(20 * Gst.SECOND).discover_uri(Gst.filename_to_uri(sys.argv[1]))
v = info.get_video_streams()[0]
codec = GstPbutils.pb_utils_get_codec_description(v.get_caps())
p = Gst.parse_launch("filesrc name=s ! decodebin ! fakesink name=k sync=false")
p.get_by_name("s").set_property("location", sys.argv[1])
n = [0]
p.get_by_name("k").get_static_pad("sink").add_probe(Gst.PadProbeType.BUFFER,
    lambda pad, i: (n.__setitem__(0, n[0] + 1), Gst.PadProbeReturn.OK)[1])
p.set_state(Gst.State.PLAYING)
m = p.get_bus().timed_pop_filtered(60 * Gst.SECOND, Gst.MessageType.EOS | Gst.MessageType.ERROR)
p.set_state(Gst.State.NULL)
print("%s|%d|%d|%d|%d|%s" % (codec, n[0], v.get_width(), v.get_height(),
      len(info.get_audio_streams()), "eos" if m and m.type == Gst.MessageType.EOS else "error"))
"""
    p = run([PYTHON, "-c", code, path], timeout=90)
    if p.returncode != 0:
        show(p)
        fail("cannot read %s" % path)
    codec, frames, w, h, audio, end = p.out.strip().splitlines()[-1].split("|")
    if end != "eos":
        fail("%s does not decode to the end" % path)
    return codec, int(frames), int(w), int(h), int(audio)
