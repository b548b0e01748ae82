"""camera-feed.py: renders a small clip (usvpose-scene trial2 --width 320
--height 192 --frames 6), runs the script's own pipeline with probes on
usvpose's sink pad (and source pad) and checks that exactly one
usvpose-camera event came before each frame, with that frame's camera
columns of the truth, in order; runs the script itself (a pose log of 6
frames, exit 0) and on a missing truth, a truth without the camera columns
and a short truth (clear messages, non-zero exits).

meson runs it (tests/bench/meson.build) with USVPOSE_SOURCE_ROOT,
USVPOSE_SCENE (the usvpose-scene program), USVPOSE_WORK and the plugin path
set."""

import csv
import importlib.util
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
    want = [{"camera-pitch": float(r["camera_pitch"]), "camera-roll": float(r["camera_roll"]),
             "camera-hfov": float(r["camera_hfov"]),
             "camera-altitude": float(r["camera_altitude"])} for r in rows]
    # trial2's camera climbs and shakes: the rows differ, so order is checkable.
    if len({(c["camera-pitch"], c["camera-altitude"]) for c in want}) != FRAMES:
        fail("the truth's cameras are not all different: %r" % want)

    # 1. The script's pipeline, watched on usvpose's pads.
    mod = load_script()
    Gst.init(None)
    log = os.path.join(WORK, "probe.jsonl")
    feed = mod.Feed(clip, log, mod.read_cameras(truth), ["algorithm=hybrid"])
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
                    seen[where].append({k: s.get_value(k) for k in want[0]} |
                                       {"fields": s.n_fields()})
            return Gst.PadProbeReturn.OK
        return probe

    mask = Gst.PadProbeType.BUFFER | Gst.PadProbeType.EVENT_DOWNSTREAM
    feed.element.get_static_pad("sink").add_probe(mask, watch("sink"))
    feed.element.get_static_pad("src").add_probe(mask, watch("src"))
    problem = feed.run()
    if problem:
        fail("the pipeline failed: " + problem)
    if feed.frames != FRAMES:
        fail("the feed counted %d frames" % feed.frames)
    expected = []
    for c in want:
        expected += [dict(c, fields=4), "buffer"]
    if seen["sink"] != expected:
        fail("usvpose's sink pad saw\n  %r\nexpected\n  %r" % (seen["sink"], expected))
    print("ok: one usvpose-camera event before each of the %d frames, in order" % FRAMES)
    # Downstream of usvpose: forwarded as it is (an element that does not
    # know the event), or taken by it (one that does) -- nothing else.
    src_events = [e for e in seen["src"] if e != "buffer"]
    if seen["src"].count("buffer") != FRAMES:
        fail("%d frames left usvpose" % seen["src"].count("buffer"))
    if src_events and seen["src"] != expected:
        fail("after usvpose:\n  %r\nexpected nothing or\n  %r" % (seen["src"], expected))
    print("ok: after usvpose: %s" % ("forwarded in order" if src_events else "none (taken)"))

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
        o.write("7,0,,,,,,,,,,1,2,0,0,0,3,10,0,78,5,0\n")  # frame 7 after frame 2
    p = run_script("--clip", clip, "--truth", short, "--log", log)
    if p.returncode != 2 or "expected 3" not in p.stdout:
        fail("a truth with a gap: exit %d, %r" % (p.returncode, p.stdout))
    print("ok: missing, old, short and gapped truths are refused with a message")


if __name__ == "__main__":
    main()
