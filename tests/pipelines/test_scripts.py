"""Every script in pipelines/ documents itself: --help (or no argument)
prints the comment block at its top, which names the script and its
arguments; bad arguments are refused with a message."""

import os

from common import PIPELINES, PYTHON, check, done, run, workdir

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
    for name in ("common.sh", "demo.sh", "setup.sh"):
        check(os.path.isfile(os.path.join(PIPELINES, name)), "%s is there" % name)
    done()


if __name__ == "__main__":
    main()
