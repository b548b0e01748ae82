"""RTSP end to end: pipelines/rtsp-serve.py serves a 640x360 sample clip as
H.264 over RTSP on 127.0.0.1 (a free port), pipelines/rtsp-view.sh receives
it (rtspsrc ! decodebin ! usvpose ! fakesink) and writes the pose log.

1. A whole stream: the client ends with end-of-stream (exit 0), one log
   line per frame received (all but at most the last two sent), the poses
   on the boat.
2. The server is killed mid-stream (UDP, rtspsrc's default): the client
   stops within seconds, exit 1, with rtspsrc's "The server closed the
   connection" and the script's own one-line error; the log holds one
   complete line per frame that reached the sink, and nothing partial.
3. The same over TCP (RTSP_OPTS=protocols=tcp), where rtspsrc itself only
   warns and sends end-of-stream: the script still reports an error (and a
   whole stream over TCP still ends with exit 0).
"""

import os
import re
import signal

from common import (PIPELINES, PYTHON, Process, centre_errors, check, count_lines, done, env,
                    fail, median, read_log, render, wait_for, workdir)

FRAMES = 150  # 5 s at 30 fps


def start_server(work, clip, name):
    server = Process([PYTHON, os.path.join(PIPELINES, "rtsp-serve.py"), clip, "--port", "0"],
                     os.path.join(work, name + ".out"))
    url = wait_for(lambda: next((line for line in server.output().splitlines()
                                 if line.startswith("rtsp://")), None)
                   or (server.p.poll() is not None and fail("server died:\n" + server.output())),
                   30, "the RTSP server's URL")
    check(re.fullmatch(r"rtsp://127\.0\.0\.1:\d+/usv", url) is not None,
          "server listens on 127.0.0.1, free port: %s" % url)
    return server, url


def client(work, url, name, extra_env=None):
    log = os.path.join(work, name + ".jsonl")
    # sync=false: no QoS, so a busy machine can't make the decoder skip
    # frames; a generous jitter buffer for the same reason.
    env_extra = {"SINK": "fakesink silent=false sync=false", "LAUNCH": "gst-launch-1.0 -e -v",
                 "RTSP_LATENCY": "1000"}
    env_extra.update(extra_env or {})
    c = Process(["timeout", "60", "bash", os.path.join(PIPELINES, "rtsp-view.sh"), url,
                 "pose-log=" + log], os.path.join(work, name + ".out"), env=env(**env_extra))
    return c, log


def frames_at_sink(output):
    return sum(1 for line in output.splitlines() if "last-message = chain" in line)


def main():
    work = workdir("rtsp")
    clip = os.path.join(work, "clip.mp4")
    truth, _ = render(clip, FRAMES, hull=True)

    # 1. the whole stream
    server, url = start_server(work, clip, "server1")
    try:
        c, log = client(work, url, "whole")
        rc = c.wait(45)
        out = c.output()
        if rc is None:
            c.stop()
            fail("the client did not finish a 5 s stream in 45 s:\n" + out[-3000:])
        check(rc == 0, "whole stream: client exits 0 at end-of-stream (rc %s)" % rc)
        poses = read_log(log)
        # The very last frame may not make it: the server ends the session
        # as soon as its pipeline reaches end-of-stream.
        check(FRAMES - 2 <= len(poses) <= FRAMES,
              "whole stream: %d log lines for %d frames sent" % (len(poses), FRAMES))
        check(frames_at_sink(out) == len(poses), "whole stream: one line per frame at the sink")
        tracking = [p for p in poses if p["state"] == "tracking"]
        check(len(tracking) == len(poses), "whole stream: tracking in every frame (%d)" % len(tracking))
        errors = centre_errors(poses, truth)
        check(median(errors) < 1.5 and max(errors) < 4.0,
              "whole stream: poses on the boat (median %.2f px, max %.2f px)"
              % (median(errors), max(errors)))
        check(re.search(r"video/x-h264, .*profile=\(string\)main, .*width=\(int\)640, "
                        r"height=\(int\)360, framerate=\(fraction\)30/1", out) is not None,
              "whole stream: H.264 main profile, 640x360, 30 fps over RTP")
        pts = [p["pts"] for p in poses]
        check(all(b > a for a, b in zip(pts, pts[1:])), "whole stream: timestamps increase")
        c.stop()

        # 2. server killed mid-stream (UDP)
        c, log = client(work, url, "killed-udp")
        wait_for(lambda: count_lines(log) >= 45, 30, "45 frames over RTSP")
        server.kill(signal.SIGKILL)
        rc = c.wait(20)
        out = c.output()
        c.stop()
    finally:
        server.stop()
    check(rc is not None, "server killed (UDP): the client stops within 20 s")
    check(rc == 1, "server killed (UDP): exit 1 (rc %s)" % rc)
    check("The server closed the connection" in out, "server killed (UDP): rtspsrc says so")
    check("rtsp-view.sh: error: the RTSP server closed the connection; the stream stopped."
          in out, "server killed (UDP): the script's error line")
    poses = read_log(log)
    at_sink = frames_at_sink(out)
    check(45 <= len(poses) < FRAMES, "server killed (UDP): %d complete lines" % len(poses))
    check(at_sink <= len(poses) <= at_sink + 1,
          "server killed (UDP): one line per frame received (%d lines, %d at the sink)"
          % (len(poses), at_sink))
    check("has %d complete lines" % len(poses) in out, "server killed (UDP): the line count is reported")

    # 3. server killed mid-stream (TCP)
    server, url = start_server(work, clip, "server2")
    try:
        # A whole stream over TCP ends cleanly: no false alarm at the end.
        c, log = client(work, url, "whole-tcp", {"RTSP_OPTS": "protocols=tcp"})
        rc = c.wait(45)
        out = c.output()
        c.stop()
        check(rc == 0 and "error" not in out.split("Setting pipeline to NULL")[-1]
              and FRAMES - 2 <= len(read_log(log)) <= FRAMES,
              "whole stream over TCP: exit 0, %d lines" % len(read_log(log)))
        c, log = client(work, url, "killed-tcp", {"RTSP_OPTS": "protocols=tcp"})
        wait_for(lambda: count_lines(log) >= 30, 30, "30 frames over RTSP/TCP")
        server.kill(signal.SIGKILL)
        rc = c.wait(20)
        out = c.output()
        c.stop()
    finally:
        server.stop()
    check("protocols=tcp" in out, "server killed (TCP): rtspsrc ran with protocols=tcp")
    check(rc == 1, "server killed (TCP): exit 1 although rtspsrc sent EOS (rc %s)" % rc)
    check("rtsp-view.sh: error: the RTSP server closed the connection" in out,
          "server killed (TCP): the script's error line")
    poses = read_log(log)
    at_sink = frames_at_sink(out)
    check(30 <= len(poses) < FRAMES and at_sink <= len(poses) <= at_sink + 1,
          "server killed (TCP): %d complete lines, %d frames at the sink" % (len(poses), at_sink))
    done()


if __name__ == "__main__":
    main()
