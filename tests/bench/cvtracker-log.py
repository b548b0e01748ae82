#!/usr/bin/env python3
"""cvtracker-log.py: runs gst-plugins-bad's cvtracker (OpenCV's trackers) over a
clip and writes its box per frame as a usvpose pose log, for the benchmark.

  cvtracker-log.py --clip NAME.mp4 --log NAME.csrt.jsonl --algorithm CSRT
                   --box X,Y,W,H [--init-frame N]

  --clip FILE       an H.264 MP4 (the benchmark's scene clips)
  --log FILE        the pose log to write (JSON Lines, docs/element.md's format)
  --algorithm NAME  cvtracker's algorithm: CSRT, KCF, MedianFlow, MIL, ...
  --box X,Y,W,H     the box to start from (the benchmark gives the ground
                    truth's box in the first frame where the boat is visible),
                    rounded, clipped to the picture and widened to at least
                    2 x 2 px (as the benchmark's selection for histogramming;
                    CSRT aborts the process on a 1 px wide box)
  --init-frame N    the frame the box belongs to (default 0): the frames
                    before it are dropped before they reach cvtracker, so
                    the tracker starts on frame N

Pipeline:

  filesrc ! qtdemux ! h264parse ! avdec_h264 ! videoconvert
    ! cvtracker algorithm=NAME object-initial-x/-y/-width/-height=BOX
                draw-rect=false qos=false ! fakesink

cvtracker (1.22) initialises its tracker on the first buffer it sees and
reports nothing for it; on every later buffer where the tracker's update
succeeds it attaches a GstVideoRegionOfInterestMeta ("object") and posts an
element message "object" with x, y, width, height (unsigned integers). This
script takes the message, in a synchronous bus handler (it is posted from the
streaming thread while the buffer is being transformed), and writes one line
per decoded frame:

  {"frame": N, "pts": NS, "state": "tracking" | "lost", "x": CX, "y": CY,
   "theta": null, "heading": null, "confidence": null, "width": W, "height": H}

state is "tracking" when the tracker reported a box for the frame, x, y its
centre (cvtracker casts the box's int x, y to unsigned, so a box reaching
past the left or top edge arrives as 2^32 - n: read back as -n); "lost" otherwise (the frames before --init-frame, the init frame
itself, and frames whose update failed), with x, y, width, height null.
cvtracker has no orientation and no confidence: theta and confidence are null
(usvpose-score leaves e_theta and the confidence figures out for them).

Exit status: 0 done, 1 the pipeline failed, 2 bad usage.
"""

import argparse
import json
import sys

import gi

gi.require_version("Gst", "1.0")
from gi.repository import Gst  # noqa: E402


def parse_box(text):
    try:
        x, y, w, h = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError("expected X,Y,W,H, got %r" % text)
    return x, y, w, h


def signed(v):
    """cvtracker casts the tracker's int rectangle to guint: a box reaching
    past the left or top edge has x or y wrapped to 2^32 - n. Undo that."""
    v = int(v)
    return v - (1 << 32) if v >= (1 << 31) else v


def clip_box(box, width, height):
    """The box rounded to whole pixels, inside a width x height picture, at
    least 2 x 2 px (widened to the right and down, then moved back inside)."""
    x, y, w, h = box
    x0, y0 = max(0, int(round(x))), max(0, int(round(y)))
    x1, y1 = min(width, int(round(x + w))), min(height, int(round(y + h)))
    w2, h2 = min(width, max(2, x1 - x0)), min(height, max(2, y1 - y0))
    return max(0, min(x0, width - w2)), max(0, min(y0, height - h2)), w2, h2


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--clip", required=True)
    ap.add_argument("--log", required=True)
    ap.add_argument("--algorithm", required=True)
    ap.add_argument("--box", required=True, type=parse_box)
    ap.add_argument("--init-frame", type=int, default=0)
    args = ap.parse_args()
    if args.init_frame < 0:
        ap.error("--init-frame must be >= 0")

    Gst.init(None)
    if Gst.ElementFactory.find("cvtracker") is None:
        print("cvtracker-log.py: the cvtracker element is not installed "
              "(Debian: gstreamer1.0-opencv)", file=sys.stderr)
        return 1
    pipeline = Gst.parse_launch(
        "filesrc name=src ! qtdemux ! h264parse ! avdec_h264 ! videoconvert "
        "! cvtracker name=tracker draw-rect=false qos=false ! fakesink name=sink")
    pipeline.get_by_name("src").set_property("location", args.clip)
    tracker = pipeline.get_by_name("tracker")
    try:
        tracker.set_property("algorithm", args.algorithm)
    except TypeError as e:
        print("cvtracker-log.py: --algorithm %s: %s" % (args.algorithm, e), file=sys.stderr)
        return 2

    # Line-buffered: an OpenCV exception in cvtracker aborts the process, and
    # the log keeps the frames before it.
    out = open(args.log, "w", buffering=1)
    state = {"frame": -1, "box": None, "started": None}

    def write(frame, pts, box):
        line = {"frame": frame, "pts": pts, "state": "tracking" if box else "lost",
                "x": None, "y": None, "theta": None, "heading": None,
                "confidence": None, "width": None, "height": None}
        if box:
            x, y, w, h = box
            line.update(x=x + w / 2, y=y + h / 2, width=float(w), height=float(h))
        out.write(json.dumps(line) + "\n")

    def pts_of(buf):
        return None if buf.pts == Gst.CLOCK_TIME_NONE else int(buf.pts)

    def on_sink(pad, info):
        buf = info.get_buffer()
        state["frame"] += 1
        state["box"] = None
        n = state["frame"]
        if n < args.init_frame:
            write(n, pts_of(buf), None)
            return Gst.PadProbeReturn.DROP
        if state["started"] is None:
            # The first buffer cvtracker sees: it reads the box now.
            s = pad.get_current_caps().get_structure(0)
            x, y, w, h = clip_box(args.box, s.get_value("width"), s.get_value("height"))
            for k, v in (("x", x), ("y", y), ("width", w), ("height", h)):
                tracker.set_property("object-initial-" + k, v)
            state["started"] = (x, y, w, h)
        return Gst.PadProbeReturn.OK

    def on_src(pad, info):
        write(state["frame"], pts_of(info.get_buffer()), state["box"])
        return Gst.PadProbeReturn.OK

    def on_message(bus, msg):
        if msg.type == Gst.MessageType.ELEMENT and msg.src == tracker:
            s = msg.get_structure()
            if s is not None and s.get_name() == "object":
                state["box"] = tuple(signed(s.get_value(k)) for k in ("x", "y", "width", "height"))
                return Gst.BusSyncReply.DROP
        return Gst.BusSyncReply.PASS

    tracker.get_static_pad("sink").add_probe(Gst.PadProbeType.BUFFER, on_sink)
    tracker.get_static_pad("src").add_probe(Gst.PadProbeType.BUFFER, on_src)
    bus = pipeline.get_bus()
    bus.set_sync_handler(on_message)

    pipeline.set_state(Gst.State.PLAYING)
    msg = bus.timed_pop_filtered(Gst.CLOCK_TIME_NONE, Gst.MessageType.ERROR | Gst.MessageType.EOS)
    status = 0
    if msg.type == Gst.MessageType.ERROR:
        err, debug = msg.parse_error()
        print("cvtracker-log.py: %s: %s (%s)" % (args.clip, err.message, debug), file=sys.stderr)
        status = 1
    pipeline.set_state(Gst.State.NULL)
    bus.set_sync_handler(None)
    out.close()
    if status == 0 and state["started"] is None:
        print("cvtracker-log.py: %s: no frame reached the tracker (the clip has %d frames, "
              "--init-frame %d)" % (args.clip, state["frame"] + 1, args.init_frame),
              file=sys.stderr)
        status = 1
    if status == 0:
        print("cvtracker-log.py: %s: %d frames, started at frame %d with box %s" % (
            args.algorithm, state["frame"] + 1, args.init_frame,
            ",".join(str(v) for v in state["started"])), file=sys.stderr)
    return status


if __name__ == "__main__":
    sys.exit(main())
