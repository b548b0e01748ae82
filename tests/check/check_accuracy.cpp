// Accuracy of the pose through the element, and the states without a
// selection: synthetic ellipses of known centre and angle, BGR 640x480.
#include "check_common.h"

using namespace check;

namespace {

constexpr double kCentreTol = 1.0;  // px
constexpr double kThetaTol = 0.05;  // rad, folded by pi

// Known poses spread over the frame and over the angle range, with
// non-integer centres; semi-axes 40 x 16.
std::vector<synth::Ellipse> cases() {
  const double angles[] = {-1.35, -0.8, -0.3, 0.0, 0.45, 0.95, 1.4, M_PI / 2};
  const double centres[][2] = {{320.37, 240.61}, {180.72, 150.28}, {455.15, 330.83},
                               {250.5, 350.4},   {400.91, 130.07}, {130.33, 260.66},
                               {520.58, 220.19}, {330.04, 400.45}};
  std::vector<synth::Ellipse> out;
  for (size_t i = 0; i < G_N_ELEMENTS(angles); ++i)
    out.push_back(ellipse(centres[i][0], centres[i][1], 40, 16, angles[i]));
  return out;
}

void check_pose(const GstUsvPoseMeta &m, const synth::Ellipse &e, const char *what) {
  assert_state(m, GST_USV_POSE_STATE_TRACKING);
  const double dx = m.x - e.cx, dy = m.y - e.cy, dt = axis_error(m.theta, e.angle);
  g_print("%s: truth (%.2f, %.2f, %.3f) got (%.3f, %.3f, %.4f): |dc| %.3f px, dtheta %.4f rad\n",
          what, e.cx, e.cy, e.angle, m.x, m.y, m.theta, std::hypot(dx, dy), dt);
  fail_unless(std::fabs(dx) <= kCentreTol && std::fabs(dy) <= kCentreTol,
              "%s: centre (%.3f, %.3f), truth (%.3f, %.3f)", what, m.x, m.y, e.cx, e.cy);
  fail_unless(dt <= kThetaTol, "%s: theta %.4f, truth %.4f (error %.4f)", what, m.theta, e.angle,
              dt);
  fail_unless(m.theta > -M_PI / 2 - 1e-9 && m.theta <= M_PI / 2 + 1e-9,
              "%s: theta %.4f outside (-pi/2, pi/2]", what, m.theta);
}

}  // namespace

GST_START_TEST(test_thresholding_accuracy) {
  GstHarness *h = usvpose_harness([](GstElement *e) {
    gst_util_set_object_arg(G_OBJECT(e), "algorithm", "thresholding");
  });
  guint seed = 1;
  for (const synth::Ellipse &e : cases()) {
    const GstUsvPoseMeta m = process(h, synth::scene(cv::Size(kWidth, kHeight), e, seed++));
    check_pose(m, e, "thresholding");
  }
  gst_harness_teardown(h);
}
GST_END_TEST;

GST_START_TEST(test_histogramming_accuracy) {
  GstHarness *h = usvpose_harness([](GstElement *e) {
    gst_util_set_object_arg(G_OBJECT(e), "algorithm", "histogramming");
  });
  guint seed = 11;
  for (const synth::Ellipse &e : cases()) {
    // A small box well inside the ellipse (semi-minor axis 16): the hue
    // model is (re)built from it on the next frame.
    const int x = int(std::lround(e.cx)) - 4, y = int(std::lround(e.cy)) - 4;
    set_roi(h->element, {x, y, 8, 8});
    const cv::Mat frame = synth::scene(cv::Size(kWidth, kHeight), e, seed++);
    check_pose(process(h, frame), e, "histogramming (model frame)");
    // And the following frame, tracked with the model: another frame (other
    // water), the boat moved by 3.8 px and turned by 0.06 rad, so a pose
    // that did not follow it fails.
    const synth::Ellipse next = ellipse(e.cx + 3.1, e.cy - 2.3, e.a, e.b, e.angle + 0.06);
    check_pose(process(h, synth::scene(cv::Size(kWidth, kHeight), next, seed + 100)), next,
               "histogramming (next frame)");
  }
  gst_harness_teardown(h);
}
GST_END_TEST;

GST_START_TEST(test_histogramming_without_selection_is_idle) {
  GstHarness *h = usvpose_harness([](GstElement *e) {
    gst_util_set_object_arg(G_OBJECT(e), "algorithm", "histogramming");
  });
  const synth::Ellipse e = ellipse(320.37, 240.61, 40, 16, 0.3);
  for (guint64 i = 0; i < 4; ++i) {
    const GstUsvPoseMeta m = process(h, synth::scene(cv::Size(kWidth, kHeight), e, 1));
    fail_unless_equals_uint64(m.frame, i);
    assert_state(m, GST_USV_POSE_STATE_IDLE);
    fail_if(m.has_heading);
  }
  gst_harness_teardown(h);
}
GST_END_TEST;

GST_START_TEST(test_thresholding_tracks_from_first_frame) {
  // The element's default is now hybrid (2), which needs a few frames of
  // evidence; thresholding (0) is set explicitly (usvpose_harness does).
  GstElement *bare = new_usvpose();
  gint algorithm = -1;
  g_object_get(bare, "algorithm", &algorithm, nullptr);
  fail_unless_equals_int(algorithm, 2);
  gst_object_unref(bare);
  GstHarness *h = usvpose_harness([](GstElement *e) {
    gst_util_set_object_arg(G_OBJECT(e), "algorithm", "thresholding");
  });
  algorithm = -1;
  g_object_get(h->element, "algorithm", &algorithm, nullptr);
  fail_unless_equals_int(algorithm, 0);
  const synth::Ellipse e = ellipse(320.37, 240.61, 40, 16, 0.3);
  const GstUsvPoseMeta m = process(h, synth::scene(cv::Size(kWidth, kHeight), e, 1));
  fail_unless_equals_uint64(m.frame, 0);
  check_pose(m, e, "first frame");
  gst_harness_teardown(h);
}
GST_END_TEST;

static Suite *usvpose_accuracy_suite(void) {
  Suite *s = suite_create("usvpose-accuracy");
  TCase *tc = tcase_create("accuracy");
  suite_add_tcase(s, tc);
  tcase_add_test(tc, test_thresholding_accuracy);
  tcase_add_test(tc, test_histogramming_accuracy);
  tcase_add_test(tc, test_histogramming_without_selection_is_idle);
  tcase_add_test(tc, test_thresholding_tracks_from_first_frame);
  return s;
}

GST_CHECK_MAIN(usvpose_accuracy);
