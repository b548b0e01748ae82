// Helpers shared by the usvpose element tests: synthetic frames as buffers,
// harnesses around the element, reading the pose meta and bus messages.
#pragma once

// The C++ and OpenCV headers go first: gstcheck.h defines macros (fail, ...)
// that clash with names in the standard library.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "synth.h"

#include <gst/app/gstappsink.h>
#include <gst/app/gstappsrc.h>
#include <gst/check/gstcheck.h>
#include <gst/check/gstharness.h>
#include <gst/video/gstvideometa.h>
#include <gst/video/video.h>
#include <gst/usvpose/usvposemeta.h>

// A test case left out by GST_CHECKS or GST_CHECKS_IGNORE (the valgrind test
// setup ignores a few) says so on stdout, so that tests/count-tests.py
// reports it as skipped instead of counting it among the program's passes.
// Every tcase_add_test goes through _tcase_add_test, which gstcheck.h maps
// to its own __gst_tcase_add_test; this wraps that.
static inline void usvpose_check_add_test(TCase *tc, TFun tf, const char *fname, int signal,
                                          int allowed_exit_value, int start, int end) {
  if (!_gst_check_list_tests && !_gst_check_run_test_func(fname)) {
    const char *why = "not in GST_CHECKS";
    if (const char *ignore = g_getenv("GST_CHECKS_IGNORE")) {
      gchar **globs = g_strsplit(ignore, ",", -1);
      for (gchar **g = globs; *g; ++g)
        if (g_pattern_match_simple(*g, fname)) why = "GST_CHECKS_IGNORE";
      g_strfreev(globs);
    }
    g_print("usvpose-check: skipped %s (%s)\n", fname, why);
  }
  __gst_tcase_add_test(tc, tf, fname, signal, allowed_exit_value, start, end);
}
#undef _tcase_add_test
#define _tcase_add_test usvpose_check_add_test

namespace check {

namespace synth = usvpose::synth;

constexpr int kWidth = 640, kHeight = 480;
constexpr GstClockTime kFrameDuration = GST_SECOND / 30;

inline std::string caps_string(const char *format, int width, int height) {
  return std::string("video/x-raw,format=") + format + ",width=" + std::to_string(width) +
         ",height=" + std::to_string(height) + ",framerate=30/1,pixel-aspect-ratio=1/1";
}

// Error between two axes (direction-less angles), folded by pi: [0, pi/2].
inline double axis_error(double a, double b) {
  const double d = std::fmod(std::fabs(a - b), M_PI);
  return M_PI / 2 - std::fabs(d - M_PI / 2);
}

inline synth::Ellipse ellipse(double cx, double cy, double a, double b, double angle) {
  synth::Ellipse e;
  e.cx = cx;
  e.cy = cy;
  e.a = a;
  e.b = b;
  e.angle = angle;
  return e;
}

// A new buffer of a packed 3-byte format (BGR, RGB) holding `pixels` with
// GStreamer's default strides.
inline GstBuffer *packed_buffer(const cv::Mat &pixels, GstVideoFormat format,
                                GstClockTime pts = GST_CLOCK_TIME_NONE) {
  fail_unless(pixels.type() == CV_8UC3);
  GstVideoInfo info;
  gst_video_info_set_format(&info, format, guint(pixels.cols), guint(pixels.rows));
  fail_unless(GST_VIDEO_INFO_COMP_PSTRIDE(&info, 0) == 3);
  GstBuffer *buf = gst_buffer_new_allocate(nullptr, info.size, nullptr);
  GstVideoFrame frame;
  fail_unless(gst_video_frame_map(&frame, &info, buf, GST_MAP_WRITE));
  for (int y = 0; y < pixels.rows; ++y)
    memcpy(static_cast<guint8 *>(GST_VIDEO_FRAME_PLANE_DATA(&frame, 0)) +
               size_t(y) * size_t(GST_VIDEO_FRAME_PLANE_STRIDE(&frame, 0)),
           pixels.ptr(y), size_t(pixels.cols) * 3);
  gst_video_frame_unmap(&frame);
  GST_BUFFER_PTS(buf) = pts;
  GST_BUFFER_DURATION(buf) = GST_CLOCK_TIME_IS_VALID(pts) ? kFrameDuration : GST_CLOCK_TIME_NONE;
  return buf;
}

// A new BGR buffer holding `bgr` with GStreamer's default strides.
inline GstBuffer *bgr_buffer(const cv::Mat &bgr, GstClockTime pts = GST_CLOCK_TIME_NONE) {
  return packed_buffer(bgr, GST_VIDEO_FORMAT_BGR, pts);
}

// The picture of a packed BGR buffer of the given size, as a cv::Mat copy.
inline cv::Mat bgr_mat(GstBuffer *buf, int width, int height) {
  GstVideoInfo info;
  gst_video_info_set_format(&info, GST_VIDEO_FORMAT_BGR, guint(width), guint(height));
  GstVideoFrame frame;
  fail_unless(gst_video_frame_map(&frame, &info, buf, GST_MAP_READ));
  cv::Mat out(height, width, CV_8UC3);
  for (int y = 0; y < height; ++y)
    memcpy(out.ptr(y),
           static_cast<const guint8 *>(GST_VIDEO_FRAME_PLANE_DATA(&frame, 0)) +
               size_t(y) * size_t(GST_VIDEO_FRAME_PLANE_STRIDE(&frame, 0)),
           size_t(width) * 3);
  gst_video_frame_unmap(&frame);
  return out;
}

// All bytes of a buffer.
inline std::vector<guint8> bytes_of(GstBuffer *buf) {
  std::vector<guint8> out(gst_buffer_get_size(buf));
  gst_buffer_extract(buf, 0, out.data(), out.size());
  return out;
}

// A copy of the buffer's only GstUsvPoseMeta (fails without exactly one).
inline GstUsvPoseMeta pose_of(GstBuffer *buf) {
  guint n = 0;
  gpointer state = nullptr;
  GstMeta *meta;
  GstUsvPoseMeta out{};
  while ((meta = gst_buffer_iterate_meta_filtered(buf, &state, GST_USV_POSE_META_API_TYPE))) {
    out = *reinterpret_cast<GstUsvPoseMeta *>(meta);
    ++n;
  }
  fail_unless_equals_int(n, 1);
  return out;
}

// How many ROI metas of type "usv" the buffer has.
inline guint count_usv_rois(GstBuffer *buf) {
  guint n = 0;
  gpointer state = nullptr;
  const GQuark usv = g_quark_from_static_string("usv");
  while (GstMeta *meta = gst_buffer_iterate_meta_filtered(buf, &state,
                                                          GST_VIDEO_REGION_OF_INTEREST_META_API_TYPE))
    n += reinterpret_cast<GstVideoRegionOfInterestMeta *>(meta)->roi_type == usv;
  return n;
}

// The buffer's only ROI meta of type "usv" (fails without exactly one).
inline GstVideoRegionOfInterestMeta *usv_roi_of(GstBuffer *buf) {
  guint n = 0;
  gpointer state = nullptr;
  GstMeta *meta;
  GstVideoRegionOfInterestMeta *out = nullptr;
  const GQuark usv = g_quark_from_static_string("usv");
  while ((meta = gst_buffer_iterate_meta_filtered(buf, &state,
                                                  GST_VIDEO_REGION_OF_INTEREST_META_API_TYPE))) {
    auto *roi = reinterpret_cast<GstVideoRegionOfInterestMeta *>(meta);
    if (roi->roi_type == usv) {
      out = roi;
      ++n;
    }
  }
  fail_unless_equals_int(n, 1);
  return out;
}

// A bare usvpose element (NULL state), owned by the caller.
inline GstElement *new_usvpose() {
  GstElement *e = gst_element_factory_make("usvpose", nullptr);
  fail_unless(e != nullptr, "usvpose not found; is GST_PLUGIN_PATH_1_0 set?");
  return GST_ELEMENT(gst_object_ref_sink(e));
}

// A usvpose element with the properties set by `setup`, in a playing
// harness with BGR caps of the given size.
//
// The element runs algorithm=thresholding unless `setup` sets another: these
// tests were written for the paper's algorithms (a pose from the first frame,
// the saturation/value/morphology properties in effect), which the element's
// default, hybrid (a few frames of evidence before tracking), is not. A test
// of the defaults makes its element with new_usvpose().
template <typename Setup>
GstHarness *usvpose_harness(Setup setup, const std::string &caps = caps_string("BGR", kWidth, kHeight)) {
  GstElement *e = new_usvpose();
  gst_util_set_object_arg(G_OBJECT(e), "algorithm", "thresholding");
  setup(e);
  GstHarness *h = gst_harness_new_with_element(e, "sink", "src");
  gst_object_unref(e);
  gst_harness_set_src_caps_str(h, caps.c_str());
  return h;
}

inline GstHarness *usvpose_harness(const std::string &caps = caps_string("BGR", kWidth, kHeight)) {
  return usvpose_harness([](GstElement *) {}, caps);
}

// Pushes `buf` through the harness and returns the output (fails on a flow error).
inline GstBuffer *push_pull(GstHarness *h, GstBuffer *buf) {
  fail_unless_equals_int(gst_harness_push(h, buf), GST_FLOW_OK);
  GstBuffer *out = gst_harness_pull(h);
  fail_unless(out != nullptr);
  return out;
}

// `bgr` converted by a real videoconvert into `format`; `caps` receives the
// caps it negotiated, for the element's harness.
inline GstBuffer *convert(const cv::Mat &bgr, const char *format, std::string &caps) {
  GstHarness *c = gst_harness_new("videoconvert");
  gst_harness_set_caps_str(c, caps_string("BGR", bgr.cols, bgr.rows).c_str(),
                           caps_string(format, bgr.cols, bgr.rows).c_str());
  GstBuffer *out = push_pull(c, bgr_buffer(bgr, 0));
  GstCaps *current = gst_pad_get_current_caps(c->sinkpad);
  fail_unless(current != nullptr);
  GstVideoInfo info;
  fail_unless(gst_video_info_from_caps(&info, current));
  fail_unless_equals_string(gst_video_format_to_string(GST_VIDEO_INFO_FORMAT(&info)), format);
  gchar *s = gst_caps_to_string(current);
  caps = s;
  g_free(s);
  gst_caps_unref(current);
  gst_harness_teardown(c);
  return out;
}

// Pushes the frame as BGR and returns the pose of the output.
inline GstUsvPoseMeta process(GstHarness *h, const cv::Mat &bgr) {
  GstBuffer *out = push_pull(h, bgr_buffer(bgr));
  const GstUsvPoseMeta m = pose_of(out);
  gst_buffer_unref(out);
  return m;
}

inline void set_roi(GstElement *e, std::vector<int> v) {
  GValue array = G_VALUE_INIT;
  g_value_init(&array, GST_TYPE_ARRAY);
  for (int i : v) {
    GValue x = G_VALUE_INIT;
    g_value_init(&x, G_TYPE_INT);
    g_value_set_int(&x, i);
    gst_value_array_append_and_take_value(&array, &x);
  }
  g_object_set_property(G_OBJECT(e), "roi", &array);
  g_value_unset(&array);
}

inline std::vector<int> get_roi(GstElement *e) {
  GValue array = G_VALUE_INIT;
  g_value_init(&array, GST_TYPE_ARRAY);
  g_object_get_property(G_OBJECT(e), "roi", &array);
  std::vector<int> out;
  for (guint i = 0; i < gst_value_array_get_size(&array); ++i)
    out.push_back(g_value_get_int(gst_value_array_get_value(&array, i)));
  g_value_unset(&array);
  return out;
}

inline std::string roi_string(const std::vector<int> &v) {
  std::string s = "<";
  for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + std::to_string(v[i]);
  return s + ">";
}

// A bus of its own for `e` (the harness sets none), to collect its messages.
inline GstBus *attach_bus(GstElement *e) {
  GstBus *bus = gst_bus_new();
  gst_element_set_bus(e, bus);
  return bus;
}

// Drops a bus the test made: its queued messages (state changes...) hold
// refs on the element, which holds the bus; flushing breaks that cycle.
inline void release_bus(GstBus *bus) {
  gst_bus_set_flushing(bus, TRUE);
  gst_object_unref(bus);
}


// A pipeline from a launch line; fails on a parse error.
inline GstElement *launch(const std::string &desc) {
  GError *err = nullptr;
  GstElement *p = gst_parse_launch(desc.c_str(), &err);
  fail_unless(p != nullptr && err == nullptr, "%s: %s", desc.c_str(), err ? err->message : "");
  return p;
}

// Samples pulled from the appsinks `sinks` of `pipeline` after the BGR
// `frames` were pushed into its appsrc "src", and EOS.
inline std::vector<std::vector<GstSample *>> run_pipeline(GstElement *pipeline,
                                                          const std::vector<cv::Mat> &frames,
                                                          const std::vector<const char *> &sinks) {
  GstElement *src = gst_bin_get_by_name(GST_BIN(pipeline), "src");
  fail_unless(gst_element_set_state(pipeline, GST_STATE_PLAYING) != GST_STATE_CHANGE_FAILURE);
  for (size_t i = 0; i < frames.size(); ++i)
    fail_unless_equals_int(gst_app_src_push_buffer(GST_APP_SRC(src),
                                                   bgr_buffer(frames[i], i * kFrameDuration)),
                           GST_FLOW_OK);
  gst_app_src_end_of_stream(GST_APP_SRC(src));
  std::vector<std::vector<GstSample *>> samples;
  for (const char *name : sinks) {
    GstElement *sink = gst_bin_get_by_name(GST_BIN(pipeline), name);
    samples.emplace_back();
    while (GstSample *sample = gst_app_sink_try_pull_sample(GST_APP_SINK(sink), 60 * GST_SECOND))
      samples.back().push_back(sample);
    fail_unless(gst_app_sink_is_eos(GST_APP_SINK(sink)), "%s did not reach the end", name);
    gst_object_unref(sink);
  }
  gst_element_set_state(pipeline, GST_STATE_NULL);
  gst_object_unref(src);
  gst_object_unref(pipeline);
  return samples;
}

// Pops every queued message of `types` from the bus.
inline std::vector<GstMessage *> pop_all(GstBus *bus, GstMessageType types) {
  std::vector<GstMessage *> out;
  while (GstMessage *m = gst_bus_pop_filtered(bus, types)) out.push_back(m);
  return out;
}

inline void unref_all(std::vector<GstMessage *> &msgs) {
  for (GstMessage *m : msgs) gst_message_unref(m);
  msgs.clear();
}

// Pops every queued element message and returns those whose structure is
// named `name` ("usvpose": the per-frame pose messages), oldest first; the
// others (usvpose-state, posted on every change of state whatever
// post-messages says) are dropped.
inline std::vector<GstMessage *> pop_element_messages(GstBus *bus, const char *name) {
  std::vector<GstMessage *> out;
  for (GstMessage *m : pop_all(bus, GST_MESSAGE_ELEMENT)) {
    if (gst_structure_has_name(gst_message_get_structure(m), name))
      out.push_back(m);
    else
      gst_message_unref(m);
  }
  return out;
}

// Count of GST_MESSAGE_WARNING on the bus (popped and dropped).
inline size_t count_warnings(GstBus *bus) {
  auto msgs = pop_all(bus, GST_MESSAGE_WARNING);
  const size_t n = msgs.size();
  for (GstMessage *m : msgs) {
    GError *err = nullptr;
    gchar *dbg = nullptr;
    gst_message_parse_warning(m, &err, &dbg);
    GST_INFO("warning: %s (%s)", err->message, dbg ? dbg : "");
    g_error_free(err);
    g_free(dbg);
  }
  unref_all(msgs);
  return n;
}

inline const char *state_name(GstUsvPoseState s) { return gst_usv_pose_state_get_name(s); }

#define assert_state(meta, expected)                                                    \
  fail_unless((meta).state == (expected), "frame %" G_GUINT64_FORMAT ": state %s, expected %s", \
              (meta).frame, check::state_name((meta).state), check::state_name(expected))

}  // namespace check
