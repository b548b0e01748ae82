"""Every script in pipelines/ documents itself: --help (or no argument)
prints the comment block at its top, which names the script and its
arguments; bad arguments are refused with a message."""

import os

from common import PIPELINES, PYTHON, check, done, env, run, workdir

SHELL = ("transcode.sh", "live-view.sh", "rtsp-view.sh", "multi-stream.sh", "pose-udp.sh")
PYTHON_SCRIPTS = ("rtsp-serve.py", "pose-udp.py", "screenshots.py", "videocheck.py",
                  "apps/usvpose-poses.py")


def main():
    work = workdir("scripts")
    for name in SHELL:
        p = run(["bash", os.path.join(PIPELINES, name), "--help"], timeout=30)
        check(p.returncode == 2 and "pipelines/%s" % name in p.out and "Environment" in p.out,
              "%s --help: usage and environment" % name)
        p = run(["bash", os.path.join(PIPELINES, name)], timeout=30)
        check(p.returncode == 2 and "pipelines/%s" % name in p.out, "%s without arguments: usage" % name)
    for name in PYTHON_SCRIPTS:
        p = run([PYTHON, os.path.join(PIPELINES, name), "--help"], timeout=30)
        check(p.returncode == 0 and "usage:" in p.out, "%s --help" % name)
    p = run([PYTHON, os.path.join(PIPELINES, "rtsp-serve.py"), os.path.join(work, "missing.mp4")],
            timeout=30)
    check(p.returncode == 2 and "cannot read" in p.out, "rtsp-serve.py: a missing file is refused")
    p = run(["bash", os.path.join(PIPELINES, "rtsp-view.sh"), "http://example.invalid/x"], timeout=30)
    check(p.returncode == 2 and "expected an rtsp:// URL" in p.out, "rtsp-view.sh: not an rtsp:// URL")
    # rtsp-view.sh on how a stream ended, from gst-launch-1.0's own lines
    # (LAUNCH stands in for it): rtspsrc's "Could not write to resource"
    # after end-of-stream is the server having ended the session before the
    # client's teardown (a note, exit 0); before it, an error (exit 1).
    late = ['Got EOS from element "pipeline0".', "Execution ended after 0:00:04.979619083",
            "Setting pipeline to NULL ...",
            "ERROR: from element /GstPipeline:pipeline0/GstRTSPSrc:rtspsrc0: "
            "Could not write to resource.", "Additional debug info:",
            "../gst/rtsp/gstrtspsrc.c(6766): gst_rtspsrc_try_send (): "
            "/GstPipeline:pipeline0/GstRTSPSrc:rtspsrc0:",
            "Could not send message. (Received end-of-file)"]
    for name, lines, rc, says in (
            ("after-eos", late, 0, "note: the server had already ended the session"),
            ("before-eos", late[3:], 1,
             "error: the pipeline stopped: rtspsrc0: Could not write to resource")):
        runner = os.path.join(work, name + ".sh")
        with open(runner, "w") as f:
            f.write("#!/bin/bash\n" + "".join("echo '%s'\n" % l for l in lines) + "exit 1\n")
        os.chmod(runner, 0o755)
        p = run(["bash", os.path.join(PIPELINES, "rtsp-view.sh"), "rtsp://127.0.0.1:9/usv"],
                timeout=30, env=env(LAUNCH=runner, SINK="fakesink"))
        check(p.returncode == rc and says in p.out,
              "rtsp-view.sh, write error %s: exit %d, '%s' (exit %d)" % (name, rc, says, p.returncode))
    for name in ("common.sh", "demo.sh", "setup.sh"):
        check(os.path.isfile(os.path.join(PIPELINES, name)), "%s is there" % name)
    done()


if __name__ == "__main__":
    main()
