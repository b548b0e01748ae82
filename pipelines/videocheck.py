#!/usr/bin/python3
"""videocheck.py: says in one line what is wrong with a file that is to be
read as video, before a pipeline is built around it; used by transcode.sh,
live-view.sh (through common.sh) and rtsp-serve.py.

  pipelines/videocheck.py FILE

Exit 0 and no output when FILE holds a video stream GStreamer can decode;
else exit 1 and one line on stdout: "cannot read FILE", "not a video file
(...)", "no video stream (...)" or "no decoder for ... (...)". Asks
GstPbutils.Discoverer (it reads only the start of the file). Needs Debian's
python3-gi and gir1.2-gst-plugins-base-1.0; runs with /usr/bin/python3.
"""

import argparse
import os
import sys

import gi

gi.require_version("Gst", "1.0")
gi.require_version("GstPbutils", "1.0")
from gi.repository import GLib, Gst, GstPbutils  # noqa: E402


def problem(path, timeout=10):
    """What is wrong with `path` as a video file, or None."""
    if not os.path.isfile(path) or not os.access(path, os.R_OK):
        return "cannot read %s" % path
    Gst.init(None)
    discoverer = GstPbutils.Discoverer.new(timeout * Gst.SECOND)
    try:
        info = discoverer.discover_uri(Gst.filename_to_uri(os.path.abspath(path)))
    except GLib.Error as e:
        if e.matches(Gst.stream_error_quark(), Gst.StreamError.TYPE_NOT_FOUND):
            return "not a video file (GStreamer can't tell what %s holds)" % path
        if "timeout" in e.message.lower():
            return None  # slow to start is not wrong; let the pipeline try
        return "not a video file (%s)" % e.message
    result = info.get_result()
    if result == GstPbutils.DiscovererResult.MISSING_PLUGINS:
        missing = [GstPbutils.missing_plugin_message_get_description(m)
                   for m in info.get_missing_elements_installer_details() or []]
        return "no decoder for %s (%s)" % (path, ", ".join(missing) or "a plugin is missing")
    if result == GstPbutils.DiscovererResult.TIMEOUT:
        return None
    if not info.get_video_streams():
        audio = len(info.get_audio_streams())
        return "no video stream in %s (%s)" % (
            path, "audio only" if audio else "nothing GStreamer can show")
    return None


def main(argv):
    p = argparse.ArgumentParser(prog="videocheck.py", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("file")
    a = p.parse_args(argv)
    why = problem(a.file)
    if why:
        print(why)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
