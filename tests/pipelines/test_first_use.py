"""What a new user runs first, as the docs show it: the poses on the
terminal (silent=false with gst-launch-1.0 -v), --help of demo.sh and
setup.sh, live-view.sh without a display, transcode.sh and rtsp-serve.py on
files that aren't video, the progress line at the end, meson devenv from the
repository root, and the examples the docs show: the GstHarness file in
docs/pipelines.md, the run lines in docs/metadata.md and the pose log line in
docs/getting-started.md, which the demo writes."""

import json
import os
import re
import time

from common import (BUILD, PIPELINES, PYTHON, ROOT, SAMPLE, check, done, env, read_log, render,
                    run, show, workdir)

PLUGIN = os.path.join(BUILD, "gst")


def doc(name):
    with open(os.path.join(ROOT, "docs", name)) as f:
        return f.read()


def blocks(text, lang):
    return re.findall(r"^```%s\n(.*?)^```" % lang, text, re.M | re.S)


def main():
    work = workdir("first-use")
    clip = os.path.join(work, "clip.mp4")
    render(clip, 12)
    plugin_env = env(GST_PLUGIN_PATH=PLUGIN)

    # 1. The poses on the terminal: the one-liner getting-started opens with.
    guide = doc("getting-started.md")
    line = next((b for b in blocks(guide, "sh") if "silent=false" in b), "")
    check("gst-launch-1.0 -v" in line and "silent=false" in line,
          "getting-started shows the gst-launch-1.0 -v ... silent=false one-liner")
    for silent in ("false", "true"):
        p = run(["gst-launch-1.0", "-v", "filesrc", "location=" + clip, "!", "decodebin", "!",
                 "usvpose", "silent=" + silent, "!", "fakesink"], timeout=60, env=plugin_env)
        printed = re.findall(r"GstUsvPose:usvpose0: last-message = (\{.*\})$", p.out, re.M)
        if silent == "false":
            frames = [json.loads(m)["frame"] for m in printed]
            check(p.returncode == 0 and frames == list(range(12)),
                  "gst-launch-1.0 -v, silent=false: one last-message per frame (%d)" % len(frames))
        else:
            check(p.returncode == 0 and not printed, "silent=true (the default): no poses printed")

    # 2. --help of the two scripts that build: usage, and nothing done.
    nowhere = os.path.join(work, "no-build")
    for name in ("demo.sh", "setup.sh"):
        p = run(["bash", os.path.join(PIPELINES, name), "--help"], timeout=30,
                env=env(BUILD_DIR=nowhere, OUT_DIR=os.path.join(work, "no-out")))
        check(p.returncode == 2 and "pipelines/%s" % name in p.out and "Environment" in p.out
              and not os.path.exists(nowhere) and p.elapsed < 10,
              "%s --help: usage, exit 2, nothing built" % name)

    # 3. live-view.sh with no display: one line, at once.
    bare = env()
    for k in ("DISPLAY", "WAYLAND_DISPLAY", "SINK"):
        bare.pop(k, None)
    p = run(["bash", os.path.join(PIPELINES, "live-view.sh"), clip], timeout=30, env=bare)
    check(p.returncode == 1 and "no display: use transcode.sh, or set DISPLAY" in p.out
          and "Segmentation" not in p.out and p.elapsed < 10,
          "live-view.sh without a display: 'no display', exit 1 (%.1f s)" % p.elapsed)

    # 4. transcode.sh and rtsp-serve.py on what isn't video.
    text = os.path.join(work, "notes.txt")
    with open(text, "w") as f:
        f.write("not a video\n")
    audio = os.path.join(work, "audio.ogg")
    p = run(["gst-launch-1.0", "-q", "audiotestsrc", "num-buffers=20", "!", "audioconvert", "!",
             "vorbisenc", "!", "oggmux", "!", "filesink", "location=" + audio], timeout=30)
    check(p.returncode == 0, "an audio-only file to feed them")
    missing = os.path.join(work, "missing.mp4")
    transcode = os.path.join(PIPELINES, "transcode.sh")
    for path, want in ((missing, "cannot read"), (text, "not a video file"),
                       (audio, "no video stream")):
        out, log = os.path.join(work, "out.mp4"), os.path.join(work, "out.jsonl")
        p = run(["bash", transcode, path, out, log], timeout=30, env=plugin_env)
        said = [l for l in p.out.splitlines() if l.strip()]
        check(p.returncode == 1 and len(said) == 1 and said[0].startswith("transcode.sh: " + want)
              and not os.path.exists(out) and not os.path.exists(log),
              "transcode.sh %s: one line '%s', exit 1, no outputs: %r"
              % (os.path.basename(path), want, said))
        p = run([PYTHON, os.path.join(PIPELINES, "rtsp-serve.py"), path, "--port", "0"],
                timeout=30)
        check(p.returncode == 2 and want in p.out and "serving" not in p.out,
              "rtsp-serve.py %s: refused before serving ('%s')" % (os.path.basename(path), want))

    # 5. The progress line at the end of a whole file says 100 %. Two whole
    # seconds: progressreport's own last line says 1 / 2 seconds (50 %).
    two = os.path.join(work, "two-seconds.mp4")
    render(two, 60)
    out, log = os.path.join(work, "two-annotated.mp4"), os.path.join(work, "two.jsonl")
    p = run(["bash", transcode, two, out, log], timeout=60, env=env(PROGRESS="1"))
    if p.returncode != 0:
        show(p)
    progress = re.findall(r"^progress \(.*\): (\d+) / (\d+) seconds \(\s*([\d.]+) %\)$", p.out, re.M)
    check(p.returncode == 0 and progress and progress[-1][2] == "100.0"
          and progress[-1][0] == progress[-1][1],
          "transcode.sh: the last progress line says 100 %%: %s" % (progress[-1:],))

    # 6. meson devenv from the repository root, as the docs show it.
    check("meson devenv -C build -w ." in doc("pipelines.md"),
          "pipelines.md: meson devenv -C build -w .")
    p = run(["meson", "devenv", "-C", BUILD, "-w", ".", "bash", "-c",
             "pwd; gst-inspect-1.0 usvpose >/dev/null && echo found"], timeout=60, cwd=ROOT)
    check(p.returncode == 0 and p.out.split()[:2] == [os.path.realpath(ROOT), "found"]
          if p.out.split() else False,
          "meson devenv -C BUILD -w . opens in the repository root and finds usvpose")

    # 7. The docs' examples: the GstHarness file in full, the C app's run lines.
    with open(os.path.join(PIPELINES, "apps", "usvpose-harness.c")) as f:
        harness = f.read()
    check(harness in blocks(doc("pipelines.md"), "c"),
          "pipelines.md shows pipelines/apps/usvpose-harness.c in full")
    for b in blocks(doc("metadata.md"), "sh"):
        if "./usvpose-poses" in b:
            runs = [l for l in b.splitlines() if l.startswith("./usvpose-poses")
                    or " ./usvpose-poses" in l]
            check("export GST_PLUGIN_PATH=" in b or all("GST_PLUGIN_PATH=" in l for l in runs),
                  "metadata.md: every usvpose-poses run line has GST_PLUGIN_PATH")

    # 8. The log line getting-started shows is one the demo writes: the
    # sample clip as demo.sh renders it, through usvpose with the defaults.
    sample, truth = os.path.join(work, "sample.mp4"), os.path.join(work, "sample.truth.csv")
    p = run([SAMPLE, "--out", sample, "--truth", truth], timeout=60)
    check(p.returncode == 0, "usvpose-sample renders the demo's clip")
    demo_log = os.path.join(work, "sample.poses.jsonl")
    t0 = time.time()
    p = run(["gst-launch-1.0", "-q", "filesrc", "location=" + sample, "!", "decodebin", "!",
             "videoconvert", "!", "usvpose", "pose-log=" + demo_log, "!", "fakesink"],
            timeout=90, env=plugin_env)
    check(p.returncode == 0, "the demo's analysis (%.1f s)" % (time.time() - t0))
    # The clip is encoded with a fixed thread count, so it is the same on
    # every machine; the numbers may still differ in their last digits where
    # another CPU sums floating point in another order, never more.
    poses = read_log(demo_log)
    by_frame = {q["frame"]: q for q in poses}
    shown = [json.loads(l) for b in blocks(guide, "json") for l in b.splitlines()
             if l.startswith("{")]
    differ = []
    for q in shown:
        w = by_frame.get(q["frame"])
        if w is None or sorted(w) != sorted(q):
            differ.append((q["frame"], "no such line" if w is None else "other fields"))
            continue
        for k, v in q.items():
            same = (abs(v - w[k]) <= 1e-5 * max(1.0, abs(v))
                    if isinstance(v, float) and isinstance(w[k], float) else v == w[k])
            if not same:
                differ.append((q["frame"], k, v, w[k]))
    check(shown and not differ,
          "getting-started's log lines are lines of the demo's log (%d shown, differing: %s)"
          % (len(shown), differ))
    tracking = sum(q["state"] == "tracking" for q in poses)
    summary = "summary: %d frames in the log, %d tracking" % (len(poses), tracking)
    check(summary in guide, "getting-started's summary: '%s'" % summary)
    done()


if __name__ == "__main__":
    main()
