#!/usr/bin/env python3
"""camera-feed.py: runs usvpose over a benchmark clip and gives it the true
camera of every frame, from the scene's ground truth, for the benchmark.

  camera-feed.py --clip NAME.mp4 --truth NAME.gt.csv --log NAME.hybrid.jsonl
                 [--set PROPERTY=VALUE ...]

  --clip FILE            an H.264 MP4 (the benchmark's scene clips)
  --truth FILE           its ground truth from usvpose-scene, with the columns
                         frame, camera_pitch, camera_roll, camera_hfov and
                         camera_altitude, and when it has them camera_yaw,
                         camera_x and camera_y (docs/scenes.md)
  --log FILE             usvpose's pose log (its pose-log property)
  --set PROPERTY=VALUE   another usvpose property, as gst-launch-1.0 would
                         take it (e.g. --set algorithm=hybrid); repeatable

Pipeline:

  filesrc ! qtdemux ! h264parse ! avdec_h264 ! identity name=camera-feed
    ! usvpose <the --set properties> pose-log=LOG ! fakesink

A buffer probe on identity's source pad (the pad upstream of usvpose) counts
the frames from 0 and, before letting frame N through, pushes the custom
downstream event (GST_EVENT_CUSTOM_DOWNSTREAM, serialized: it reaches usvpose
between frame N - 1 and frame N) whose structure is

  usvpose-camera, camera-pitch=(double)P, camera-roll=(double)R,
                  camera-hfov=(double)F, camera-altitude=(double)A

from the truth's row of frame N: the camera as it was rendered, shake
included (pitch from nadir, roll and the horizontal field of view in
degrees, the altitude of the camera centre above the water in m).

When the truth also has camera_yaw, camera_x and camera_y (usvpose-scene's
truths do), the event also carries where the drone is and where it looks:

  ..., camera-heading=(double)H, camera-latitude=(double)LAT,
       camera-longitude=(double)LON

with the benchmark's geodesy (docs/scenes.md): the world's +x is north, +y
west, its origin at 45 N 14 E (WGS 84); a world point (x, y) is north = x,
east = -y metres from it, converted with the WGS 84 meridian and
prime-vertical radii of curvature at 45 N; the heading is (-camera_yaw) mod
360 degrees. A truth without those columns gets the four fields only.

The truth must have one row per frame, frames 0, 1, 2, ... in order; a frame
of the clip past the truth's last row stops the run with an error (exit 1),
and a missing or unreadable truth, or one without the camera columns (a
truth from before they were added), is an error before anything runs
(exit 2). A truth with more rows than the clip has frames is only noted.

Exit status: 0 done, 1 the pipeline failed or the truth is short, 2 bad
usage or truth.
"""

import argparse
import csv
import math
import sys

import gi

gi.require_version("Gst", "1.0")
from gi.repository import GLib, Gst  # noqa: E402

EVENT_NAME = "usvpose-camera"
# Truth column -> event field.
FIELDS = (("camera_pitch", "camera-pitch"), ("camera_roll", "camera-roll"),
          ("camera_hfov", "camera-hfov"), ("camera_altitude", "camera-altitude"))
# The columns that place the camera on the Earth, when the truth has them all,
# and the event fields made from them, in the order they are sent.
GEO_COLUMNS = ("camera_yaw", "camera_x", "camera_y")
GEO_FIELDS = ("camera-heading", "camera-latitude", "camera-longitude")

# The benchmark's geodesy (docs/scenes.md): world +x north, +y west, origin at
# ORIGIN_LAT N, ORIGIN_LON E, radii of curvature of WGS 84 at the origin.
ORIGIN_LAT, ORIGIN_LON = 45.0, 14.0
_A = 6378137.0
_F = 1 / 298.257223563
_E2 = _F * (2 - _F)
_W = math.sqrt(1 - _E2 * math.sin(math.radians(ORIGIN_LAT)) ** 2)
MERIDIAN_RADIUS = _A * (1 - _E2) / _W ** 3       # M
PRIME_VERTICAL_RADIUS = _A / _W                  # N


def world_to_geodetic(x, y):
    """(latitude, longitude) in degrees of the world point (x, y) m."""
    north, east = x, -y
    lat = ORIGIN_LAT + math.degrees(north / MERIDIAN_RADIUS)
    lon = ORIGIN_LON + math.degrees(
        east / (PRIME_VERTICAL_RADIUS * math.cos(math.radians(ORIGIN_LAT))))
    return lat, lon


def yaw_to_heading(yaw_deg):
    """Compass heading in [0, 360) degrees of a world yaw in degrees."""
    h = (-yaw_deg) % 360.0
    return 0.0 if h >= 360.0 else h


class FeedError(Exception):
    """A problem with the arguments or the truth; the message says what."""


def read_cameras(path):
    """The truth's camera per frame: a list of {event field: value}, frame 0
    first. Raises FeedError on a missing, empty or malformed truth."""
    try:
        f = open(path, newline="")
    except OSError as e:
        raise FeedError("cannot read the truth %s: %s" % (path, e.strerror or e))
    with f:
        reader = csv.reader(f)
        header = next(reader, None)
        if not header:
            raise FeedError("%s: empty: expected a CSV header" % path)
        header = [h.strip().lstrip("\ufeff") for h in header]
        col = {h: i for i, h in enumerate(header)}
        missing = [c for c in ("frame",) + tuple(c for c, _ in FIELDS) if c not in col]
        geo = all(c in col for c in GEO_COLUMNS)
        if missing:
            raise FeedError("%s: no column %s: not a truth with the camera columns (usvpose-scene "
                            "writes them; docs/scenes.md)" % (path, ", ".join(missing)))
        cams = []
        for lineno, row in enumerate(reader, start=2):
            if not row or all(not v.strip() for v in row):
                continue
            if len(row) != len(header):
                raise FeedError("%s:%d: expected %d fields, found %d" %
                                (path, lineno, len(header), len(row)))
            if row[col["frame"]].strip() != str(len(cams)):
                raise FeedError("%s:%d: frame %r, expected %d (one row per frame, in order)" %
                                (path, lineno, row[col["frame"]], len(cams)))
            def number(c):
                try:
                    v = float(row[col[c]])
                except ValueError:
                    v = float("nan")
                if not math.isfinite(v):
                    raise FeedError("%s:%d: %s: not a number: %r" % (path, lineno, c, row[col[c]]))
                return v
            cam = {field: number(c) for c, field in FIELDS}
            if geo:
                lat, lon = world_to_geodetic(number("camera_x"), number("camera_y"))
                cam["camera-heading"] = yaw_to_heading(number("camera_yaw"))
                cam["camera-latitude"] = lat
                cam["camera-longitude"] = lon
            cams.append(cam)
    if not cams:
        raise FeedError("%s: no frames after the header" % path)
    return cams


def camera_event(cam):
    s = Gst.Structure.new_empty(EVENT_NAME)
    for field in tuple(f for _, f in FIELDS) + GEO_FIELDS:
        if field in cam:
            s.set_value(field, float(cam[field]))
    return Gst.Event.new_custom(Gst.EventType.CUSTOM_DOWNSTREAM, s)


class Feed:
    """The pipeline, its usvpose (.element) and the frame count (.frames)."""

    def __init__(self, clip, log, cameras, props=(), element="usvpose"):
        self.cameras = cameras
        self.frames = 0
        self.short = False
        self.pipeline = Gst.parse_launch(
            "filesrc name=src ! qtdemux ! h264parse ! avdec_h264 "
            "! identity name=camera-feed silent=true ! %s name=pose ! fakesink" % element)
        self.pipeline.get_by_name("src").set_property("location", clip)
        self.element = self.pipeline.get_by_name("pose")
        for p in props:
            key, eq, value = p.partition("=")
            if not eq or not key:
                raise FeedError("--set %s: expected PROPERTY=VALUE" % p)
            if self.element.find_property(key) is None:
                raise FeedError("--set %s: %s has no property %s" % (p, element, key))
            Gst.util_set_object_arg(self.element, key, value)
        self.element.set_property("pose-log", log)
        self.pad = self.pipeline.get_by_name("camera-feed").get_static_pad("src")
        self.pad.add_probe(Gst.PadProbeType.BUFFER, self._on_buffer)

    def _on_buffer(self, pad, info):
        n = self.frames
        if n >= len(self.cameras):
            if not self.short:
                self.short = True
                self.pipeline.post_message(Gst.Message.new_application(
                    self.pipeline, Gst.Structure.new_empty("camera-feed-short")))
            return Gst.PadProbeReturn.DROP
        self.frames += 1
        pad.push_event(camera_event(self.cameras[n]))
        return Gst.PadProbeReturn.OK

    def run(self):
        """Plays the clip to the end. Returns None when done, else what went wrong."""
        bus = self.pipeline.get_bus()
        self.pipeline.set_state(Gst.State.PLAYING)
        msg = bus.timed_pop_filtered(Gst.CLOCK_TIME_NONE, Gst.MessageType.ERROR |
                                     Gst.MessageType.EOS | Gst.MessageType.APPLICATION)
        problem = None
        if msg.type == Gst.MessageType.ERROR:
            err, debug = msg.parse_error()
            problem = "%s (%s)" % (err.message, debug)
        elif msg.type == Gst.MessageType.APPLICATION:
            problem = ("the truth is short: it has %d rows, and the clip has a frame %d" %
                       (len(self.cameras), len(self.cameras)))
        self.pipeline.set_state(Gst.State.NULL)
        return problem


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--clip", required=True)
    ap.add_argument("--truth", required=True)
    ap.add_argument("--log", required=True)
    ap.add_argument("--set", action="append", default=[], metavar="PROPERTY=VALUE")
    args = ap.parse_args()

    Gst.init(None)
    try:
        cameras = read_cameras(args.truth)
        if Gst.ElementFactory.find("usvpose") is None:
            print("camera-feed.py: the usvpose element is not found (GST_PLUGIN_PATH)",
                  file=sys.stderr)
            return 1
        feed = Feed(args.clip, args.log, cameras, args.set)
    except FeedError as e:
        print("camera-feed.py: " + str(e), file=sys.stderr)
        return 2
    except GLib.Error as e:  # parse_launch
        print("camera-feed.py: %s" % e, file=sys.stderr)
        return 1
    problem = feed.run()
    if problem:
        print("camera-feed.py: %s: %s" % (args.clip, problem), file=sys.stderr)
        return 1
    if feed.frames < len(cameras):
        print("camera-feed.py: note: the clip has %d frames, the truth %d rows" %
              (feed.frames, len(cameras)), file=sys.stderr)
    print("camera-feed.py: %s: %d frames, each with its camera (%s)" %
          (args.clip, feed.frames, EVENT_NAME), file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
