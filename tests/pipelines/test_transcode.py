"""pipelines/transcode.sh on files that are not the sample's own MP4.

1. "Any video file": a WebM (VP8 video + Vorbis audio) becomes an annotated
   H.264 MP4 with the same frames, and a pose log with a line per frame on
   the boat; the audio track is ignored.
2. Progress: a longer clip with PROGRESS=1 prints "position / duration"
   lines while it runs and a last one at the end.
3. Errors: a file that can't be read, a bad PROGRESS value.
"""

import os
import re

from common import (PIPELINES, centre_errors, check, discover, done, fail, median, read_log,
                    render, run, show, workdir, env)

TRANSCODE = os.path.join(PIPELINES, "transcode.sh")


def main():
    work = workdir("transcode")

    # 1. WebM with audio -> H.264 MP4
    mp4 = os.path.join(work, "clip.mp4")
    truth, roi = render(mp4, 60, hull=True)
    webm = os.path.join(work, "clip.webm")
    p = run(["gst-launch-1.0", "-q", "filesrc", "location=" + mp4, "!", "decodebin", "!",
             "videoconvert", "!", "vp8enc", "deadline=1", "target-bitrate=2000000", "!",
             "queue", "!", "webmmux", "name=m", "!", "filesink", "location=" + webm,
             "audiotestsrc", "num-buffers=100", "!", "audioconvert", "!", "vorbisenc", "!",
             "queue", "!", "m."], timeout=60)
    if p.returncode != 0:
        show(p)
        fail("could not make the WebM input")
    codec, frames, w, h, audio = discover(webm)
    check("VP8" in codec and frames == 60 and audio == 1,
          "input: %s, %d frames, %d audio track" % (codec, frames, audio))

    out = os.path.join(work, "annotated.mp4")
    log = os.path.join(work, "poses.jsonl")
    p = run(["bash", TRANSCODE, webm, out, log, "algorithm=histogramming",
             "roi=<%d,%d,%d,%d>" % tuple(roi)], timeout=90, env=env(PROGRESS="0"))
    if p.returncode != 0:
        show(p)
    check(p.returncode == 0, "WebM -> MP4: exit 0")
    check("progress (" not in p.out, "PROGRESS=0: no progress lines")
    codec, frames, w, h, audio = discover(out)
    check("H.264" in codec and frames == 60 and (w, h) == (640, 360) and audio == 0,
          "output: %s, %d frames, %dx%d, video only" % (codec, frames, w, h))
    poses = read_log(log)
    errors = centre_errors(poses, truth)
    check(len(poses) == 60 and len(errors) == 60 and median(errors) < 1.5,
          "pose log: 60 lines, all tracking, median error %.2f px" % median(errors))

    # 2. progress on a longer clip
    long_clip = os.path.join(work, "long.mp4")
    render(long_clip, 450, seed=3)  # 15 s of video
    p = run(["bash", TRANSCODE, long_clip, os.path.join(work, "long-annotated.mp4"), "-"],
            timeout=120, env=env(PROGRESS="1"))
    if p.returncode != 0:
        show(p)
    check(p.returncode == 0, "long clip: exit 0 in %.1f s" % p.elapsed)
    lines = re.findall(r"^progress \((\d\d:\d\d:\d\d)\): (\d+) / (\d+) seconds \(\s*([\d.]+) %\)$",
                       p.out, re.M)
    check(len(lines) >= 1 and all(int(d) == 15 for _, _, d, _ in lines),
          "progress lines give position / duration (15 s): %d lines" % len(lines))
    if p.elapsed >= 2.5:
        check(len(lines) >= 2, "progress is printed while running (%d lines in %.1f s)"
              % (len(lines), p.elapsed))
    positions = [int(pos) for _, pos, _, _ in lines]
    check(positions == sorted(positions) and positions[-1] >= 14,
          "progress advances to the end: %s" % positions)

    # 3. errors
    p = run(["bash", TRANSCODE, os.path.join(work, "missing.mp4"), os.path.join(work, "x.mp4")],
            timeout=30)
    check(p.returncode == 1 and "cannot read" in p.out, "a missing input: exit 1, 'cannot read'")
    p = run(["bash", TRANSCODE, mp4, os.path.join(work, "x.mp4")], timeout=30,
            env=env(PROGRESS="soon"))
    check(p.returncode == 2 and "PROGRESS" in p.out, "PROGRESS=soon is refused")
    p = run(["bash", TRANSCODE, "--help"], timeout=30)
    check(p.returncode == 2 and "Usage" not in p.out and "transcode.sh IN OUT.mp4" in p.out,
          "--help prints the usage")
    done()


if __name__ == "__main__":
    main()
