"""camera-feed.py: renders a small clip (usvpose-scene trial2 --width 320
--height 192 --frames 6), runs the script's own pipeline with probes on
usvpose's sink pad (and source pad) and checks that exactly one
usvpose-camera event came before each frame, with that frame's camera
columns of the truth, in order, and the camera's heading, latitude and
longitude from camera_yaw, camera_x and camera_y (the benchmark's geodesy,
computed here on its own, to 1e-9 degrees); the same with a truth from
before the world columns (the four fields only); runs the script itself (a
pose log of 6 frames, exit 0) and on a missing truth, a truth without the
camera columns and a short truth (clear messages, non-zero exits).

meson runs it (tests/bench/meson.build) with USVPOSE_SOURCE_ROOT,
USVPOSE_SCENE (the usvpose-scene program), USVPOSE_WORK and the plugin path
set."""

import csv
import importlib.util
import math
import os
import shutil
import subprocess
import sys

import gi

gi.require_version("Gst", "1.0")
from gi.repository import Gst  # noqa: E402

ROOT = os.environ["USVPOSE_SOURCE_ROOT"]
WORK = os.environ["USVPOSE_WORK"]
SCRIPT = os.path.join(ROOT, "tests", "bench", "camera-feed.py")
FRAMES = 6
FIELD_ORDER = ("camera-pitch", "camera-roll", "camera-hfov", "camera-altitude",
               "camera-heading", "camera-latitude", "camera-longitude")


def geodetic(x, y):
    """The benchmark's geodesy (docs/scenes.md), written out again here."""
    a, f = 6378137.0, 1 / 298.257223563
    e2 = f * (2 - f)
    lat0 = math.radians(45.0)
    w = math.sqrt(1 - e2 * math.sin(lat0) ** 2)
    m, n = a * (1 - e2) / w ** 3, a / w
    north, east = x, -y
    return (45.0 + north / m * 180 / math.pi,
            14.0 + east / (n * math.cos(lat0)) * 180 / math.pi)


def fail(message):
    print("FAIL: " + message, flush=True)
    sys.exit(1)


def load_script():
    spec = importlib.util.spec_from_file_location("camera_feed", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def run_script(*args):
    return subprocess.run([sys.executable, SCRIPT] + list(args), stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, text=True, timeout=120)


def main():
    shutil.rmtree(WORK, ignore_errors=True)
    os.makedirs(WORK)
    subprocess.run([os.environ["USVPOSE_SCENE"], "trial2", "--out", WORK, "--width", "320",
                    "--height", "192", "--frames", str(FRAMES)], check=True, timeout=120)
    clip, truth = os.path.join(WORK, "trial2.mp4"), os.path.join(WORK, "trial2.gt.csv")
    with open(truth) as f:
        rows = list(csv.DictReader(f))
    if len(rows) != FRAMES:
        fail("the truth has %d rows" % len(rows))
    for c in ("camera_yaw", "camera_x", "camera_y"):
        if c not in rows[0]:
            fail("the truth has no column %s" % c)
    old_want = [{"camera-pitch": float(r["camera_pitch"]), "camera-roll": float(r["camera_roll"]),
                 "camera-hfov": float(r["camera_hfov"]),
                 "camera-altitude": float(r["camera_altitude"])} for r in rows]
    want = []
    for r, c in zip(rows, old_want):
        lat, lon = geodetic(float(r["camera_x"]), float(r["camera_y"]))
        heading = -float(r["camera_yaw"]) % 360.0
        want.append(dict(c, **{"camera-heading": heading, "camera-latitude": lat,
                               "camera-longitude": lon}))
    # trial2's camera climbs, moves and shakes: the rows differ, so order is checkable.
    if len({(c["camera-pitch"], c["camera-altitude"]) for c in want}) != FRAMES or \
            len({(c["camera-latitude"], c["camera-longitude"]) for c in want}) != FRAMES:
        fail("the truth's cameras are not all different: %r" % want)
    # The geodesy itself: 1 m north is 1/M rad of latitude at 45 N (about
    # 9.0e-6 degrees), 1 m west lowers the longitude by about 1.27e-5 degrees.
    lat, lon = geodetic(0.0, 0.0)
    if (lat, lon) != (45.0, 14.0):
        fail("the world origin is at %r, %r" % (lat, lon))
    lat, lon = geodetic(1000.0, 1000.0)
    if abs(lat - 45.00899833) > 1e-8 or abs(lon - 13.98731718) > 1e-8:
        fail("1 km north and west is at %.10f, %.10f" % (lat, lon))

    mod = load_script()
    Gst.init(None)

    def close(a, b):
        return abs(a - b) <= 1e-9

    def check_run(truth_path, want, name):
        """The script's pipeline, watched on usvpose's pads: one event per
        frame before it, with exactly the fields of `want`, in order."""
        log = os.path.join(WORK, name + ".jsonl")
        feed = mod.Feed(clip, log, mod.read_cameras(truth_path), ["algorithm=hybrid"])
        seen = {"sink": [], "src": []}

        def watch(where):
            def probe(pad, info):
                if info.type & Gst.PadProbeType.BUFFER:
                    seen[where].append("buffer")
                else:
                    ev = info.get_event()
                    s = ev.get_structure()
                    if ev.type == Gst.EventType.CUSTOM_DOWNSTREAM and s and \
                            s.get_name() == "usvpose-camera":
                        seen[where].append([(s.nth_field_name(i), s.get_value(s.nth_field_name(i)))
                                            for i in range(s.n_fields())])
                return Gst.PadProbeReturn.OK
            return probe

        mask = Gst.PadProbeType.BUFFER | Gst.PadProbeType.EVENT_DOWNSTREAM
        feed.element.get_static_pad("sink").add_probe(mask, watch("sink"))
        feed.element.get_static_pad("src").add_probe(mask, watch("src"))
        problem = feed.run()
        if problem:
            fail("%s: the pipeline failed: %s" % (name, problem))
        if feed.frames != FRAMES:
            fail("%s: the feed counted %d frames" % (name, feed.frames))

        def matches(got):
            if len(got) != 2 * FRAMES:
                return False
            for i, c in enumerate(want):
                ev, buf = got[2 * i], got[2 * i + 1]
                if buf != "buffer" or ev == "buffer":
                    return False
                names = [k for k, _ in ev]
                if names != [k for k in FIELD_ORDER if k in c]:
                    return False
                if not all(isinstance(v, float) and close(v, c[k]) for k, v in ev):
                    return False
            return True

        if not matches(seen["sink"]):
            fail("%s: usvpose's sink pad saw\n  %r\nexpected\n  %r" % (name, seen["sink"], want))
        print("ok: %s: one usvpose-camera event before each of the %d frames, in order, "
              "with %s" % (name, FRAMES, ", ".join(k for k in FIELD_ORDER if k in want[0])))
        # Downstream of usvpose: forwarded as it is (an element that does not
        # know the event), or taken by it (one that does) -- nothing else.
        src_events = [e for e in seen["src"] if e != "buffer"]
        if seen["src"].count("buffer") != FRAMES:
            fail("%s: %d frames left usvpose" % (name, seen["src"].count("buffer")))
        if src_events and not matches(seen["src"]):
            fail("%s: after usvpose:\n  %r\nexpected nothing or\n  %r" % (name, seen["src"], want))
        print("ok: %s: after usvpose: %s" %
              (name, "forwarded in order" if src_events else "none (taken)"))
        return log

    # 1. The script's pipeline with the full truth, then with a truth from
    # before the world columns (the first 22 columns): the four fields only.
    check_run(truth, want, "probe")
    pre_world = os.path.join(WORK, "pre-world.csv")
    with open(truth) as f, open(pre_world, "w") as o:
        for line in f:
            o.write(",".join(line.rstrip("\n").split(",")[:22]) + "\n")
    check_run(pre_world, old_want, "pre-world")

    # 2. The script itself.
    log = os.path.join(WORK, "trial2.jsonl")
    p = run_script("--clip", clip, "--truth", truth, "--log", log, "--set", "algorithm=hybrid")
    print(p.stdout)
    if p.returncode != 0:
        fail("camera-feed.py exited %d" % p.returncode)
    with open(log) as f:
        lines = [l for l in f if l.strip()]
    if len(lines) != FRAMES:
        fail("the pose log has %d lines" % len(lines))

    # 3. Bad truths.
    p = run_script("--clip", clip, "--truth", os.path.join(WORK, "none.csv"), "--log", log)
    if p.returncode != 2 or "cannot read the truth" not in p.stdout:
        fail("a missing truth: exit %d, %r" % (p.returncode, p.stdout))
    old = os.path.join(WORK, "old.csv")
    with open(truth) as f, open(old, "w") as o:
        for line in f:
            o.write(",".join(line.rstrip("\n").split(",")[:11]) + "\n")
    p = run_script("--clip", clip, "--truth", old, "--log", log)
    if p.returncode != 2 or "no column camera_pitch" not in p.stdout:
        fail("a truth without the camera columns: exit %d, %r" % (p.returncode, p.stdout))
    short = os.path.join(WORK, "short.csv")
    with open(truth) as f, open(short, "w") as o:
        o.writelines(f.readlines()[:4])  # the header and 3 frames
    p = run_script("--clip", clip, "--truth", short, "--log", log)
    if p.returncode != 1 or "the truth is short: it has 3 rows" not in p.stdout:
        fail("a short truth: exit %d, %r" % (p.returncode, p.stdout))
    with open(short, "a") as o:
        o.write("7,0,,,,,,,,,,1,2,0,0,0,3,10,0,78,5,0,1,2,3,4\n")  # frame 7 after frame 2
    p = run_script("--clip", clip, "--truth", short, "--log", log)
    if p.returncode != 2 or "expected 3" not in p.stdout:
        fail("a truth with a gap: exit %d, %r" % (p.returncode, p.stdout))
    print("ok: missing, old, short and gapped truths are refused with a message")


if __name__ == "__main__":
    main()
