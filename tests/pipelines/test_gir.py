"""GObject introspection of the meta library (GstUsvPose-1.0.typelib, built
by gst/usvpose/meson.build when gobject-introspection is installed), from
PyGObject on GStreamer 1.22: what works, and the one thing that does not,
exactly as docs/metadata.md says.

Works: the namespace loads; GstUsvPose.UsvPoseState and its names
(usv_pose_state_get_name); the meta's API type and GstMetaInfo; the
UsvPoseMeta record with its fields.

And a buffer's GstUsvPoseMeta: GstUsvPose.buffer_get_usv_pose_meta(buf)
returns it as GstUsvPose.UsvPoseMeta with its fields, equal to the pose
log's values. (Gst.Buffer.get_meta() alone gives a plain Gst.Meta that
PyGObject cannot cast; that is why the getter is a real function.)
"""

import ast
import json
import os

from common import BUILD, PYTHON, check, done, env, fail, render, run, show, workdir

CODE = r"""
import sys, gi
gi.require_version("Gst", "1.0")
gi.require_version("GstUsvPose", "1.0")
from gi.repository import Gst, GstUsvPose
Gst.init(None)
S = GstUsvPose.UsvPoseState
print("states", [int(S.IDLE), int(S.SEARCHING), int(S.TRACKING), int(S.LOST)])
print("names", [GstUsvPose.usv_pose_state_get_name(s) for s in (S.IDLE, S.SEARCHING, S.TRACKING, S.LOST)])
print("api", GstUsvPose.usv_pose_meta_api_get_type().name)
print("info", GstUsvPose.usv_pose_meta_get_info().api.name)
fields = [f.get_name() for f in GstUsvPose.UsvPoseMeta.__info__.get_fields()]
print("fields", fields)
# thresholding: a pose from the first frame (the 5-frame clip is too short
# and too fast for hybrid to acquire, and this test is about the bindings)
p = Gst.parse_launch("filesrc name=src ! decodebin ! usvpose name=pose algorithm=thresholding ! fakesink name=sink")
p.get_by_name("src").set_property("location", sys.argv[1])
p.get_by_name("pose").set_property("pose-log", sys.argv[2])
seen = []
def probe(pad, info):
    m = GstUsvPose.buffer_get_usv_pose_meta(info.get_buffer())
    if m is None:
        seen.append("none")
    else:
        seen.append("%s %d %s %r %r %r" % (type(m).__name__, m.frame,
                    GstUsvPose.usv_pose_state_get_name(m.state), m.x, m.y, m.theta))
    return Gst.PadProbeReturn.OK
p.get_by_name("sink").get_static_pad("sink").add_probe(Gst.PadProbeType.BUFFER, probe)
p.set_state(Gst.State.PLAYING)
p.get_bus().timed_pop_filtered(30 * Gst.SECOND, Gst.MessageType.EOS | Gst.MessageType.ERROR)
p.set_state(Gst.State.NULL)
for s in seen:
    print("meta", s)
"""


def main():
    work = workdir("gir")
    typelib = os.path.join(BUILD, "gst", "usvpose", "GstUsvPose-1.0.typelib")
    check(os.path.isfile(typelib), "the typelib was built: %s" % os.path.relpath(typelib, BUILD))
    clip = os.path.join(work, "clip.mp4")
    render(clip, 5)
    libdir = os.path.join(BUILD, "gst", "usvpose")
    log = os.path.join(work, "poses.jsonl")
    p = run([PYTHON, "-c", CODE, clip, log], timeout=60,
            env=env(GI_TYPELIB_PATH=libdir, LD_LIBRARY_PATH=libdir,
                    GST_PLUGIN_PATH=os.path.join(BUILD, "gst")))
    if p.returncode != 0:
        show(p)
        fail("the introspection script failed")
    got = {}
    for line in p.out.splitlines():
        key, _, value = line.partition(" ")
        got.setdefault(key, []).append(value)
    check(got.get("states") == ["[0, 1, 2, 3]"], "GstUsvPose.UsvPoseState: IDLE..LOST = 0..3")
    check(got.get("names") == ["['idle', 'searching', 'tracking', 'lost']"],
          "usv_pose_state_get_name: the log's names")
    check(got.get("api") == ["GstUsvPoseMetaAPI"] and got.get("info") == ["GstUsvPoseMetaAPI"],
          "the meta's API type and GstMetaInfo")
    # The C struct's fields, in order; new ones may follow (the meta keeps
    # reserved padding so that fields can be added), none renamed or removed.
    fields = ["meta", "frame", "state", "x", "y", "theta", "has_heading", "heading",
              "confidence", "width", "height"]
    have = ast.literal_eval(got["fields"][0]) if len(got.get("fields", [])) == 1 else []
    check(have[:len(fields)] == fields and len(set(have)) == len(have),
          "GstUsvPose.UsvPoseMeta has the C struct's fields, in order: %s" % have)
    meta = got.get("meta", [])
    lines = [json.loads(line) for line in open(log)]
    check(len(meta) == len(lines) == 5, "one meta per frame, as many as log lines: %d, %d"
          % (len(meta), len(lines)))
    tracked = 0
    for m, line in zip(meta, lines):
        kind, frame, state, x, y, theta = m.split(" ")
        check(kind == "UsvPoseMeta", "GstUsvPose.buffer_get_usv_pose_meta gives the typed meta")
        check(int(frame) == line["frame"] and state == line["state"],
              "frame %s: frame and state as in the log" % frame)
        if state == "tracking":
            tracked += 1
            for name, value in (("x", x), ("y", y), ("theta", theta)):
                check(abs(float(value) - line[name]) < 1e-5,
                      "frame %s: %s %s as in the log (%s)" % (frame, name, value, line[name]))
    check(tracked > 0, "the boat was tracked in %d of the frames" % tracked)
    done()


if __name__ == "__main__":
    main()
