"""pipelines/live-view.sh in a real X window: Xvfb (a virtual X server on
this machine), ximagesink, and xdotool moving the pointer and pressing
button 1 as a person would. The selection path is the sink's own: X events
→ ximagesink → GstNavigation events upstream → usvpose's roi.

navigate.py runs the script's pipeline; after usvpose has analysed frame
DRAG_AT it holds the stream while xdotool clicks once and then drags a box
around the boat in the video window, so the outcome does not depend on
timing: the click selects nothing, the drag sets roi to the box, the element
is idle up to DRAG_AT and tracks the boat from DRAG_AT + 1 on.
"""

import os
import shutil
import subprocess

from common import (PIPELINES, PYTHON, centre_errors, check, done, env, fail, inner_box, median,
                    read_log, render, run, show, workdir)
import json

FRAMES = 90
DRAG_AT = 20
NAVIGATE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "navigate.py")


def start_xvfb():
    for program in ("Xvfb", "xdotool"):
        if shutil.which(program) is None:
            fail("%s is missing (pipelines/setup.sh installs xvfb and xdotool)" % program)
    r, w = os.pipe()
    xvfb = subprocess.Popen(["Xvfb", "-displayfd", str(w), "-screen", "0", "1024x768x24",
                             "-nolisten", "tcp"], pass_fds=(w,), stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    os.close(w)
    with os.fdopen(r) as f:
        number = f.readline().strip()  # Xvfb writes the display number once ready
    if not number.isdigit():
        xvfb.kill()
        fail("Xvfb did not start")
    return xvfb, ":" + number


def main():
    work = workdir("live-view-x11")
    clip = os.path.join(work, "clip.mp4")
    truth, _ = render(clip, FRAMES, seed=2, hull=True)
    x, y, theta = truth[DRAG_AT + 1]
    box = inner_box(x, y, theta, 640, 360)
    log = os.path.join(work, "poses.jsonl")
    report_path = os.path.join(work, "report.json")
    launch = " ".join([PYTHON, NAVIGATE, "--xdotool", "--click", "40,40",
                       "--drag", "%d,%d,%d,%d" % tuple(box), "--at", str(DRAG_AT),
                       "--report", report_path, "--timeout", "60", "--"])
    xvfb, display = start_xvfb()
    try:
        p = run(["bash", os.path.join(PIPELINES, "live-view.sh"), clip, "pose-log=" + log],
                timeout=90, env=env(DISPLAY=display, SINK="ximagesink sync=false", LAUNCH=launch))
    finally:
        xvfb.kill()
        xvfb.wait(10)
    if p.returncode != 0:
        show(p)
    check(p.returncode == 0, "live-view.sh with ximagesink on Xvfb %s: exit 0" % display)
    with open(report_path) as f:
        report = json.load(f)
    x11 = report.get("x11", [])
    check(len(x11) == 3 and x11[0].startswith("window ") and x11[1:] == [0, 0],
          "xdotool found the 640x360 video window, clicked and dragged: %s" % x11)
    notes = report["roi_notifications"]
    check(len(notes) == 1 and notes[0]["roi"] == box,
          "the click selected nothing; the drag set roi to %s (%s)" % (box, notes))
    poses = read_log(log)
    check(len(poses) == FRAMES, "a log line per frame (%d)" % len(poses))
    check({q["state"] for q in poses[:DRAG_AT + 1]} == {"idle"}, "idle up to frame %d" % DRAG_AT)
    after = poses[DRAG_AT + 1:]
    errors = centre_errors(after, truth)
    check(all(q["state"] == "tracking" for q in after) and median(errors) < 1.5 and max(errors) < 4,
          "tracking from frame %d on, on the boat (median %.2f px)" % (DRAG_AT + 1, median(errors)))
    done()


if __name__ == "__main__":
    main()
