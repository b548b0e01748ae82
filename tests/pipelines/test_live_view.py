"""pipelines/live-view.sh's click-drag selection, headless.

The script runs with LAUNCH=navigate.py (which runs the very pipeline the
script builds, in place of gst-launch-1.0) and SINK=fakesink. When frame
DRAG_AT reaches the sink, navigate.py sends a click (press and release at
one point), then a drag around the boat (press, move, release) upstream
from the sink, as a video window does for the mouse. Then:

- the click changes nothing; the drag sets usvpose's roi to the dragged
  box, notified once (notify::roi);
- histogramming is idle up to frame DRAG_AT and tracks the boat from frame
  DRAG_AT + 1 to the end, on the boat (checked against the clip's truth);
- a window-less run of a dragless view stays idle (nothing selected).
"""

import json
import os

from common import (PIPELINES, PYTHON, centre_errors, check, done, env, inner_box, median,
                    read_log, render, run, show, workdir)

FRAMES = 90
DRAG_AT = 20
NAVIGATE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "navigate.py")


def live_view(work, name, clip, nav_args):
    log = os.path.join(work, name + ".jsonl")
    report = os.path.join(work, name + ".json")
    launch = " ".join([PYTHON, NAVIGATE] + nav_args + ["--report", report, "--timeout", "60", "--"])
    p = run(["bash", os.path.join(PIPELINES, "live-view.sh"), clip, "pose-log=" + log],
            timeout=90, env=env(SINK="fakesink sync=false", LAUNCH=launch))
    if p.returncode != 0:
        show(p)
    with open(report) as f:
        return p, read_log(log), json.load(f)


def main():
    work = workdir("live-view")
    clip = os.path.join(work, "clip.mp4")
    truth, _ = render(clip, FRAMES, seed=2, hull=True)

    # The box where the boat is in the frame after the drag (the first one
    # usvpose analyses with the selection).
    x, y, theta = truth[DRAG_AT + 1]
    box = inner_box(x, y, theta, 640, 360)
    drag = "%d,%d,%d,%d" % tuple(box)
    p, poses, report = live_view(work, "drag", clip,
                                 ["--click", "40,40", "--drag", drag, "--at", str(DRAG_AT)])
    check(p.returncode == 0 and report["result"] == "eos", "live-view.sh runs to the end (rc %d)"
          % p.returncode)
    check("usvpose algorithm=histogramming" in p.out and "fakesink" in p.out,
          "the pipeline is the script's: histogramming, SINK=fakesink")
    check(report["sent_at"] == DRAG_AT and len(report["events"]) == 5,
          "click and drag sent from the sink at frame %d" % DRAG_AT)
    notes = report["roi_notifications"]
    check(len(notes) == 1 and notes[0]["roi"] == box,
          "one notify::roi, with the dragged box %s: %s" % (box, notes))
    check(report["roi_final"] == box, "roi read back: %s" % report["roi_final"])
    check(len(poses) == FRAMES, "pose log: a line per frame (%d)" % len(poses))
    before = {q["state"] for q in poses[:DRAG_AT + 1]}
    after = [q for q in poses[DRAG_AT + 1:]]
    check(before == {"idle"}, "idle up to the drag (frames 0..%d)" % DRAG_AT)
    check(all(q["state"] == "tracking" for q in after),
          "tracking from frame %d to the end" % (DRAG_AT + 1))
    errors = centre_errors(after, truth)
    check(median(errors) < 1.5 and max(errors) < 4.0,
          "tracking follows the boat (median %.2f px, max %.2f px)" % (median(errors), max(errors)))

    # A click alone selects nothing.
    p, poses, report = live_view(work, "click", clip, ["--click", "%d,%d" % (x, y),
                                                        "--at", str(DRAG_AT)])
    check(p.returncode == 0 and report["roi_notifications"] == [] and report["roi_final"] == [],
          "a click without a drag selects nothing")
    check({q["state"] for q in poses} == {"idle"}, "and the element stays idle")

    p = run(["bash", os.path.join(PIPELINES, "live-view.sh"), "--help"], timeout=30)
    check(p.returncode == 2 and "click-and-drag" in p.out, "--help prints the usage")
    p = run(["bash", os.path.join(PIPELINES, "live-view.sh"), clip, "roi"], timeout=30)
    check(p.returncode == 2 and "expected PROPERTY=VALUE" in p.out, "a bad argument is refused")
    done()


if __name__ == "__main__":
    main()
