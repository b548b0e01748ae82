"""The example applications in pipelines/apps/, built and run as a user
would, each compared with the pose log written in the same run.

1. Python (PyGObject): usvpose-poses.py --source roi-meta (the "usv-pose"
   param of the ROI meta, in a pad probe) and --source message (the
   "usvpose" bus message) print the same poses as the log.
2. C: the build is installed into a scratch folder, usvpose-poses.c is
   compiled with `cc ... $(pkg-config --cflags --libs gstreamer-usvpose-1.0)`
   against it, and its GstUsvPoseMeta lines are the log's, byte for byte;
   with --width 320 (videoscale after usvpose) the meta is rescaled.
"""

import glob
import json
import os
import tempfile

from common import (BUILD, PIPELINES, PYTHON, check, done, env, fail, read_log, render, run,
                    show, workdir)

FRAMES = 60
APPS = os.path.join(PIPELINES, "apps")
FIELDS = ("x", "y", "theta", "heading", "confidence", "width", "height", "vx", "vy",
          "ground_x", "ground_y", "ground_theta", "ground_heading", "ground_speed", "latitude",
          "longitude", "target_bearing", "target_range", "target_range_px")
# The log's fields, in order (the Python app adds "box" after them).
LOG_KEYS = ["frame", "pts", "state"] + list(FIELDS)


def same_pose(a, b, tol=1e-6, scale=1.0):
    """a is b; with scale, a is b in a picture scaled by scale both ways
    (pixel centres at integer coordinates: x' = (x + 0.5) * scale - 0.5)."""
    if a["frame"] != b["frame"] or a["pts"] != b["pts"] or a["state"] != b["state"]:
        return False
    for k in FIELDS:
        if (a[k] is None) != (b[k] is None):
            return False
        if a[k] is not None:
            want = b[k]
            if k in ("x", "y"):
                want = (b[k] + 0.5) * scale - 0.5
            elif k in ("width", "height", "vx", "vy", "target_range_px"):
                want = b[k] * scale
            if abs(a[k] - want) > tol:
                return False
    return True


def main():
    work = workdir("apps")
    clip = os.path.join(work, "clip.mp4")
    truth, roi = render(clip, FRAMES)
    # With a target and a camera: the fields they give are printed (null
    # until the vision core fills them, and then equal to the log's).
    props = ["algorithm=histogramming", "roi=<%d,%d,%d,%d>" % tuple(roi), "target=<20,30>",
             "camera-pitch=30", "camera-roll=0", "camera-hfov=70", "camera-altitude=40"]
    plugin_env = env(GST_PLUGIN_PATH=os.path.join(BUILD, "gst"))

    # 1. Python
    for source in ("roi-meta", "message"):
        log = os.path.join(work, "py-%s.jsonl" % source)
        p = run([PYTHON, os.path.join(APPS, "usvpose-poses.py"), clip, "--source", source]
                + props + ["pose-log=" + log], timeout=60, env=plugin_env)
        if p.returncode != 0:
            show(p)
        check(p.returncode == 0, "Python, %s: exit 0" % source)
        printed = [json.loads(line) for line in p.out.splitlines() if line.startswith("{")]
        logged = read_log(log)
        check(len(printed) == FRAMES and len(logged) == FRAMES,
              "Python, %s: a pose per frame (%d printed)" % (source, len(printed)))
        check(all(same_pose(a, b) for a, b in zip(printed, logged)),
              "Python, %s: the poses equal the log's" % source)
        check(sum(q["state"] == "tracking" for q in printed) == FRAMES,
              "Python, %s: tracking throughout" % source)
        check(all(list(q)[:len(LOG_KEYS)] == LOG_KEYS for q in printed)
              and all(list(q) == LOG_KEYS for q in logged),
              "Python, %s: every line has the log's fields in order, the new ones "
              "(target_range_px, ground_x, ...) too" % source)
        if source == "roi-meta":
            boxes = [q["box"] for q in printed]
            check(all(b[2] > 0 and b[3] > 0 and b[0] <= q["x"] <= b[0] + b[2]
                      and b[1] <= q["y"] <= b[1] + b[3] for b, q in zip(boxes, printed)),
                  "Python, roi-meta: the ROI rectangle holds the centre")

    # 2. C through pkg-config, against an installed copy
    with tempfile.TemporaryDirectory(dir=work) as dest:
        p = run(["meson", "install", "-C", BUILD, "--no-rebuild", "--quiet", "--destdir", dest],
                timeout=120)
        if p.returncode != 0:
            show(p)
            fail("meson install failed")
        pcs = glob.glob(os.path.join(dest, "**", "gstreamer-usvpose-1.0.pc"), recursive=True)
        check(len(pcs) == 1, "installed: %s" % os.path.relpath(pcs[0], dest) if pcs else "no .pc")
        # The .pc file as it would be at its install prefix, moved under dest.
        pcdir = os.path.join(dest, "pkgconfig-here")
        os.makedirs(pcdir)
        with open(pcs[0]) as f:
            text = f.read()
        prefix = next(line.split("=", 1)[1] for line in text.splitlines()
                      if line.startswith("prefix="))
        with open(os.path.join(pcdir, "gstreamer-usvpose-1.0.pc"), "w") as f:
            f.write(text.replace("prefix=" + prefix, "prefix=" + dest + prefix, 1))
        pc_env = env(PKG_CONFIG_PATH=pcdir)
        flags = run(["pkg-config", "--cflags", "--libs", "gstreamer-usvpose-1.0"], timeout=30,
                    env=pc_env)
        check(flags.returncode == 0 and "-lgstusvposemeta-1.0" in flags.out,
              "pkg-config gstreamer-usvpose-1.0: %s" % flags.out.strip())
        exe = os.path.join(work, "usvpose-poses")
        p = run(["cc", "-Wall", "-Wextra", "-Werror", os.path.join(APPS, "usvpose-poses.c"),
                 "-o", exe] + flags.out.split(), timeout=120)
        if p.returncode != 0:
            show(p)
        check(p.returncode == 0, "cc usvpose-poses.c $(pkg-config ...): builds without warnings")
        libdir = os.path.dirname(glob.glob(os.path.join(dest, "**", "libgstusvposemeta-1.0.so.0"),
                                           recursive=True)[0])
        run_env = env(GST_PLUGIN_PATH=os.path.join(BUILD, "gst"), LD_LIBRARY_PATH=libdir)
        log = os.path.join(work, "c.jsonl")
        p = run([exe, clip] + props + ["pose-log=" + log], timeout=60, env=run_env)
        if p.returncode != 0:
            show(p)
        with open(log) as f:
            logged = f.read()
        check(p.returncode == 0 and p.out == logged and len(read_log(log)) == FRAMES,
              "C: the GstUsvPoseMeta lines are the log's, byte for byte")
        check(all(list(q) == LOG_KEYS for q in read_log(log)),
              "C: every line has the log's fields in order, target_range_px last")
        ldd = run(["ldd", exe], timeout=30, env=run_env)
        check(libdir in ldd.out, "C: linked to the installed libgstusvposemeta-1.0")
        p = run([exe, clip, "--width", "320"] + props + ["pose-log=" + log], timeout=60, env=run_env)
        scaled = [json.loads(line) for line in p.out.splitlines()]
        logged = read_log(log)
        check(p.returncode == 0 and len(scaled) == FRAMES
              and all(same_pose(a, b, 1e-4, 0.5) for a, b in zip(scaled, logged)),
              "C, --width 320: the meta follows videoscale ((x + 0.5) / 2 - 0.5, width "
              "and height halved)")
    done()


if __name__ == "__main__":
    main()
