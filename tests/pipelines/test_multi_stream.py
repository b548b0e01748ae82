"""pipelines/multi-stream.sh: three clips with different boat paths through
one gst-launch-1.0 process, one usvpose per stream, each with its own
properties, log and annotated MP4.

- one process ran, with three usvpose elements (60, 75 and 90 frames);
- each log has its own clip's frames, on its own clip's boat (and not on
  the others': the streams don't mix);
- the per-stream properties took effect and stayed in their stream:
  stream 1 has thresholding (set: the default is hybrid, which needs a few
  frames before it tracks) and tracks from its first frame, stream 2 has
  histogramming with a selection and tracks from its first frame; stream 3
  has histogramming without one and stays idle;
- each MP4 is H.264 with all frames; VIDEO=none writes only the logs.
"""

import os
import re

from common import (PIPELINES, centre_errors, check, discover, done, env, median, read_log,
                    render, run, show, workdir)

FRAMES = (60, 75, 90)  # the boat crosses the frame at three speeds
SCRIPT = os.path.join(PIPELINES, "multi-stream.sh")


def main():
    work = workdir("multi-stream")
    clips, truths, rois = [], [], []
    for seed in (1, 2, 3):
        clip = os.path.join(work, "clip%d.mp4" % seed)
        truth, roi = render(clip, FRAMES[seed - 1], seed=seed, hull=True)
        clips.append(clip)
        truths.append(truth)
        rois.append(roi)

    out = os.path.join(work, "out")
    p = run(["bash", SCRIPT, out,
             clips[0], "algorithm=thresholding", "orientation=pca",
             clips[1], "algorithm=histogramming", "roi=<%d,%d,%d,%d>" % tuple(rois[1]),
             clips[2], "algorithm=histogramming"], timeout=120)
    if p.returncode != 0:
        show(p)
    check(p.returncode == 0, "multi-stream.sh: exit 0 (%.1f s)" % p.elapsed)
    check(p.out.count("+ gst-launch-1.0 -e") == 1 and len(re.findall(r"usvpose name=usvpose\d", p.out)) == 3,
          "one gst-launch-1.0 process with three usvpose elements")
    check("usvpose name=usvpose2 pose-log=%s/stream2.poses.jsonl algorithm=histogramming" % out in p.out,
          "stream 2 gets its own properties")

    logs = [read_log(os.path.join(out, "stream%d.poses.jsonl" % (i + 1))) for i in range(3)]
    # Stream 3 has histogramming without a selection: idle throughout, while
    # the selection given to stream 2 does not reach it.
    check(len(logs[2]) == FRAMES[2] and {q["state"] for q in logs[2]} == {"idle"},
          "stream 3 (histogramming, no roi): %d lines, all idle" % len(logs[2]))
    for i in range(2):
        poses = logs[i]
        own = centre_errors(poses, truths[i])
        check(len(poses) == FRAMES[i] and len(own) == FRAMES[i] and median(own) < 1.5,
              "stream %d: %d lines, all tracking, median %.2f px from its boat"
              % (i + 1, len(poses), median(own)))
        for j in range(3):
            if j != i:
                other = centre_errors(poses, truths[j])
                check(median(other) > 5 * max(median(own), 0.5),
                      "stream %d is not on clip %d's boat (median %.1f px)" % (i + 1, j + 1,
                                                                             median(other)))
    for i in range(3):
        codec, frames, w, h, _ = discover(os.path.join(out, "stream%d.mp4" % (i + 1)))
        check("H.264" in codec and frames == FRAMES[i], "stream %d: %s MP4 with %d frames"
              % (i + 1, codec, frames))

    out2 = os.path.join(work, "logs-only")
    p = run(["bash", SCRIPT, out2, clips[0], clips[2]], timeout=60, env=env(VIDEO="none"))
    files = sorted(os.listdir(out2)) if os.path.isdir(out2) else []
    check(p.returncode == 0 and files == ["stream1.poses.jsonl", "stream2.poses.jsonl"],
          "VIDEO=none: only the logs (%s)" % files)
    check(len(read_log(os.path.join(out2, "stream2.poses.jsonl"))) == FRAMES[2],
          "VIDEO=none: stream 2 complete")

    p = run(["bash", SCRIPT, out2, "algorithm=thresholding", clips[0]], timeout=30)
    check(p.returncode == 2 and "comes before any input" in p.out,
          "a property before any input is refused")
    done()


if __name__ == "__main__":
    main()
