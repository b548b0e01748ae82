// Every caps format gives the right pose: one rendered frame converted by a
// real videoconvert into each format the element accepts, BGR included, and
// each pose compared with the ellipse the frame was rendered from; the
// formats also agree with each other.
#include "check_common.h"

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

static Suite *usvpose_formats_suite(void) {
  Suite *s = suite_create("usvpose-formats");
  TCase *tc = tcase_create("formats");
  suite_add_tcase(s, tc);
  tcase_add_test(tc, test_all_formats_true_pose);
  tcase_add_test(tc, test_odd_size_yuv_true_pose);
  return s;
}

GST_CHECK_MAIN(usvpose_formats);
