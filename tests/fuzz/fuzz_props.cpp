// Fuzz target: the element's property parsing and control surface. The
// input is text, one command per line, run against a usvpose element in a
// GstHarness (registered statically, so the element's code is the
// instrumented one):
//
//   NAME=VALUE        set a property from a string, as gst-launch does
//                     (every property but pose-log, which would write files;
//                     values with a nested array or list are left out, see
//                     set_arg)
//   press X Y         mouse button 1 down in the video window (any doubles:
//   release X Y       nan, inf, 1e300 ...); "release" ends a drag
//   frame             push one frame and pull it (it must carry one pose)
//   caps F W H        new caps: format index F, size W x H (1..64)
//   flush             flush start/stop and a new segment
//   restart           the element to READY and back to PLAYING
//
// At the end one more frame is pushed. Checked: no crash, no sanitizer
// report, no g_critical, every output buffer with exactly one pose meta of
// a valid state, the roi property (when set) with a positive size, and no
// more open file descriptors after an input than after the first one (a
// leaked element or bus keeps its poll descriptors: a 600 s run once ran
// out of them).
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <gst/check/gstharness.h>
#include <gst/gst.h>
#include <gst/video/navigation.h>
#include <gst/video/video.h>
#include <gst/usvpose/usvposemeta.h>

#include "gstusvpose.h"

namespace {

const char *const kFormats[] = {"I420", "NV12", "BGR",  "RGB",  "BGRx",
                                "RGBx", "xBGR", "xRGB", "BGRA", "RGBA"};

void require(bool ok, const char *what) {
  if (!ok) {
    fprintf(stderr, "fuzz_props: invariant broken: %s\n", what);
    abort();
  }
}

// Warnings (out-of-range values, a rejected roi) are expected; criticals are
// bugs.
void log_handler(const gchar *domain, GLogLevelFlags level, const gchar *message, gpointer) {
  if (level & (G_LOG_LEVEL_CRITICAL | G_LOG_LEVEL_ERROR)) {
    fprintf(stderr, "fuzz_props: %s: %s\n", domain ? domain : "", message);
    abort();
  }
}

// Open file descriptors that are not pipes: libFuzzer's sanitizer runtime
// opens pipes to llvm-symbolizer the first time it names a function (for
// its NEW_FUNC lines), at any point in a run; what GStreamer opens for a bus
// (GstPoll) is an eventfd or a socket.
int open_fds() {
  int n = 0;
  if (GDir *d = g_dir_open("/proc/self/fd", 0, nullptr)) {
    while (const gchar *name = g_dir_read_name(d)) {
      gchar *path = g_build_filename("/proc/self/fd", name, nullptr);
      gchar *target = g_file_read_link(path, nullptr);
      n += !(target && g_str_has_prefix(target, "pipe:"));
      g_free(target);
      g_free(path);
    }
    g_dir_close(d);
  }
  return n;
}

struct Stream {
  std::string format = "BGR";
  int width = 32, height = 24;
  std::string caps() const {
    return "video/x-raw,format=" + format + ",width=" + std::to_string(width) +
           ",height=" + std::to_string(height) + ",framerate=30/1";
  }
};

// A frame of the current caps: a red block on blue-green, in BGR terms,
// written into whatever the format is (the bytes only need to be a frame).
GstBuffer *make_frame(const Stream &s, guint n) {
  GstVideoInfo info;
  GstCaps *caps = gst_caps_from_string(s.caps().c_str());
  require(gst_video_info_from_caps(&info, caps), "video info");
  gst_caps_unref(caps);
  GstBuffer *buf = gst_buffer_new_allocate(nullptr, info.size, nullptr);
  GstMapInfo map;
  gst_buffer_map(buf, &map, GST_MAP_WRITE);
  for (gsize i = 0; i < map.size; ++i) map.data[i] = guint8((i * 37 + n * 11) ^ (i >> 3));
  gst_buffer_unmap(buf, &map);
  GST_BUFFER_PTS(buf) = n * (GST_SECOND / 30);
  return buf;
}

void push_frame(GstHarness *h, const Stream &s, guint &n) {
  const GstFlowReturn r = gst_harness_push(h, make_frame(s, n++));
  require(r == GST_FLOW_OK, "a frame flows");
  GstBuffer *out = gst_harness_pull(h);
  require(out != nullptr, "a frame comes out");
  guint metas = 0;
  gpointer state = nullptr;
  GstMeta *meta;
  while ((meta = gst_buffer_iterate_meta_filtered(out, &state, GST_USV_POSE_META_API_TYPE))) {
    const auto *m = reinterpret_cast<const GstUsvPoseMeta *>(meta);
    require(m->state <= GST_USV_POSE_STATE_LOST, "a valid state");
    require(std::isfinite(m->x) && std::isfinite(m->y) && std::isfinite(m->theta),
            "finite pose");
    ++metas;
  }
  require(metas == 1, "one pose per buffer");
  gst_buffer_unref(out);
}

// gst_util_set_object_arg without its leak on a failed parse (GStreamer 1.22).
void set_arg(GObject *obj, const std::string &name, const std::string &value) {
  GParamSpec *pspec = g_object_class_find_property(G_OBJECT_GET_CLASS(obj), name.c_str());
  if (!pspec || !(pspec->flags & G_PARAM_WRITABLE)) return;
  if (name == "pose-log" || name == "name" || name == "parent") return;
  // A nested array or list that does not parse makes GStreamer 1.22's
  // deserializer leak the inner value (its bug, whatever the property); the
  // matrix (test_roi_nested_and_typed_strings) covers nested values.
  if (value.find_first_of("<{", 1) != std::string::npos) return;
  GValue v = G_VALUE_INIT;
  g_value_init(&v, pspec->value_type);
  if (gst_value_deserialize_with_pspec(&v, value.c_str(), pspec))
    g_object_set_property(obj, pspec->name, &v);
  g_value_unset(&v);
}

void check_roi(GstElement *e) {
  GValue v = G_VALUE_INIT;
  g_value_init(&v, GST_TYPE_ARRAY);
  g_object_get_property(G_OBJECT(e), "roi", &v);
  const guint n = gst_value_array_get_size(&v);
  require(n == 0 || n == 4, "roi has 0 or 4 values");
  if (n == 4)
    require(g_value_get_int(gst_value_array_get_value(&v, 2)) > 0 &&
                g_value_get_int(gst_value_array_get_value(&v, 3)) > 0,
            "roi of positive size");
  g_value_unset(&v);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  static bool initialized = [] {
    gst_init(nullptr, nullptr);
    g_log_set_default_handler(log_handler, nullptr);
    for (const char *domain : {"GLib", "GLib-GObject", "GStreamer", "GStreamer-Video"})
      g_log_set_handler(domain, GLogLevelFlags(G_LOG_LEVEL_MASK | G_LOG_FLAG_FATAL), log_handler,
                        nullptr);
    gst_debug_set_default_threshold(GST_LEVEL_NONE);
    require(GST_ELEMENT_REGISTER(usvpose, nullptr), "usvpose registers");
    return true;
  }();
  (void)initialized;

  const std::string text(reinterpret_cast<const char *>(data), size);
  GstElement *e = gst_element_factory_make("usvpose", nullptr);
  require(e != nullptr, "usvpose made");
  gst_object_ref_sink(e);
  GstHarness *h = gst_harness_new_with_element(e, "sink", "src");
  GstBus *bus = gst_bus_new();
  gst_element_set_bus(e, bus);
  Stream stream;
  gst_harness_set_src_caps_str(h, stream.caps().c_str());
  guint n = 0;

  size_t pos = 0, commands = 0;
  while (pos < text.size() && commands < 64) {
    size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    const std::string line = text.substr(pos, end - pos);
    pos = end + 1;
    ++commands;
    const size_t eq = line.find('=');
    double x = 0, y = 0;
    char word[16] = {0};
    int f = 0, w = 0, hh = 0;
    if (eq != std::string::npos && eq > 0) {
      set_arg(G_OBJECT(e), line.substr(0, eq), line.substr(eq + 1));
    } else if (line == "frame") {
      push_frame(h, stream, n);
    } else if (line == "flush") {
      gst_harness_push_event(h, gst_event_new_flush_start());
      gst_harness_push_event(h, gst_event_new_flush_stop(TRUE));
      GstSegment segment;
      gst_segment_init(&segment, GST_FORMAT_TIME);
      gst_harness_push_event(h, gst_event_new_segment(&segment));
    } else if (line == "restart") {
      gst_element_set_state(e, GST_STATE_READY);
      gst_element_set_state(e, GST_STATE_PLAYING);
      gst_harness_set_src_caps_str(h, stream.caps().c_str());
    } else if (sscanf(line.c_str(), "caps %d %d %d", &f, &w, &hh) == 3) {
      stream.format = kFormats[unsigned(f) % 10];
      stream.width = 1 + unsigned(w) % 64;
      stream.height = 1 + unsigned(hh) % 64;
      gst_harness_set_src_caps_str(h, stream.caps().c_str());
    } else if (sscanf(line.c_str(), "%15s", word) == 1 &&
               (!strcmp(word, "press") || !strcmp(word, "release"))) {
      // Parse the numbers leniently, as doubles of any value.
      const char *p = line.c_str() + strlen(word);
      char *stop = nullptr;
      x = g_ascii_strtod(p, &stop);
      y = g_ascii_strtod(stop, nullptr);
      GstEvent *ev = !strcmp(word, "press")
                         ? gst_navigation_event_new_mouse_button_press(1, x, y, GST_NAVIGATION_MODIFIER_NONE)
                         : gst_navigation_event_new_mouse_button_release(1, x, y, GST_NAVIGATION_MODIFIER_NONE);
      gst_harness_push_upstream_event(h, ev);
    }
    check_roi(e);
    gst_bus_set_flushing(bus, TRUE);  // drop the messages
    gst_bus_set_flushing(bus, FALSE);
  }
  push_frame(h, stream, n);
  gst_harness_teardown(h);
  gst_object_unref(e);
  // The messages still queued (state changes...) hold the element, which
  // holds the bus: flushing drops them, else both leak.
  gst_bus_set_flushing(bus, TRUE);
  gst_object_unref(bus);

  static int fds_after_first = -1;
  const int fds = open_fds();
  if (fds_after_first < 0) fds_after_first = fds;
  require(fds <= fds_after_first, "no file descriptor leaked");
  return 0;
}
