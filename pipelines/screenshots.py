#!/usr/bin/python3
"""screenshots.py: takes PNG screenshots of usvpose's overlay and debug
views on one frame of a clip, as in the documentation (docs/images/).

  pipelines/screenshots.py --out DIR [--scene NAME | --clip FILE --roi X,Y,W,H]
                           [--frame N] [--build-dir BUILD_DIR]

  --out        folder for the PNG files (created)
  --scene      take the frame from the benchmark scene NAME (e.g. trial2;
               docs/scenes.md), rendered at 1280x720 by
               BUILD_DIR/tests/bench/scene/usvpose-scene into --out (about
               a second a frame on 2 cores); the selection is the middle of
               the boat's box in frame 0 of its ground truth
  --clip       the video to take the frame from; default: the sample clip,
               rendered by BUILD_DIR/tests/sample/usvpose-sample (1280x720,
               90 frames) into --out
  --roi        the selection in frame 0 for the histogramming pictures
               (default for the sample clip: usvpose-sample --print-roi)
  --frame      the frame to show (default 60)
  --build-dir  where the plugin and usvpose-sample were built (default
               BUILD_DIR from the environment, else build)

Writes, each 640x360:
  screen-full.png                 the whole frame, scaled down: thresholding
                                  with the overlay
  screen-overlay.png              the 320x180 pixels around the boat, each
                                  shown 2x2: histogramming with the overlay
  screen-mask-thresholding.png    the same crop, view=mask, thresholding
  screen-mask-histogramming.png   the same crop, view=mask, histogramming
  screen-backprojection.png       the same crop, view=backprojection

Each picture comes from its own pipeline
  filesrc ! decodebin ! videoconvert ! usvpose ... ! videoconvert
    [! videoscale] ! video/x-raw,format=RGB ! appsink
and is written with Python's zlib (no image library needed). Needs
python3-gi and the GStreamer plugins of pipelines/setup.sh.
"""

import argparse
import json
import os
import struct
import subprocess
import sys
import tempfile
import zlib

import gi

gi.require_version("Gst", "1.0")
gi.require_version("GstVideo", "1.0")
from gi.repository import Gst, GstVideo  # noqa: E402

OUT_W, OUT_H = 640, 360


def write_png(path, width, height, rows):
    """rows: list of bytes, RGB, width*3 each."""
    raw = b"".join(b"\x00" + r for r in rows)

    def chunk(kind, data):
        return (struct.pack(">I", len(data)) + kind + data
                + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))

    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n")
        f.write(chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)))
        f.write(chunk(b"IDAT", zlib.compress(raw, 9)))
        f.write(chunk(b"IEND", b""))


def grab(clip, props, frame, scale=None, log=None):
    """Runs usvpose over clip and returns (width, height, rows) of frame."""
    scaler, size = ("! videoscale ", ",width=%d,height=%d" % scale) if scale else ("", "")
    pipeline = Gst.parse_launch(
        "filesrc name=src ! decodebin ! videoconvert ! usvpose name=u ! videoconvert %s"
        "! video/x-raw,format=RGB%s ! appsink name=sink sync=false" % (scaler, size))
    pipeline.get_by_name("src").set_property("location", clip)
    u = pipeline.get_by_name("u")
    for name, value in props.items():
        Gst.util_set_object_arg(u, name, value)
    if log:
        u.set_property("pose-log", log)
    sink = pipeline.get_by_name("sink")
    pipeline.set_state(Gst.State.PLAYING)
    result = None
    try:
        for _ in range(frame + 1):
            sample = sink.emit("try-pull-sample", 30 * Gst.SECOND)
            if sample is None:
                break
            result = sample
        if result is None or _ != frame:
            raise SystemExit("screenshots.py: %s has no frame %d" % (clip, frame))
        info = GstVideo.VideoInfo.new_from_caps(result.get_caps())
        buf = result.get_buffer()
        ok, m = buf.map(Gst.MapFlags.READ)
        try:
            stride = info.stride[0]
            data = bytes(m.data)
        finally:
            buf.unmap(m)
        rows = [data[y * stride:y * stride + info.width * 3] for y in range(info.height)]
        return info.width, info.height, rows
    finally:
        pipeline.set_state(Gst.State.NULL)


def crop(width, height, rows, cx, cy):
    """The OUT_W/2 x OUT_H/2 pixels around (cx, cy), each shown 2x2."""
    cw, ch = min(OUT_W // 2, width), min(OUT_H // 2, height)
    x0 = int(min(max(cx - cw / 2, 0), width - cw))
    y0 = int(min(max(cy - ch / 2, 0), height - ch))
    out = []
    for r in rows[y0:y0 + ch]:
        line = r[x0 * 3:(x0 + cw) * 3]
        wide = b"".join(line[i:i + 3] * 2 for i in range(0, len(line), 3))
        out += [wide, wide]
    return cw * 2, ch * 2, out


def main(argv):
    doc = __doc__.split("\n\n")
    p = argparse.ArgumentParser(prog="screenshots.py", description=doc[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", required=True)
    p.add_argument("--scene")
    p.add_argument("--clip")
    p.add_argument("--roi")
    p.add_argument("--frame", type=int, default=60)
    p.add_argument("--build-dir", default=os.environ.get("BUILD_DIR", "build"))
    a = p.parse_args(argv)
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    build = a.build_dir if os.path.isabs(a.build_dir) else os.path.join(root, a.build_dir)
    os.makedirs(a.out, exist_ok=True)
    if os.path.isdir(os.path.join(build, "gst")):
        os.environ["GST_PLUGIN_PATH"] = os.pathsep.join(
            filter(None, [os.path.join(build, "gst"), os.environ.get("GST_PLUGIN_PATH")]))

    clip, roi = a.clip, a.roi
    if a.scene:
        if clip:
            p.error("--scene and --clip exclude each other")
        scene_dir = os.path.join(a.out, "scene")
        program = os.path.join(build, "tests", "bench", "scene", "usvpose-scene")
        subprocess.run([program, a.scene, "--out", scene_dir, "--width", "1280", "--height",
                        "720", "--frames", str(a.frame + 1)], check=True, timeout=1800)
        clip = os.path.join(scene_dir, a.scene + ".mp4")
        with open(os.path.join(scene_dir, a.scene + ".gt.csv")) as f:
            row = dict(zip(f.readline().strip().split(","), f.readline().strip().split(",")))
        if row.get("visible") != "1":
            raise SystemExit("screenshots.py: the boat is not visible in frame 0 of " + a.scene)
        w = max(3, round(0.35 * int(row["bw"])))
        h = max(3, round(0.35 * int(row["bh"])))
        roi = roi or "%d,%d,%d,%d" % (round(float(row["x"]) - w / 2), round(float(row["y"]) - h / 2), w, h)
    if clip is None:
        clip = os.path.join(a.out, "sample.mp4")
        sample = os.path.join(build, "tests", "sample", "usvpose-sample")
        out = subprocess.run([sample, "--out", clip, "--frames", "90", "--print-roi"],
                             check=True, stdout=subprocess.PIPE, text=True, timeout=120)
        roi = roi or out.stdout.strip()
    if roi is None:
        p.error("--roi is needed with --clip (the boat's box in frame 0)")

    Gst.init(None)
    if not Gst.ElementFactory.find("usvpose"):
        raise SystemExit("screenshots.py: the usvpose element was not found (build it first)")
    hist = {"algorithm": "histogramming", "roi": "<%s>" % roi}
    # The thresholding pictures name their algorithm (the element's default
    # is hybrid).
    thr = {"algorithm": "thresholding"}

    with tempfile.TemporaryDirectory() as tmp:
        log = os.path.join(tmp, "poses.jsonl")
        grab(clip, thr, a.frame, log=log)
        with open(log) as f:
            pose = [json.loads(line) for line in f][a.frame]
    if pose["state"] != "tracking":
        raise SystemExit("screenshots.py: the boat is not tracked in frame %d" % a.frame)
    cx, cy = pose["x"], pose["y"]

    written = []

    def save(name, picture):
        path = os.path.join(a.out, name)
        write_png(path, *picture)
        written.append(path)

    save("screen-full.png", grab(clip, thr, a.frame, scale=(OUT_W, OUT_H)))
    save("screen-overlay.png", crop(*grab(clip, hist, a.frame), cx, cy))
    save("screen-mask-thresholding.png", crop(*grab(clip, dict(thr, view="mask"), a.frame), cx, cy))
    save("screen-mask-histogramming.png",
         crop(*grab(clip, dict(hist, view="mask"), a.frame), cx, cy))
    save("screen-backprojection.png",
         crop(*grab(clip, dict(hist, view="backprojection"), a.frame), cx, cy))
    for path in written:
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
