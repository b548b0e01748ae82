#!/usr/bin/python3
"""usvpose-poses.py: reads the boat's pose in Python (PyGObject) and prints
it as JSON Lines, the same fields as usvpose's pose log (docs/element.md).

  pipelines/apps/usvpose-poses.py INPUT [--source roi-meta|message]
                                  [PROPERTY=VALUE ...]

  INPUT           a video file or a URI (rtsp://, file://, ...)
  --source        where the pose is read (default roi-meta):
                    roi-meta  the GstVideoRegionOfInterestMeta of type "usv",
                              its "usv-pose" parameter (a GstStructure), in a
                              pad probe after usvpose: one line per frame
                              with a pose (tracking); frames without one
                              carry no ROI meta
                    message   the "usvpose" element message on the bus
                              (post-messages=true), in the main loop: one
                              line per frame, whatever its state
  PROPERTY=VALUE  usvpose properties, e.g. algorithm=histogramming
                  "roi=<88,109,17,6>" "target=<600,200>" camera-pitch=30
                  (set with Gst.util_set_object_arg, so they take the
                  gst-launch syntax)

Every line has the log's fields in its order; a field the element does not
know for the frame (the pose on the water without a camera, the target's
bearing and range without a target, ...) is null.

The pipeline: uridecodebin ! videoconvert ! usvpose post-messages=true
! fakesink. Needs Debian's python3-gi, gir1.2-gstreamer-1.0 and
gir1.2-gst-plugins-base-1.0 (GstVideo), run with /usr/bin/python3, and the
usvpose plugin on GST_PLUGIN_PATH (e.g. GST_PLUGIN_PATH=build/gst).

Why not GstUsvPoseMeta itself: PyGObject on GStreamer 1.22 gets any meta
from Gst.Buffer.get_meta() as a plain Gst.Meta and cannot cast it to its
real type, so the C struct's fields are out of reach (docs/metadata.md has
the exact error). The ROI meta can be fetched with its own typed function,
GstVideo.buffer_get_video_region_of_interest_meta_id(); it is usvpose's as
long as no element before usvpose adds ROI metas (the function returns the
first with id 0), which this program checks through roi_type. Read it
before any videoscale: GStreamer 1.22 drops the ROI meta's parameters when
scaling. The bus message has neither limit.
"""

import argparse
import json
import sys

import gi

gi.require_version("Gst", "1.0")
gi.require_version("GstVideo", "1.0")
from gi.repository import GLib, Gst, GstVideo  # noqa: E402

FIELDS = ("x", "y", "theta", "heading", "confidence", "width", "height",
          # known with the hybrid algorithm (vx, vy), a camera (ground_*,
          # latitude, longitude, target_range) or a target (target_*)
          "vx", "vy", "ground_x", "ground_y", "ground_theta", "ground_heading",
          "ground_speed", "latitude", "longitude", "target_bearing", "target_range",
          "target_range_px")


def pose_from_structure(s, pts):
    """The pose-log object for a usv-pose / usvpose structure."""
    ok, frame = s.get_uint64("frame")
    pose = {"frame": frame if ok else None,
            "pts": pts if pts is not None and pts != Gst.CLOCK_TIME_NONE else None,
            "state": s.get_string("state")}
    for name in FIELDS:
        ok, value = s.get_double(name)
        pose[name] = value if ok else None
    return pose


def roi_meta_pose(buf):
    """The pose from the buffer's usv ROI meta, or None."""
    meta = GstVideo.buffer_get_video_region_of_interest_meta_id(buf, 0)
    if meta is None or GLib.quark_to_string(meta.roi_type) != "usv":
        return None
    s = meta.get_param("usv-pose")
    if s is None:
        return None
    pose = pose_from_structure(s, buf.pts)
    pose["box"] = [meta.x, meta.y, meta.w, meta.h]  # bounding box of the fitted shape
    return pose


def main(argv):
    doc = __doc__.split("\n\n")
    p = argparse.ArgumentParser(prog="usvpose-poses.py", description=doc[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("input")
    p.add_argument("--source", choices=("roi-meta", "message"), default="roi-meta")
    p.add_argument("properties", nargs="*", metavar="PROPERTY=VALUE")
    a = p.parse_intermixed_args(argv)

    Gst.init(None)
    uri = a.input if Gst.uri_is_valid(a.input) else Gst.filename_to_uri(a.input)
    pipeline = Gst.parse_launch(
        "uridecodebin name=src ! videoconvert ! usvpose name=pose post-messages=true "
        "! fakesink sync=false")
    pipeline.get_by_name("src").set_property("uri", uri)
    usvpose = pipeline.get_by_name("pose")
    for prop in a.properties:
        name, sep, value = prop.partition("=")
        if not sep or usvpose.find_property(name) is None:
            p.error("not a usvpose PROPERTY=VALUE: %r" % prop)
        Gst.util_set_object_arg(usvpose, name, value)

    out = sys.stdout

    def print_pose(pose):
        out.write(json.dumps(pose, separators=(",", ":")) + "\n")
        out.flush()

    if a.source == "roi-meta":
        def probe(_pad, info):
            buf = info.get_buffer()
            pose = roi_meta_pose(buf)
            if pose is not None:  # None: no pose in this frame
                print_pose(pose)
            return Gst.PadProbeReturn.OK
        usvpose.get_static_pad("src").add_probe(Gst.PadProbeType.BUFFER, probe)

    loop = GLib.MainLoop()
    result = {"rc": 0}

    def on_message(_bus, msg):
        t = msg.type
        if t == Gst.MessageType.ELEMENT and a.source == "message":
            s = msg.get_structure()
            if s is not None and s.get_name() == "usvpose":
                ok, ts = s.get_uint64("timestamp")
                print_pose(pose_from_structure(s, ts if ok else None))
        elif t == Gst.MessageType.ERROR:
            err, debug = msg.parse_error()
            print("usvpose-poses.py: error from %s: %s\n  %s"
                  % (msg.src.get_name(), err.message, debug), file=sys.stderr)
            result["rc"] = 1
            loop.quit()
        elif t == Gst.MessageType.EOS:
            loop.quit()
        return True

    bus = pipeline.get_bus()
    bus.add_signal_watch()
    bus.connect("message", on_message)
    if pipeline.set_state(Gst.State.PLAYING) == Gst.StateChangeReturn.FAILURE:
        # the error message (e.g. a pose log that can't be opened) follows
        pass
    try:
        loop.run()
    except KeyboardInterrupt:
        result["rc"] = 130
    pipeline.set_state(Gst.State.NULL)
    bus.remove_signal_watch()
    return result["rc"]


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
