// Helpers of the reliability matrix, on top of the element tests' own
// (tests/check/check_common.h): buffers of any format with padded strides,
// the sanity invariants every pose must satisfy, exact bus-message checks and
// a reader for the pose log.
#pragma once

#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <functional>
#include <optional>

#include "check_common.h"

#include <glib/gstdio.h>

namespace rel {

using namespace check;

inline const char *const kAllFormats[] = {"I420", "NV12", "BGR",  "RGB",  "BGRx",
                                          "RGBx", "xBGR", "xRGB", "BGRA", "RGBA"};

inline GstVideoInfo video_info(const std::string &caps) {
  GstCaps *c = gst_caps_from_string(caps.c_str());
  fail_unless(c != nullptr, "bad caps %s", caps.c_str());
  GstVideoInfo info;
  fail_unless(gst_video_info_from_caps(&info, c), "no video info from %s", caps.c_str());
  gst_caps_unref(c);
  return info;
}

// A buffer of `caps` (default strides) filled with `fill(plane, row, bytes)`.
inline GstBuffer *raw_buffer(const std::string &caps,
                             const std::function<void(int, int, guint8 *, int)> &fill,
                             GstClockTime pts = GST_CLOCK_TIME_NONE) {
  GstVideoInfo info = video_info(caps);
  GstBuffer *buf = gst_buffer_new_allocate(nullptr, info.size, nullptr);
  GstVideoFrame f;
  fail_unless(gst_video_frame_map(&f, &info, buf, GST_MAP_WRITE));
  for (guint p = 0; p < GST_VIDEO_FRAME_N_PLANES(&f); ++p) {
    // For every accepted format plane p holds component p first (NV12's
    // plane 1 interleaves U and V: its pixel stride is 2).
    const int comp_h = GST_VIDEO_FRAME_COMP_HEIGHT(&f, p);
    const int row_bytes = GST_VIDEO_FRAME_COMP_WIDTH(&f, p) * GST_VIDEO_FRAME_COMP_PSTRIDE(&f, p);
    for (int y = 0; y < comp_h; ++y)
      fill(int(p), y,
           static_cast<guint8 *>(GST_VIDEO_FRAME_PLANE_DATA(&f, p)) +
               size_t(y) * size_t(GST_VIDEO_FRAME_PLANE_STRIDE(&f, p)),
           row_bytes);
  }
  gst_video_frame_unmap(&f);
  GST_BUFFER_PTS(buf) = pts;
  return buf;
}

// Deterministic noise in every byte of every plane.
inline GstBuffer *noise_buffer(const std::string &caps, guint32 seed) {
  GRand *r = g_rand_new_with_seed(seed);
  GstBuffer *b = raw_buffer(caps, [&](int, int, guint8 *row, int n) {
    for (int i = 0; i < n; ++i) row[i] = guint8(g_rand_int(r));
  });
  g_rand_free(r);
  return b;
}

constexpr guint8 kSentinel = 0xA5;

// A copy of `in` (laid out by `caps` with default strides) in a new buffer
// whose every plane row is followed by `pad` bytes of kSentinel and whose
// planes start `gap` sentinel bytes apart, described by a GstVideoMeta.
inline GstBuffer *padded_copy(GstBuffer *in, const std::string &caps, int pad, int gap) {
  GstVideoInfo info = video_info(caps);
  GstVideoFrame src;
  fail_unless(gst_video_frame_map(&src, &info, in, GST_MAP_READ));
  const guint n = GST_VIDEO_FRAME_N_PLANES(&src);
  gsize offset[GST_VIDEO_MAX_PLANES] = {0};
  gint stride[GST_VIDEO_MAX_PLANES] = {0};
  int rows[GST_VIDEO_MAX_PLANES] = {0}, bytes[GST_VIDEO_MAX_PLANES] = {0};
  gsize size = gsize(gap);
  for (guint p = 0; p < n; ++p) {
    rows[p] = GST_VIDEO_FRAME_COMP_HEIGHT(&src, p);
    bytes[p] = GST_VIDEO_FRAME_COMP_WIDTH(&src, p) * GST_VIDEO_FRAME_COMP_PSTRIDE(&src, p);
    stride[p] = bytes[p] + pad;
    offset[p] = size;
    size += gsize(stride[p]) * gsize(rows[p]) + gsize(gap);
  }
  GstBuffer *out = gst_buffer_new_allocate(nullptr, size, nullptr);
  GstMapInfo map;
  fail_unless(gst_buffer_map(out, &map, GST_MAP_WRITE));
  memset(map.data, kSentinel, map.size);
  for (guint p = 0; p < n; ++p)
    for (int y = 0; y < rows[p]; ++y)
      memcpy(map.data + offset[p] + size_t(y) * size_t(stride[p]),
             static_cast<const guint8 *>(GST_VIDEO_FRAME_PLANE_DATA(&src, p)) +
                 size_t(y) * size_t(GST_VIDEO_FRAME_PLANE_STRIDE(&src, p)),
             size_t(bytes[p]));
  gst_buffer_unmap(out, &map);
  gst_video_frame_unmap(&src);
  gst_buffer_add_video_meta_full(out, GST_VIDEO_FRAME_FLAG_NONE, GST_VIDEO_INFO_FORMAT(&info),
                                 GST_VIDEO_INFO_WIDTH(&info), GST_VIDEO_INFO_HEIGHT(&info), n,
                                 offset, stride);
  GST_BUFFER_PTS(out) = GST_BUFFER_PTS(in);
  GST_BUFFER_DURATION(out) = GST_BUFFER_DURATION(in);
  return out;
}

// Counts the bytes of a padded_copy() buffer outside the picture that are no
// longer kSentinel (the element wrote into padding).
inline size_t padding_damage(GstBuffer *buf) {
  GstVideoMeta *vm = gst_buffer_get_video_meta(buf);
  fail_unless(vm != nullptr);
  GstVideoInfo info;
  gst_video_info_set_format(&info, vm->format, vm->width, vm->height);
  GstMapInfo map;
  fail_unless(gst_buffer_map(buf, &map, GST_MAP_READ));
  std::vector<bool> picture(map.size, false);
  for (guint p = 0; p < vm->n_planes; ++p) {
    const int rows = GST_VIDEO_INFO_COMP_HEIGHT(&info, p);
    const int bytes = GST_VIDEO_INFO_COMP_WIDTH(&info, p) * GST_VIDEO_INFO_COMP_PSTRIDE(&info, p);
    for (int y = 0; y < rows; ++y)
      for (int i = 0; i < bytes; ++i) picture[vm->offset[p] + size_t(y) * vm->stride[p] + i] = true;
  }
  size_t damaged = 0;
  for (size_t i = 0; i < map.size; ++i) damaged += !picture[i] && map.data[i] != kSentinel;
  gst_buffer_unmap(buf, &map);
  return damaged;
}

// The invariants of every pose, whatever the input: a valid state, finite
// numbers, theta in (-pi/2, pi/2], confidence in [0, 1], the centroid inside
// the frame (half a pixel of morphology shift allowed), nothing but zeros
// outside tracking, and a ROI meta exactly when tracking, its box inside
// the frame.
inline void check_sane(GstBuffer *out, int width, int height, const char *what) {
  const GstUsvPoseMeta m = pose_of(out);
  fail_unless(m.state <= GST_USV_POSE_STATE_LOST, "%s: state %d", what, int(m.state));
  const double v[] = {m.x, m.y, m.theta, m.width, m.height, m.confidence, m.heading};
  for (double d : v) fail_unless(std::isfinite(d), "%s: a non-finite pose field", what);
  fail_unless(m.confidence >= 0.0 && m.confidence <= 1.0, "%s: confidence %f", what, m.confidence);
  if (m.state == GST_USV_POSE_STATE_TRACKING) {
    fail_unless(m.x >= -1.0 && m.x <= width && m.y >= -1.0 && m.y <= height,
                "%s: centre (%f, %f) outside %dx%d", what, m.x, m.y, width, height);
    fail_unless(m.theta > -M_PI / 2 - 1e-9 && m.theta <= M_PI / 2 + 1e-9, "%s: theta %f", what,
                m.theta);
    fail_unless(m.width >= 0 && m.height >= 0, "%s: size %fx%f", what, m.width, m.height);
  } else {
    fail_unless(m.x == 0 && m.y == 0 && m.theta == 0 && m.width == 0 && m.height == 0 &&
                    m.confidence == 0,
                "%s: pose fields set while %s", what, state_name(m.state));
  }
  fail_if(m.has_heading, "%s: heading is never known in this release", what);
  if (m.state != GST_USV_POSE_STATE_TRACKING) {
    fail_unless(count_usv_rois(out) == 0, "%s: a ROI meta while %s", what, state_name(m.state));
    return;
  }
  const GstVideoRegionOfInterestMeta *roi = usv_roi_of(out);
  fail_unless(roi->x + roi->w <= guint(width) && roi->y + roi->h <= guint(height),
              "%s: roi box <%u, %u, %u, %u> outside %dx%d", what, roi->x, roi->y, roi->w, roi->h,
              width, height);
}

/* ---- bus messages ---- */

struct Message {
  GstMessageType type = GST_MESSAGE_UNKNOWN;
  GstObject *src = nullptr;  // not owned; valid while the element lives
  GQuark domain = 0;
  int code = 0;
  std::string text, debug;
};

inline Message parse_message(GstMessage *msg) {
  Message m;
  m.type = GST_MESSAGE_TYPE(msg);
  m.src = GST_MESSAGE_SRC(msg);
  GError *err = nullptr;
  gchar *dbg = nullptr;
  if (m.type == GST_MESSAGE_ERROR)
    gst_message_parse_error(msg, &err, &dbg);
  else if (m.type == GST_MESSAGE_WARNING)
    gst_message_parse_warning(msg, &err, &dbg);
  else
    return m;
  m.domain = err->domain;
  m.code = err->code;
  m.text = err->message;
  m.debug = dbg ? dbg : "";
  g_print("  %s from %s: %s (%s)\n", m.type == GST_MESSAGE_ERROR ? "error" : "warning",
          m.src ? GST_OBJECT_NAME(m.src) : "?", m.text.c_str(), m.debug.c_str());
  g_error_free(err);
  g_free(dbg);
  return m;
}

// Pops every error and warning from the bus, oldest first.
inline std::vector<Message> errors_and_warnings(GstBus *bus) {
  std::vector<Message> out;
  for (GstMessage *msg : pop_all(bus, GstMessageType(GST_MESSAGE_ERROR | GST_MESSAGE_WARNING))) {
    out.push_back(parse_message(msg));
    gst_message_unref(msg);
  }
  return out;
}

// Asserts `m` is `type` from `src` with the error `domain`/`code` and a
// message containing `text`.
inline void expect_message(const Message &m, GstMessageType type, GstObject *src, GQuark domain,
                           int code, const std::string &text) {
  fail_unless(m.type == type, "message type %s, expected %s", gst_message_type_get_name(m.type),
              gst_message_type_get_name(type));
  fail_unless(m.src == src, "message from %s", m.src ? GST_OBJECT_NAME(m.src) : "?");
  fail_unless(m.domain == domain && m.code == code, "message %s/%d, expected %s/%d",
              g_quark_to_string(m.domain), m.code, g_quark_to_string(domain), code);
  fail_unless(m.text.find(text) != std::string::npos, "message '%s' lacks '%s'", m.text.c_str(),
              text.c_str());
}

/* ---- the pose log ---- */

struct LogLine {
  guint64 frame = 0;
  std::optional<guint64> pts;
  std::string state;
  bool has_x = false;
};

inline std::vector<std::string> read_lines(const std::string &path) {
  std::ifstream f(path);
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(f, line)) lines.push_back(line);
  return lines;
}

inline std::string read_file(const std::string &path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// The leading fields of one log line; fails on anything malformed.
inline LogLine parse_line(const std::string &line) {
  LogLine l;
  const char *s = line.c_str();
  fail_unless(g_str_has_prefix(s, "{\"frame\":"), "bad log line: %s", s);
  fail_unless(g_str_has_suffix(s, "}"), "unterminated log line: %s", s);
  char *end = nullptr;
  l.frame = g_ascii_strtoull(s + 9, &end, 10);
  fail_unless(end && g_str_has_prefix(end, ",\"pts\":"), "bad frame in %s", s);
  end += 7;
  if (g_str_has_prefix(end, "null")) {
    end += 4;
  } else {
    l.pts = g_ascii_strtoull(end, &end, 10);
  }
  fail_unless(g_str_has_prefix(end, ",\"state\":\""), "bad pts in %s", s);
  end += 10;
  const char *q = strchr(end, '"');
  fail_unless(q != nullptr, "bad state in %s", s);
  l.state.assign(end, size_t(q - end));
  l.has_x = strstr(q, "\"x\":null") == nullptr;
  fail_unless(l.has_x == (l.state == "tracking"), "x present %d while %s", l.has_x,
              l.state.c_str());
  return l;
}

inline std::vector<LogLine> read_log(const std::string &path) {
  std::vector<LogLine> out;
  for (const std::string &l : read_lines(path)) out.push_back(parse_line(l));
  return out;
}

// A fresh scratch directory, removed with everything in it by the destructor.
struct TempDir {
  std::string path;
  TempDir() {
    gchar *d = g_dir_make_tmp("usvpose-rel-XXXXXX", nullptr);
    fail_unless(d != nullptr);
    path = d;
    g_free(d);
  }
  ~TempDir() {
    const std::string cmd = "rm -rf '" + path + "'";
    if (system(cmd.c_str()) != 0) g_printerr("could not remove %s\n", path.c_str());
  }
  std::string file(const char *name) const { return path + "/" + name; }
};

// Open file descriptors of this process (to catch leaked log files).
inline int open_fds() {
  int n = 0;
  GDir *d = g_dir_open("/proc/self/fd", 0, nullptr);
  fail_unless(d != nullptr);
  while (g_dir_read_name(d)) ++n;
  g_dir_close(d);
  return n;
}

// A playing harness around usvpose, BGR frames of `size`, writing the pose
// log `log` and posting to `bus` (none when null); `setup` may set more.
template <typename Setup>
GstHarness *logging_harness(const std::string &log, GstBus *bus, const cv::Size &size,
                            Setup setup) {
  return usvpose_harness(
      [&](GstElement *el) {
        g_object_set(el, "pose-log", log.c_str(), nullptr);
        if (bus) gst_element_set_bus(el, bus);
        setup(el);
      },
      caps_string("BGR", size.width, size.height));
}

inline GstHarness *logging_harness(const std::string &log, GstBus *bus, const cv::Size &size) {
  return logging_harness(log, bus, size, [](GstElement *) {});
}

// Pushes a small boat scene with the given pts; returns the output.
inline GstBuffer *push_scene(GstHarness *h, const cv::Size &size, GstClockTime pts, guint seed,
                             bool boat = true) {
  const synth::Ellipse e = ellipse(size.width * 0.5 + 0.3, size.height * 0.5 + 0.6,
                                   std::max(3.0, size.width / 16.0),
                                   std::max(2.0, size.width / 40.0), 0.3);
  const cv::Mat frame = boat ? synth::scene(size, e, seed) : synth::water(size, seed);
  return push_pull(h, bgr_buffer(frame, pts));
}

// Runs `pipeline` to EOS or an error (at most `timeout`), returning every
// error and warning seen; `eos` tells whether it ended with EOS.
inline std::vector<Message> run_to_end(GstElement *pipeline, bool &eos,
                                       GstClockTime timeout = 60 * GST_SECOND) {
  GstBus *bus = gst_element_get_bus(pipeline);
  std::vector<Message> out;
  eos = false;
  const gint64 deadline = g_get_monotonic_time() + gint64(timeout / 1000);
  while (g_get_monotonic_time() < deadline) {
    GstMessage *msg = gst_bus_timed_pop_filtered(
        bus, 100 * GST_MSECOND,
        GstMessageType(GST_MESSAGE_EOS | GST_MESSAGE_ERROR | GST_MESSAGE_WARNING));
    if (!msg) continue;
    const GstMessageType t = GST_MESSAGE_TYPE(msg);
    if (t == GST_MESSAGE_EOS) eos = true;
    else out.push_back(parse_message(msg));
    gst_message_unref(msg);
    if (t == GST_MESSAGE_EOS || t == GST_MESSAGE_ERROR) break;
  }
  gst_object_unref(bus);
  return out;
}

}  // namespace rel
