#!/usr/bin/python3
"""rtsp-serve.py: serves a video file as a live H.264 RTSP stream, like a
drone's camera link (the paper's trial 4: 640 pixels wide, 30 fps, about
2 Mbit/s), for trying and testing RTSP clients such as pipelines/rtsp-view.sh.

  pipelines/rtsp-serve.py FILE [--address 127.0.0.1] [--port 8554]
                          [--mount /usv] [--width 640] [--fps 30]
                          [--bitrate 2000]

  FILE        any video file GStreamer can decode (e.g. the sample clip from
              usvpose-sample, or a benchmark clip); a file that can't be
              read or holds no video is refused before serving (exit 2,
              "cannot read", "not a video file", "no video stream")
  --address   address to listen on (default 127.0.0.1: this machine only)
  --port      TCP port for RTSP; 0 picks a free one (default 8554)
  --mount     path of the stream in the URL (default /usv)
  --width     width of the served picture; the height follows the aspect
              ratio (default 640: 640x360 from a 16:9 source)
  --fps       frame rate (default 30)
  --bitrate   H.264 bit rate in kbit/s (default 2000)

Once it listens it prints the stream's URL on a line of its own on stdout,
e.g. rtsp://127.0.0.1:8554/usv, then serves until killed (Ctrl-C,
SIGTERM). Each client gets the file from its start, in real time
(x264enc tune=zerolatency, one key frame a second, rtph264pay); at the end
of the file the client gets end-of-stream.

The media pipeline (gst-rtsp-server's RTSPMediaFactory):

  filesrc ! decodebin ! videoconvert ! videoscale ! videorate
    ! video/x-raw,format=I420,width=W,pixel-aspect-ratio=1/1,framerate=F/1
    ! x264enc ! video/x-h264,profile=main ! rtph264pay name=pay0

Needs Debian's python3-gi, gir1.2-gst-rtsp-server-1.0 and the GStreamer
plugins of pipelines/setup.sh. Runs with Debian's /usr/bin/python3, where
python3-gi is installed.
"""

import argparse
import os
import signal
import sys

import gi

gi.require_version("Gst", "1.0")
gi.require_version("GstRtspServer", "1.0")
from gi.repository import GLib, Gst, GstRtspServer  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import videocheck  # noqa: E402


def parse_args(argv):
    doc = __doc__.split("\n\n")
    p = argparse.ArgumentParser(
        prog="rtsp-serve.py", description=doc[0],
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("file", help="video file to serve")
    p.add_argument("--address", default="127.0.0.1")
    p.add_argument("--port", type=int, default=8554)
    p.add_argument("--mount", default="/usv")
    p.add_argument("--width", type=int, default=640)
    p.add_argument("--fps", type=int, default=30)
    p.add_argument("--bitrate", type=int, default=2000, help="kbit/s")
    a = p.parse_args(argv)
    # Checked before serving: a client would only get "503 Service
    # Unavailable" for a file without video.
    why = videocheck.problem(a.file)
    if why:
        p.error(why)
    if not 0 <= a.port <= 65535:
        p.error("--port must be 0..65535")
    if a.width < 16 or a.width % 2:
        p.error("--width must be even and >= 16")
    if not 1 <= a.fps <= 240:
        p.error("--fps must be 1..240")
    if not 50 <= a.bitrate <= 100000:
        p.error("--bitrate must be 50..100000 kbit/s")
    if not a.mount.startswith("/"):
        a.mount = "/" + a.mount
    return a


def launch_line(a):
    return (
        "( filesrc name=src ! decodebin ! videoconvert ! videoscale ! videorate"
        " ! video/x-raw,format=I420,width=%d,pixel-aspect-ratio=1/1,framerate=%d/1"
        " ! x264enc tune=zerolatency speed-preset=superfast bitrate=%d"
        " key-int-max=%d ! video/x-h264,profile=main"
        " ! rtph264pay name=pay0 pt=96 config-interval=-1 )"
        % (a.width, a.fps, a.bitrate, a.fps))


def main(argv):
    a = parse_args(argv)
    Gst.init(None)
    for name in ("x264enc", "rtph264pay", "decodebin", "videoscale", "videorate"):
        if not Gst.ElementFactory.find(name):
            sys.exit("rtsp-serve.py: GStreamer element %s is missing "
                     "(run pipelines/setup.sh)" % name)

    server = GstRtspServer.RTSPServer()
    server.set_address(a.address)
    server.set_service(str(a.port))

    factory = GstRtspServer.RTSPMediaFactory()
    factory.set_launch(launch_line(a))
    factory.set_shared(False)  # each client gets the file from its start
    path = os.path.abspath(a.file)

    def on_media_configure(_factory, media):
        media.get_element().get_by_name("src").set_property("location", path)

    factory.connect("media-configure", on_media_configure)
    server.get_mount_points().add_factory(a.mount, factory)

    loop = GLib.MainLoop()
    try:
        source_id = server.attach(None)
    except GLib.Error as e:
        sys.exit("rtsp-serve.py: cannot listen on %s:%d: %s" % (a.address, a.port, e.message))
    if source_id == 0:
        sys.exit("rtsp-serve.py: cannot listen on %s:%d" % (a.address, a.port))

    host = "[%s]" % a.address if ":" in a.address else a.address
    print("rtsp://%s:%d%s" % (host, server.get_bound_port(), a.mount), flush=True)
    print("rtsp-serve.py: serving %s (%d px wide, %d fps, %d kbit/s H.264); Ctrl-C stops"
          % (a.file, a.width, a.fps, a.bitrate), file=sys.stderr, flush=True)

    for sig in (signal.SIGINT, signal.SIGTERM):
        GLib.unix_signal_add(GLib.PRIORITY_DEFAULT, sig, lambda *_: (loop.quit(), False)[1])
    loop.run()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
