// Every caps format gives the right pose: one rendered frame converted by a
// real videoconvert into each format the element accepts, BGR included, and
// each pose compared with the ellipse the frame was rendered from; the
// formats also agree with each other.
#include "check_common.h"

#include <gst/app/gstappsink.h>
#include <gst/app/gstappsrc.h>
#include <glib/gstdio.h>

using namespace check;

namespace {

// Against the rendered truth: the worst measured here is 0.27 px (the
// second 640x480 placement, every format) and 0.003 rad, about half of
// these bounds, which are tighter than the element's targets (1 px, 0.05 rad) so that a shift of a
// fraction of the target shows.
constexpr double kTruthCentreTol = 0.5;  // px, each of x and y
constexpr double kTruthThetaTol = 0.02;  // rad, folded by pi
// Between formats: the packed ones are exact copies of the same pixels.
constexpr double kCentreTol = 0.5;   // px, against the BGR result
constexpr double kThetaTol = 0.02;   // rad, against the BGR result

const char *const kFormats[] = {"I420", "NV12", "BGR",  "RGB",  "BGRx",
                                "RGBx", "xBGR", "xRGB", "BGRA", "RGBA"};

struct Converted {
  GstBuffer *buffer;
  std::string caps;  // the caps videoconvert negotiated
};

GstUsvPoseMeta pose_in(const Converted &c) {
  GstHarness *h = usvpose_harness(c.caps);
  GstBuffer *out = push_pull(h, gst_buffer_ref(c.buffer));
  const GstUsvPoseMeta m = pose_of(out);
  gst_buffer_unref(out);
  gst_harness_teardown(h);
  return m;
}

// The pose is the rendered ellipse's, within the bounds above.
void expect_truth(const GstUsvPoseMeta &m, const synth::Ellipse &e, const char *format,
                  const cv::Size &size) {
  const double dx = m.x - e.cx, dy = m.y - e.cy, dt = axis_error(m.theta, e.angle);
  fail_unless(std::fabs(dx) <= kTruthCentreTol && std::fabs(dy) <= kTruthCentreTol,
              "%s %dx%d: centre (%.3f, %.3f), truth (%.3f, %.3f)", format, size.width,
              size.height, m.x, m.y, e.cx, e.cy);
  fail_unless(dt <= kTruthThetaTol, "%s %dx%d: theta %.4f, truth %.4f (error %.4f)", format,
              size.width, size.height, m.theta, e.angle, dt);
}

void compare_formats(const cv::Size &size, const synth::Ellipse &e,
                     const std::vector<const char *> &formats) {
  const cv::Mat bgr = synth::scene(size, e, 7);
  GstHarness *h = usvpose_harness(caps_string("BGR", size.width, size.height));
  const GstUsvPoseMeta ref = process(h, bgr);
  gst_harness_teardown(h);
  assert_state(ref, GST_USV_POSE_STATE_TRACKING);
  g_print("%dx%d BGR reference: (%.3f, %.3f, %.4f), truth (%.2f, %.2f, %.3f)\n", size.width,
          size.height, ref.x, ref.y, ref.theta, e.cx, e.cy, e.angle);
  expect_truth(ref, e, "BGR (reference)", size);

  for (const char *format : formats) {
    Converted c;
    c.buffer = convert(bgr, format, c.caps);
    const GstUsvPoseMeta m = pose_in(c);
    gst_buffer_unref(c.buffer);
    assert_state(m, GST_USV_POSE_STATE_TRACKING);
    const double dx = m.x - ref.x, dy = m.y - ref.y, dt = axis_error(m.theta, ref.theta);
    g_print("  %-5s (%.3f, %.3f, %.4f): dx %+.3f dy %+.3f dtheta %.4f; from the truth %.3f px,"
            " %.4f rad  [%s]\n", format, m.x, m.y, m.theta, dx, dy, dt,
            std::hypot(m.x - e.cx, m.y - e.cy), axis_error(m.theta, e.angle), c.caps.c_str());
    fail_unless(std::fabs(dx) <= kCentreTol && std::fabs(dy) <= kCentreTol,
                "%s %dx%d: centre (%.3f, %.3f), BGR (%.3f, %.3f)", format, size.width,
                size.height, m.x, m.y, ref.x, ref.y);
    fail_unless(dt <= kThetaTol, "%s %dx%d: theta %.4f, BGR %.4f", format, size.width,
                size.height, m.theta, ref.theta);
    expect_truth(m, e, format, size);
  }
}

}  // namespace

GST_START_TEST(test_all_formats_true_pose) {
  const std::vector<const char *> all(std::begin(kFormats), std::end(kFormats));
  compare_formats(cv::Size(kWidth, kHeight), ellipse(320.37, 240.61, 40, 16, 0.52), all);
  compare_formats(cv::Size(kWidth, kHeight), ellipse(200.81, 310.27, 40, 16, -1.1), all);
}
GST_END_TEST;

GST_START_TEST(test_odd_size_yuv_true_pose) {
  // Odd width and height: the chroma planes cover a half pixel more.
  compare_formats(cv::Size(641, 481), ellipse(321.13, 240.77, 40, 16, 0.85), {"I420", "NV12"});
  // With the boat at the odd right/bottom edge region as well.
  compare_formats(cv::Size(641, 481), ellipse(590.4, 440.6, 40, 16, -0.4), {"I420", "NV12"});
}
GST_END_TEST;

/* ---- decoders' other formats: Y444 (x264's pick for RGB input), Y42B,
 * NV21, and GRAY8 (no colour) ---- */

namespace {

const char *const kDecoderFormats[] = {"Y444", "Y42B", "NV21"};

// `buf` (in `caps`) converted back to BGR by a real videoconvert.
cv::Mat back_to_bgr(GstBuffer *buf, const std::string &caps, int width, int height) {
  GstHarness *c = gst_harness_new("videoconvert");
  gst_harness_set_caps_str(c, caps.c_str(), caps_string("BGR", width, height).c_str());
  GstBuffer *out = push_pull(c, buf);
  const cv::Mat m = bgr_mat(out, width, height);
  gst_buffer_unref(out);
  gst_harness_teardown(c);
  return m;
}

// The frame in `format` through usvpose (with `overlay`), back in BGR.
cv::Mat drawn_in(const cv::Mat &bgr, const char *format, const char *overlay) {
  Converted c;
  c.buffer = convert(bgr, format, c.caps);
  GstHarness *h = usvpose_harness(
      [&](GstElement *e) { gst_util_set_object_arg(G_OBJECT(e), "overlay", overlay); }, c.caps);
  GstBuffer *out = push_pull(h, c.buffer);
  assert_state(pose_of(out), GST_USV_POSE_STATE_TRACKING);
  gst_harness_teardown(h);
  return back_to_bgr(out, c.caps, bgr.cols, bgr.rows);
}

// Pixels where the overlay changed the picture (any channel by more than 40).
cv::Mat changed(const cv::Mat &a, const cv::Mat &b) {
  cv::Mat diff, grey;
  cv::absdiff(a, b, diff);
  cv::transform(diff, grey, cv::Matx13f(1, 1, 1));  // sum of the channels
  return grey > 40;
}

}  // namespace

GST_START_TEST(test_decoder_formats_same_pose) {
  const std::vector<const char *> formats(std::begin(kDecoderFormats), std::end(kDecoderFormats));
  compare_formats(cv::Size(kWidth, kHeight), ellipse(320.37, 240.61, 40, 16, 0.52), formats);
  compare_formats(cv::Size(641, 481), ellipse(321.13, 240.77, 40, 16, -0.85), formats);
}
GST_END_TEST;

GST_START_TEST(test_decoder_formats_overlay) {
  // The overlay drawn in each format, seen in BGR, is where and what colour
  // the BGR overlay is: the chroma planes' order and subsampling are right.
  const cv::Mat frame = synth::scene(cv::Size(kWidth, kHeight), ellipse(320.37, 240.61, 60, 24, 0.4), 5);
  GstHarness *h = usvpose_harness();
  GstBuffer *ref_buf = push_pull(h, bgr_buffer(frame));
  gst_harness_teardown(h);
  const cv::Mat ref = bgr_mat(ref_buf, kWidth, kHeight);
  gst_buffer_unref(ref_buf);
  const cv::Mat ref_mask = changed(ref, frame);
  cv::Mat near;
  cv::dilate(ref_mask, near, cv::Mat(), cv::Point(-1, -1), 2);
  // The axis is yellow and the crosshair green in the BGR reference.
  cv::Mat yellow, green;
  cv::inRange(ref, cv::Scalar(0, 200, 200), cv::Scalar(60, 255, 255), yellow);
  cv::inRange(ref, cv::Scalar(0, 200, 0), cv::Scalar(60, 255, 60), green);
  fail_unless(cv::countNonZero(yellow) > 20 && cv::countNonZero(green) > 20);

  for (const char *format : kDecoderFormats) {
    const cv::Mat plain = drawn_in(frame, format, "0");
    const cv::Mat out = drawn_in(frame, format, "crosshair+shape+axis+heading+label");
    const cv::Mat mask = changed(out, plain);
    const int n = cv::countNonZero(mask), inside = cv::countNonZero(mask & near);
    const int covered = cv::countNonZero(mask & ref_mask), want = cv::countNonZero(ref_mask);
    // How many of the reference's yellow (green) pixels came out yellow (green).
    auto share = [&](const cv::Mat &where, const cv::Scalar &lo, const cv::Scalar &hi) {
      cv::Mat hit;
      cv::inRange(out, lo, hi, hit);
      return double(cv::countNonZero(hit & where)) / cv::countNonZero(where);
    };
    const double y = share(yellow, cv::Scalar(0, 140, 140), cv::Scalar(110, 255, 255));
    const double g = share(green, cv::Scalar(0, 140, 0), cv::Scalar(110, 255, 110));
    g_print("  %-5s overlay: %d pixels changed, %d near the BGR overlay; covers %d of its %d; "
            "yellow %.2f, green %.2f\n", format, n, inside, covered, want, y, g);
    fail_unless(inside >= 0.95 * n, "%s: overlay pixels away from the BGR overlay", format);
    fail_unless(covered >= 0.8 * want, "%s: the overlay misses the BGR overlay's pixels", format);
    fail_unless(y >= 0.6 && g >= 0.6, "%s: wrong colours (yellow %.2f, green %.2f)", format, y, g);
  }
}
GST_END_TEST;

GST_START_TEST(test_gray8_no_colour) {
  // GRAY8 negotiates, every frame gets its meta (idle, no ROI meta), and one
  // warning says why there is no pose.
  const cv::Mat frame = synth::scene(cv::Size(kWidth, kHeight), ellipse(320.37, 240.61, 40, 16, 0.5), 5);
  Converted c;
  c.buffer = convert(frame, "GRAY8", c.caps);
  GstBus *bus = nullptr;
  GstHarness *h = usvpose_harness([&](GstElement *e) { bus = attach_bus(e); }, c.caps);
  int warnings = 0;
  for (int i = 0; i < 4; ++i) {
    GstBuffer *out = push_pull(h, gst_buffer_copy_deep(c.buffer));
    const GstUsvPoseMeta m = pose_of(out);
    assert_state(m, GST_USV_POSE_STATE_IDLE);
    fail_unless_equals_int(count_usv_rois(out), 0);
    gst_buffer_unref(out);
    for (GstMessage *msg : pop_all(bus, GST_MESSAGE_WARNING)) {
      GError *err = nullptr;
      gst_message_parse_warning(msg, &err, nullptr);
      g_print("GRAY8 warning: %s\n", err->message);
      fail_unless(strstr(err->message, "no colour") != nullptr, "warning: %s", err->message);
      g_error_free(err);
      gst_message_unref(msg);
      ++warnings;
    }
  }
  fail_unless_equals_int(warnings, 1);
  gst_buffer_unref(c.buffer);
  gst_harness_teardown(h);
  release_bus(bus);
}
GST_END_TEST;

GST_START_TEST(test_h264_444_from_decodebin) {
  // x264enc fed BGR encodes 4:4:4; decodebin hands its Y444 straight to
  // usvpose (no videoconvert), which tracks the boat.
  gchar *dir = g_dir_make_tmp("usvpose-check-XXXXXX", nullptr);
  const std::string file = std::string(dir) + "/boat444.mp4";
  const std::string caps = caps_string("BGR", kWidth, kHeight);
  GstElement *enc = launch("appsrc name=src format=time caps=\"" + caps +
                           "\" ! videoconvert ! x264enc speed-preset=ultrafast ! "
                           "video/x-h264,chroma-format=4:4:4 ! h264parse ! mp4mux ! "
                           "filesink location=" + file);
  GstElement *src = gst_bin_get_by_name(GST_BIN(enc), "src");
  fail_unless(gst_element_set_state(enc, GST_STATE_PLAYING) != GST_STATE_CHANGE_FAILURE);
  const int frames = 5;
  for (int i = 0; i < frames; ++i) {
    const synth::Ellipse e = ellipse(250.3 + 10 * i, 200.6 + 5 * i, 40, 16, 0.3);
    fail_unless_equals_int(
        gst_app_src_push_buffer(GST_APP_SRC(src),
                                bgr_buffer(synth::scene(cv::Size(kWidth, kHeight), e, guint(i)),
                                           i * kFrameDuration)),
        GST_FLOW_OK);
  }
  gst_app_src_end_of_stream(GST_APP_SRC(src));
  GstMessage *msg = gst_bus_timed_pop_filtered(GST_ELEMENT_BUS(enc), 60 * GST_SECOND,
                                               GstMessageType(GST_MESSAGE_EOS | GST_MESSAGE_ERROR));
  fail_unless(msg != nullptr && GST_MESSAGE_TYPE(msg) == GST_MESSAGE_EOS, "encoding failed");
  gst_message_unref(msg);
  gst_element_set_state(enc, GST_STATE_NULL);
  gst_object_unref(src);
  gst_object_unref(enc);

  GstElement *dec = launch("filesrc location=" + file +
                           " ! decodebin ! usvpose algorithm=thresholding ! appsink name=sink "
                           "sync=false");
  GstElement *sink = gst_bin_get_by_name(GST_BIN(dec), "sink");
  fail_unless(gst_element_set_state(dec, GST_STATE_PLAYING) != GST_STATE_CHANGE_FAILURE);
  int tracked = 0, n = 0;
  while (GstSample *sample = gst_app_sink_try_pull_sample(GST_APP_SINK(sink), 30 * GST_SECOND)) {
    GstVideoInfo info;
    fail_unless(gst_video_info_from_caps(&info, gst_sample_get_caps(sample)));
    fail_unless_equals_string(gst_video_format_to_string(GST_VIDEO_INFO_FORMAT(&info)), "Y444");
    const GstUsvPoseMeta m = pose_of(gst_sample_get_buffer(sample));
    tracked += m.state == GST_USV_POSE_STATE_TRACKING;
    if (m.state == GST_USV_POSE_STATE_TRACKING)
      fail_unless(std::hypot(m.x - (250.3 + 10 * n), m.y - (200.6 + 5 * n)) < 2.0,
                  "frame %d: (%.2f, %.2f)", n, m.x, m.y);
    ++n;
    gst_sample_unref(sample);
  }
  msg = gst_bus_pop_filtered(GST_ELEMENT_BUS(dec), GST_MESSAGE_ERROR);
  if (msg) {
    GError *err = nullptr;
    gst_message_parse_error(msg, &err, nullptr);
    fail("decoding the 4:4:4 file: %s", err->message);
  }
  g_print("4:4:4 H.264 through decodebin: %d frames, %d tracking\n", n, tracked);
  fail_unless_equals_int(n, frames);
  fail_unless_equals_int(tracked, frames);
  gst_element_set_state(dec, GST_STATE_NULL);
  gst_object_unref(sink);
  gst_object_unref(dec);
  g_unlink(file.c_str());
  g_rmdir(dir);
  g_free(dir);
}
GST_END_TEST;

static Suite *usvpose_formats_suite(void) {
  Suite *s = suite_create("usvpose-formats");
  TCase *tc = tcase_create("formats");
  suite_add_tcase(s, tc);
  tcase_add_test(tc, test_all_formats_true_pose);
  tcase_add_test(tc, test_odd_size_yuv_true_pose);
  TCase *decoders = tcase_create("decoder-formats");
  suite_add_tcase(s, decoders);
  tcase_add_test(decoders, test_decoder_formats_same_pose);
  tcase_add_test(decoders, test_decoder_formats_overlay);
  tcase_add_test(decoders, test_gray8_no_colour);
  tcase_add_test(decoders, test_h264_444_from_decodebin);
  return s;
}

GST_CHECK_MAIN(usvpose_formats);
