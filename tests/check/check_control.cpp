// Controlling the element: property validation, the roi clamped to the
// frame, selection by a navigation drag, properties changed while buffers
// flow, and the per-stream state on flush and caps changes.
#include "check_common.h"

using namespace check;

namespace {

constexpr double kCentreTol = 1.0;

gint get_int(GstElement *e, const char *name) {
  gint v = G_MININT;
  g_object_get(e, name, &v, nullptr);
  return v;
}

// Sets an int property expecting a g_warning, and checks it kept `before`.
void expect_int_rejected(GstElement *e, const char *name, gint value) {
  const gint before = get_int(e, name);
  ASSERT_WARNING(g_object_set(e, name, value, nullptr));
  fail_unless_equals_int(get_int(e, name), before);
}

void expect_roi_rejected(GstElement *e, const std::vector<int> &roi) {
  const std::vector<int> before = get_roi(e);
  ASSERT_WARNING(set_roi(e, roi));
  fail_unless(get_roi(e) == before, "roi %s was taken: now %s", roi_string(roi).c_str(),
              roi_string(get_roi(e)).c_str());
}

cv::Mat boat_scene(const synth::Ellipse &e, guint seed = 1, cv::Size size = cv::Size(kWidth, kHeight)) {
  return synth::scene(size, e, seed);
}

void expect_centre(const GstUsvPoseMeta &m, const synth::Ellipse &e, const char *what) {
  assert_state(m, GST_USV_POSE_STATE_TRACKING);
  g_print("%s: (%.3f, %.3f, %.4f), truth (%.2f, %.2f, %.3f)\n", what, m.x, m.y, m.theta, e.cx,
          e.cy, e.angle);
  fail_unless(std::fabs(m.x - e.cx) <= kCentreTol && std::fabs(m.y - e.cy) <= kCentreTol,
              "%s: centre (%.3f, %.3f), truth (%.3f, %.3f)", what, m.x, m.y, e.cx, e.cy);
  fail_unless(axis_error(m.theta, e.angle) <= 0.05, "%s: theta %.4f, truth %.4f", what, m.theta,
              e.angle);
}

}  // namespace

/* ---- out-of-range property values ---- */

GST_START_TEST(test_out_of_range_properties_rejected) {
  GstElement *e = new_usvpose();
  // Non-default valid values first, so "unchanged" is not just "default".
  g_object_set(e, "hue-min", 150, "saturation-min", 40, "blur", 5, "histogram-bins", 24, nullptr);
  fail_unless_equals_int(get_int(e, "hue-min"), 150);
  fail_unless_equals_int(get_int(e, "blur"), 5);

  expect_int_rejected(e, "hue-min", 180);
  expect_int_rejected(e, "hue-min", -1);
  expect_int_rejected(e, "hue-max", 180);
  expect_int_rejected(e, "saturation-min", 256);
  expect_int_rejected(e, "value-max", 256);
  expect_int_rejected(e, "blur", 4);   // even
  expect_int_rejected(e, "blur", 20);  // even
  expect_int_rejected(e, "histogram-bins", 1);
  expect_int_rejected(e, "histogram-bins", 181);
  fail_unless_equals_int(get_int(e, "hue-min"), 150);
  fail_unless_equals_int(get_int(e, "saturation-min"), 40);
  fail_unless_equals_int(get_int(e, "blur"), 5);
  fail_unless_equals_int(get_int(e, "histogram-bins"), 24);
  // Odd blur and 0 (off) are fine.
  g_object_set(e, "blur", 0, nullptr);
  fail_unless_equals_int(get_int(e, "blur"), 0);
  g_object_set(e, "blur", 7, nullptr);
  fail_unless_equals_int(get_int(e, "blur"), 7);

  set_roi(e, {10, 20, 30, 40});
  fail_unless(get_roi(e) == std::vector<int>({10, 20, 30, 40}));
  expect_roi_rejected(e, {1, 2, 3});
  expect_roi_rejected(e, {1, 2, 3, 4, 5});
  expect_roi_rejected(e, {10, 10, 0, 5});
  expect_roi_rejected(e, {10, 10, 5, 0});
  expect_roi_rejected(e, {10, 10, 5, -3});
  fail_unless(get_roi(e) == std::vector<int>({10, 20, 30, 40}));
  // <> clears.
  set_roi(e, {});
  fail_unless(get_roi(e).empty());
  gst_object_unref(e);
}
GST_END_TEST;

/* ---- the roi clamped to the frame ---- */

GST_START_TEST(test_roi_partly_outside_is_clamped) {
  GstBus *bus = gst_bus_new();
  GstHarness *h = usvpose_harness([&](GstElement *el) {
    gst_util_set_object_arg(G_OBJECT(el), "algorithm", "histogramming");
    set_roi(el, {600, 400, 100, 100});
    gst_element_set_bus(el, bus);
  });
  // A large boat in the corner: the clamped roi <600, 400, 40, 80> lies
  // wholly on it.
  const cv::Mat frame = boat_scene(ellipse(620.0, 440.0, 60, 50, 0.0));
  const GstUsvPoseMeta m = process(h, frame);
  auto warnings = pop_all(bus, GST_MESSAGE_WARNING);
  fail_unless_equals_int(warnings.size(), 1);
  GError *err = nullptr;
  gchar *dbg = nullptr;
  gst_message_parse_warning(warnings[0], &err, &dbg);
  g_print("clamp warning: %s (%s)\n", err->message, dbg);
  fail_unless(GST_MESSAGE_SRC(warnings[0]) == GST_OBJECT(h->element));
  fail_unless(strstr(dbg, "<600, 400, 40, 80>") != nullptr, "debug text: %s", dbg);
  g_error_free(err);
  g_free(dbg);
  unref_all(warnings);
  fail_unless(m.state != GST_USV_POSE_STATE_IDLE, "no model from the clamped roi");
  assert_state(m, GST_USV_POSE_STATE_TRACKING);
  // The property keeps what was set.
  fail_unless(get_roi(h->element) == std::vector<int>({600, 400, 100, 100}));
  // Warned once, not per frame.
  assert_state(process(h, frame), GST_USV_POSE_STATE_TRACKING);
  fail_unless_equals_int(count_warnings(bus), 0);
  gst_harness_teardown(h);
  release_bus(bus);
}
GST_END_TEST;

GST_START_TEST(test_roi_fully_outside_is_ignored) {
  GstBus *bus = gst_bus_new();
  GstHarness *h = usvpose_harness([&](GstElement *el) {
    gst_util_set_object_arg(G_OBJECT(el), "algorithm", "histogramming");
    set_roi(el, {700, 500, 50, 50});
    gst_element_set_bus(el, bus);
  });
  const cv::Mat frame = boat_scene(ellipse(620.0, 440.0, 60, 50, 0.0));
  assert_state(process(h, frame), GST_USV_POSE_STATE_IDLE);
  fail_unless_equals_int(count_warnings(bus), 1);
  assert_state(process(h, frame), GST_USV_POSE_STATE_IDLE);
  fail_unless_equals_int(count_warnings(bus), 0);

  // A new roi set while playing, partly outside (negative origin): clamped
  // to <0, 0, 40, 30>, with one warning, and a model again.
  set_roi(h->element, {-20, -10, 60, 40});
  const synth::Ellipse e = ellipse(20.4, 15.6, 40, 30, 0.0);
  assert_state(process(h, boat_scene(e)), GST_USV_POSE_STATE_TRACKING);
  fail_unless_equals_int(count_warnings(bus), 1);
  gst_harness_teardown(h);
  release_bus(bus);
}
GST_END_TEST;

/* ---- selection by a navigation drag ---- */

namespace {

void drag(GstHarness *h, double x0, double y0, double x1, double y1) {
  fail_unless(gst_harness_push_upstream_event(
      h, gst_navigation_event_new_mouse_button_press(1, x0, y0, GST_NAVIGATION_MODIFIER_NONE)));
  fail_unless(gst_harness_push_upstream_event(
      h, gst_navigation_event_new_mouse_button_release(1, x1, y1, GST_NAVIGATION_MODIFIER_BUTTON1_MASK)));
}

}  // namespace

GST_START_TEST(test_navigation_drag_selects) {
  GstHarness *h = usvpose_harness([](GstElement *el) {
    gst_util_set_object_arg(G_OBJECT(el), "algorithm", "histogramming");
  });
  const synth::Ellipse e = ellipse(320.37, 240.61, 40, 16, 0.0);
  const cv::Mat frame = boat_scene(e);
  assert_state(process(h, frame), GST_USV_POSE_STATE_IDLE);
  fail_unless(get_roi(h->element).empty());

  // A drag up and to the left over the boat's hull (80 x 32 px; the box's
  // corners hold some water). A box as large as the whole hull's bounding
  // box would put so much of this (saturated) synthetic water into the hue
  // model that CamShift wanders: that is the method, not the drag.
  drag(h, 351, 253, 290, 228);
  fail_unless(get_roi(h->element) == std::vector<int>({290, 228, 61, 25}), "roi %s",
              roi_string(get_roi(h->element)).c_str());
  expect_centre(process(h, frame), e, "after the drag");
  // The next frame is another one: the boat moved on (4 px) and turned.
  const synth::Ellipse moved = ellipse(323.81, 242.93, 40, 16, 0.05);
  expect_centre(process(h, boat_scene(moved, 2)), moved, "the frame after");

  // Fractional window coordinates: the selection encloses them.
  drag(h, 300.6, 235.2, 340.3, 246.8);
  fail_unless(get_roi(h->element) == std::vector<int>({300, 235, 41, 12}), "roi %s",
              roi_string(get_roi(h->element)).c_str());
  expect_centre(process(h, frame), e, "after the second drag");
  expect_centre(process(h, boat_scene(moved, 3)), moved, "the frame after the second drag");

  // A click (no drag) and other buttons select nothing: with the paper's
  // algorithms (this is histogramming). Hybrid takes a click as a hint, roi
  // <x, y, 1, 1>; that is tested with hybrid, not here.
  drag(h, 100, 100, 100.5, 100.5);
  fail_unless(get_roi(h->element) == std::vector<int>({300, 235, 41, 12}));
  fail_unless(gst_harness_push_upstream_event(
      h, gst_navigation_event_new_mouse_button_press(3, 10, 10, GST_NAVIGATION_MODIFIER_NONE)));
  fail_unless(gst_harness_push_upstream_event(
      h, gst_navigation_event_new_mouse_button_release(3, 200, 200, GST_NAVIGATION_MODIFIER_NONE)));
  fail_unless(get_roi(h->element) == std::vector<int>({300, 235, 41, 12}));
  gst_harness_teardown(h);
}
GST_END_TEST;

/* ---- properties changed while buffers flow ---- */

GST_START_TEST(test_property_stress) {
  GstHarness *h = usvpose_harness();
  std::vector<GstHarnessThread *> threads;
  auto stress = [&](const char *name, GValue *v) {
    threads.push_back(gst_harness_stress_property_start_full(h, name, v, 500));
    g_value_unset(v);
  };
  GValue v = G_VALUE_INIT;
  for (int hue : {150, 170}) {
    g_value_init(&v, G_TYPE_INT);
    g_value_set_int(&v, hue);
    stress("hue-min", &v);
  }
  GParamSpec *algorithm = g_object_class_find_property(G_OBJECT_GET_CLASS(h->element), "algorithm");
  for (int a : {0, 1}) {
    g_value_init(&v, algorithm->value_type);
    g_value_set_enum(&v, a);
    stress("algorithm", &v);
  }
  GParamSpec *view = g_object_class_find_property(G_OBJECT_GET_CLASS(h->element), "view");
  for (int a : {0, 1, 2}) {
    g_value_init(&v, view->value_type);
    g_value_set_enum(&v, a);
    stress("view", &v);
  }
  GParamSpec *overlay = g_object_class_find_property(G_OBJECT_GET_CLASS(h->element), "overlay");
  for (guint f : {0u, 0x1fu}) {
    g_value_init(&v, overlay->value_type);
    g_value_set_flags(&v, f);
    stress("overlay", &v);
  }
  for (const std::vector<int> &roi : {std::vector<int>{300, 230, 20, 16}, std::vector<int>{}}) {
    g_value_init(&v, GST_TYPE_ARRAY);
    for (int i : roi) {
      GValue x = G_VALUE_INIT;
      g_value_init(&x, G_TYPE_INT);
      g_value_set_int(&x, i);
      gst_value_array_append_and_take_value(&v, &x);
    }
    stress("roi", &v);
  }

  const int n = 100;
  int states[4] = {0, 0, 0, 0};
  for (int i = 0; i < n; ++i) {
    const synth::Ellipse e = ellipse(300.3 + i, 240.6 + 0.5 * i, 40, 16, 0.01 * i);
    GstBuffer *out = push_pull(h, bgr_buffer(boat_scene(e, guint(i))));
    const GstUsvPoseMeta m = pose_of(out);
    fail_unless_equals_uint64(m.frame, i);
    fail_unless(m.state <= GST_USV_POSE_STATE_LOST);
    fail_unless_equals_int(count_usv_rois(out), m.state == GST_USV_POSE_STATE_TRACKING ? 1 : 0);
    states[m.state]++;
    gst_buffer_unref(out);
  }
  for (GstHarnessThread *t : threads) fail_unless(gst_harness_stress_thread_stop(t) > 0);
  g_print("states over %d frames: idle %d, searching %d, tracking %d, lost %d\n", n, states[0],
          states[1], states[2], states[3]);
  // The boat is in every frame and either hue-min admits it: thresholding
  // tracks it, histogramming tracks it with a roi (a model) and is idle
  // without one. Never searching, never lost; both of the others happen
  // (each frame's settings are a coin toss of the threads: idle ~25%).
  fail_unless_equals_int(states[GST_USV_POSE_STATE_SEARCHING], 0);
  fail_unless_equals_int(states[GST_USV_POSE_STATE_LOST], 0);
  fail_unless(states[GST_USV_POSE_STATE_TRACKING] > 0 && states[GST_USV_POSE_STATE_IDLE] > 0,
              "tracking %d, idle %d: the algorithm and roi changes did not take",
              states[GST_USV_POSE_STATE_TRACKING], states[GST_USV_POSE_STATE_IDLE]);
  // With the threads stopped, the last values set hold: each setting gives
  // the pose of the boat again.
  g_object_set(h->element, "hue-min", 160, nullptr);
  gst_util_set_object_arg(G_OBJECT(h->element), "view", "frame");
  for (const char *algorithm : {"thresholding", "histogramming"}) {
    gst_util_set_object_arg(G_OBJECT(h->element), "algorithm", algorithm);
    const synth::Ellipse e = ellipse(420.3, 300.6, 40, 16, 0.6);
    set_roi(h->element, {416, 297, 8, 8});
    expect_centre(process(h, boat_scene(e, 7)), e, algorithm);
    set_roi(h->element, {});
    const GstUsvPoseMeta m = process(h, boat_scene(e, 8));
    if (g_str_equal(algorithm, "thresholding"))
      expect_centre(m, e, "thresholding, no roi");
    else
      assert_state(m, GST_USV_POSE_STATE_IDLE);
  }
  gst_harness_teardown(h);
}
GST_END_TEST;

/* ---- flush and caps changes reset the per-stream state ---- */

GST_START_TEST(test_flush_resets_stream_state) {
  GstHarness *h = usvpose_harness();
  const synth::Ellipse e = ellipse(320.37, 240.61, 40, 16, 0.3);
  const cv::Mat boat = boat_scene(e), water = synth::water(cv::Size(kWidth, kHeight), 1);

  assert_state(process(h, water), GST_USV_POSE_STATE_SEARCHING);
  expect_centre(process(h, boat), e, "before the flush");
  // Without a flush, losing the boat is "lost"; it is found again where it
  // now is.
  assert_state(process(h, water), GST_USV_POSE_STATE_LOST);
  const synth::Ellipse there = ellipse(200.62, 300.18, 40, 16, -0.5);
  expect_centre(process(h, boat_scene(there, 4)), there, "found again");

  fail_unless(gst_harness_push_event(h, gst_event_new_flush_start()));
  fail_unless(gst_harness_push_event(h, gst_event_new_flush_stop(TRUE)));
  GstSegment segment;
  gst_segment_init(&segment, GST_FORMAT_TIME);
  fail_unless(gst_harness_push_event(h, gst_event_new_segment(&segment)));
  // The stream starts over: not seen yet, so searching, not lost.
  const GstUsvPoseMeta m = process(h, water);
  assert_state(m, GST_USV_POSE_STATE_SEARCHING);
  expect_centre(process(h, boat), e, "after the flush");
  gst_harness_teardown(h);
}
GST_END_TEST;

GST_START_TEST(test_caps_change_midstream) {
  for (const char *algorithm : {"thresholding", "histogramming"}) {
    GstHarness *h = usvpose_harness([&](GstElement *el) {
      gst_util_set_object_arg(G_OBJECT(el), "algorithm", algorithm);
      set_roi(el, {316, 237, 8, 8});
    });
    const synth::Ellipse big = ellipse(320.37, 240.61, 40, 16, 0.3);
    expect_centre(process(h, boat_scene(big)), big, algorithm);
    assert_state(process(h, synth::water(cv::Size(kWidth, kHeight), 2)), GST_USV_POSE_STATE_LOST);

    gst_harness_set_src_caps_str(h, caps_string("BGR", 320, 240).c_str());
    // The track is reset with the caps: not seen in the new stream yet.
    assert_state(process(h, synth::water(cv::Size(320, 240), 3)), GST_USV_POSE_STATE_SEARCHING);
    const synth::Ellipse small = ellipse(100.6, 170.3, 30, 12, -0.7);
    const GstUsvPoseMeta m = process(h, boat_scene(small, 4, cv::Size(320, 240)));
    expect_centre(m, small, (std::string(algorithm) + " at 320x240").c_str());
    fail_unless(m.x < 320 && m.y < 240);
    gst_harness_teardown(h);
  }
}
GST_END_TEST;

static Suite *usvpose_control_suite(void) {
  Suite *s = suite_create("usvpose-control");
  TCase *tc = tcase_create("control");
  suite_add_tcase(s, tc);
  tcase_add_test(tc, test_out_of_range_properties_rejected);
  tcase_add_test(tc, test_roi_partly_outside_is_clamped);
  tcase_add_test(tc, test_roi_fully_outside_is_ignored);
  tcase_add_test(tc, test_navigation_drag_selects);
  tcase_add_test(tc, test_property_stress);
  tcase_add_test(tc, test_flush_resets_stream_state);
  tcase_add_test(tc, test_caps_change_midstream);
  return s;
}

GST_CHECK_MAIN(usvpose_control);
