#!/usr/bin/python3
"""navigate.py: a stand-in for gst-launch-1.0 that plays a person at the
video window: it runs the pipeline it is given (gst-launch words) and, when
usvpose has analysed a chosen frame, sends GstNavigation mouse events
upstream from the video sink, as a windowing sink does for a real mouse.

  navigate.py [--drag X,Y,W,H] [--click X,Y] --at FRAME [--xdotool]
              [--report FILE] [--timeout S] -- PIPELINE WORDS...

Used as live-view.sh's LAUNCH by test_live_view.py:

  LAUNCH="navigate.py --drag 80,100,20,8 --at 10 --" SINK=fakesink \\
      pipelines/live-view.sh clip.mp4 pose-log=poses.jsonl

FRAME is the usvpose frame number, read from the ROI meta of the buffer
leaving usvpose. Events are sent from the streaming thread before that
buffer goes on, so usvpose sees them before frame FRAME+1: the result does
not depend on timing. --click sends press and release at one point (which must
select nothing); --drag sends press at (X,Y), a move and release at
(X+W,Y+H). Both may be given: the click goes first.

With --xdotool the events come from a real X server instead: the sink is
a windowing sink (ximagesink) on DISPLAY (Xvfb in the tests); at frame
FRAME the streaming thread waits after usvpose while xdotool moves the
pointer over the video window and presses, drags and releases button 1
there, so the sink's own X event handling sends the navigation events.
The frame is released once the drag's notify::roi arrives (or after 10 s).

The report (JSON) lists every notify::roi with the last frame analysed and
the roi read back from the element, the frames seen and how it ended.
Errors are printed as gst-launch does ("ERROR: from element ..."), and the
exit code is 0 on end-of-stream, 1 on an error or timeout.
"""

import argparse
import json
import subprocess
import sys
import threading

import gi

gi.require_version("Gst", "1.0")
gi.require_version("GstVideo", "1.0")
from gi.repository import GLib, Gst, GstVideo  # noqa: E402


def numbers(text, n):
    values = [float(v) for v in text.split(",")]
    if len(values) != n:
        raise argparse.ArgumentTypeError("expected %d numbers, got %r" % (n, text))
    return values


def roi_of(element):
    try:
        return [int(v) for v in element.get_property("roi")]
    except TypeError as e:  # PyGObject without gst-python can't read GstValueArray
        return "unreadable: %s" % e


def xdotool(*args):
    r = subprocess.run(["xdotool"] + [str(v) for v in args], stdout=subprocess.PIPE,
                       stderr=subprocess.STDOUT, text=True, timeout=20)
    return r.returncode, r.stdout


def x11_drag(a, size, report):
    """Finds the visible window of the video's size and clicks/drags in it."""
    log = []
    window = None
    for _ in range(100):
        rc, out = xdotool("search", "--onlyvisible", "--name", "")
        for w in out.split():
            _, geo = xdotool("getwindowgeometry", w)
            if "Geometry: %dx%d" % size in geo:
                window = w
        if window:
            break
        threading.Event().wait(0.1)
    if window is None:
        log.append("no %dx%d window" % size)
        return log
    log.append("window %s" % window)
    if a.click:
        x, y = (int(v) for v in a.click)
        log.append(xdotool("mousemove", "--window", window, x, y, "sleep", "0.1",
                           "click", "1", "sleep", "0.1")[0])
    if a.drag:
        x, y, w, h = (int(v) for v in a.drag)
        log.append(xdotool("mousemove", "--window", window, x, y, "sleep", "0.1",
                           "mousedown", "1", "sleep", "0.1",
                           "mousemove", "--window", window, x + w // 2, y + h // 2, "sleep", "0.1",
                           "mousemove", "--window", window, x + w, y + h, "sleep", "0.1",
                           "mouseup", "1")[0])
    return log


def main(argv):
    p = argparse.ArgumentParser(prog="navigate.py")
    p.add_argument("--drag", type=lambda t: numbers(t, 4))
    p.add_argument("--click", type=lambda t: numbers(t, 2))
    p.add_argument("--at", type=int, required=True)
    p.add_argument("--xdotool", action="store_true")
    p.add_argument("--report")
    p.add_argument("--timeout", type=float, default=60)
    p.add_argument("words", nargs=argparse.REMAINDER)
    a = p.parse_args(argv)
    words = a.words[1:] if a.words[:1] == ["--"] else a.words
    while words and words[0].startswith("-"):  # gst-launch options such as -e
        words = words[1:]

    Gst.init(None)
    try:
        pipeline = Gst.parse_launchv(words)
    except GLib.Error as e:
        print("ERROR: pipeline could not be constructed: %s." % e.message, flush=True)
        return 1

    usvpose = sink = None
    it = pipeline.iterate_recurse()
    while True:
        ok, element = it.next()
        if ok != Gst.IteratorResult.OK:
            break
        factory = element.get_factory()
        name = factory.get_name() if factory else ""
        if name == "usvpose":
            usvpose = element
    it = pipeline.iterate_sinks()
    while sink is None:
        ok, element = it.next()
        if ok != Gst.IteratorResult.OK:
            break
        sink = element
    if usvpose is None or sink is None:
        print("ERROR: navigate.py: no usvpose or no sink in the pipeline.", flush=True)
        return 1

    report = {"sent_at": None, "events": [], "roi_notifications": [], "frames": 0,
              "result": None}
    state = {"frame": None}
    lock = threading.Lock()

    roi_changed = threading.Event()

    def on_roi(element, _pspec):
        with lock:
            report["roi_notifications"].append({"after_frame": state["frame"],
                                                "roi": roi_of(element)})
        roi_changed.set()
        print("navigate.py: notify::roi -> %s" % (roi_of(element),), flush=True)

    usvpose.connect("notify::roi", on_roi)

    def send(event, what):
        ok = sink.send_event(event)
        report["events"].append({"event": what, "handled": bool(ok)})

    def probe(_pad, info):
        # usvpose numbers its buffers from 0 since it started (its meta's
        # frame); there is no flush here, so the count of buffers on its src
        # pad is that number. (The ROI meta, which carries it too, is only on
        # frames with a pose.)
        with lock:
            frame = report["frames"]
            state["frame"] = frame
            report["frames"] += 1
        if frame == a.at and report["sent_at"] is None and a.xdotool:
            caps = sink.get_static_pad("sink").get_current_caps().get_structure(0)
            size = (caps.get_value("width"), caps.get_value("height"))
            report["x11"] = x11_drag(a, size, report)
            if a.drag and not roi_changed.wait(10):
                report["x11"].append("no notify::roi within 10 s")
            with lock:
                report["sent_at"] = frame
            print("navigate.py: X11 pointer events sent at frame %d" % frame, flush=True)
        elif frame == a.at and report["sent_at"] is None:
            nav = GstVideo.Navigation
            no_mod = GstVideo.NavigationModifierType.NONE
            if a.click:
                x, y = a.click
                send(nav.event_new_mouse_button_press(1, x, y, no_mod), "press %g,%g" % (x, y))
                send(nav.event_new_mouse_button_release(1, x, y, no_mod), "release %g,%g" % (x, y))
            if a.drag:
                x, y, w, h = a.drag
                send(nav.event_new_mouse_button_press(1, x, y, no_mod), "press %g,%g" % (x, y))
                send(nav.event_new_mouse_move(x + w / 2, y + h / 2, no_mod), "move")
                send(nav.event_new_mouse_button_release(1, x + w, y + h, no_mod),
                     "release %g,%g" % (x + w, y + h))
            with lock:
                report["sent_at"] = frame
            print("navigate.py: events sent at frame %d" % frame, flush=True)
        return Gst.PadProbeReturn.OK

    # On usvpose's src pad: the ROI meta (and with it the frame number) may
    # not survive a conversion for the sink.
    usvpose.get_static_pad("src").add_probe(Gst.PadProbeType.BUFFER, probe)

    rc = 1
    pipeline.set_state(Gst.State.PLAYING)
    bus = pipeline.get_bus()
    deadline = GLib.get_monotonic_time() + int(a.timeout * 1e6)
    while True:
        left = deadline - GLib.get_monotonic_time()
        if left <= 0:
            print("ERROR: from element navigate.py: Timed out after %g s." % a.timeout, flush=True)
            report["result"] = "timeout"
            break
        msg = bus.timed_pop_filtered(min(left, 500000) * 1000,
                                     Gst.MessageType.EOS | Gst.MessageType.ERROR)
        if msg is None:
            continue
        if msg.type == Gst.MessageType.EOS:
            print("Got EOS from element \"%s\"." % pipeline.get_name(), flush=True)
            report["result"] = "eos"
            rc = 0
            break
        err, debug = msg.parse_error()
        print("ERROR: from element %s: %s" % (msg.src.get_path_string(), err.message), flush=True)
        print("Additional debug info:\n%s" % debug, flush=True)
        report["result"] = "error: %s" % err.message
        break
    pipeline.set_state(Gst.State.NULL)
    report["roi_final"] = roi_of(usvpose)
    if a.report:
        with open(a.report, "w") as f:
            json.dump(report, f, indent=1)
    return rc


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
