// Reliability: what a user can set. The roi outside the frame, empty or
// negative; every property at both ends of its range (and just past them);
// navigation events with absurd coordinates; properties changed from other
// threads at a high rate while buffers flow; state changes in a loop.
#include "rel_common.h"

#include <atomic>
#include <map>
#include <thread>

#include <gst/video/navigation.h>

using namespace rel;

namespace {

const cv::Size kSize(160, 120);

const synth::Ellipse kBoat = ellipse(80.3, 60.6, 20, 8, 0.3);

cv::Mat boat_frame(guint seed = 1) {
  return synth::scene(kSize, kBoat, seed);
}

// The warning `text` from the element, LIBRARY/SETTINGS, with `debug` in its
// debug string; and nothing else on the bus.
void expect_one_warning(GstBus *bus, GstElement *e, const char *text, const char *debug) {
  const auto msgs = errors_and_warnings(bus);
  fail_unless_equals_int(msgs.size(), 1);
  expect_message(msgs[0], GST_MESSAGE_WARNING, GST_OBJECT(e), GST_LIBRARY_ERROR,
                 GST_LIBRARY_ERROR_SETTINGS, text);
  fail_unless(msgs[0].debug.find(debug) != std::string::npos, "debug '%s' lacks '%s'",
              msgs[0].debug.c_str(), debug);
}

}  // namespace

/* ---- the roi ---- */

GST_START_TEST(test_roi_outside_partly_outside_extreme) {
  struct Case {
    std::vector<int> roi;
    const char *warning;  // nullptr: none
    const char *debug;    // in the warning's debug text
    GstUsvPoseState state;
    const char *then = nullptr;  // a second warning, after the first
  };
  const int M = G_MAXINT, m = G_MININT;
  const Case cases[] = {
      // Inside: no warning.
      {{70, 55, 20, 10}, nullptr, nullptr, GST_USV_POSE_STATE_TRACKING},
      // Wholly outside, on every side, and at the ends of the int range.
      {{160, 0, 10, 10}, "lies outside the frame; ignored", "does not overlap the 160x120 frame",
       GST_USV_POSE_STATE_IDLE},
      {{0, 120, 10, 10}, "lies outside the frame; ignored", "does not overlap", GST_USV_POSE_STATE_IDLE},
      {{-10, 0, 10, 10}, "lies outside the frame; ignored", "does not overlap", GST_USV_POSE_STATE_IDLE},
      {{0, -10, 10, 10}, "lies outside the frame; ignored", "does not overlap", GST_USV_POSE_STATE_IDLE},
      {{M, M, M, M}, "lies outside the frame; ignored", "does not overlap", GST_USV_POSE_STATE_IDLE},
      {{m, m, 1, 1}, "lies outside the frame; ignored", "does not overlap", GST_USV_POSE_STATE_IDLE},
      {{m, m, M, M}, "lies outside the frame; ignored", "does not overlap", GST_USV_POSE_STATE_IDLE},
      // Partly outside: clamped to what is inside.
      // (a corner of water: after equalization none of it passes the gate)
      {{150, 110, 40, 40}, "extends outside the frame; clamped", "clamped to <150, 110, 10, 10>",
       GST_USV_POSE_STATE_IDLE, "No pixel of the selection passes the saturation/value gate"},
      {{-10, -5, 90, 70}, "extends outside the frame; clamped", "clamped to <0, 0, 80, 65>",
       GST_USV_POSE_STATE_TRACKING},
      {{-5, -5, M, M}, "extends outside the frame; clamped", "clamped to <0, 0, 160, 120>",
       GST_USV_POSE_STATE_TRACKING},
      {{70, 55, M, M}, "extends outside the frame; clamped", "clamped to <70, 55, 90, 65>",
       GST_USV_POSE_STATE_TRACKING},
      {{-100, 55, M, 10}, "extends outside the frame; clamped", "clamped to <0, 55, 160, 10>",
       GST_USV_POSE_STATE_TRACKING},
      // INT_MIN + INT_MAX = -1: it ends left of the frame.
      {{m, 55, M, 10}, "lies outside the frame; ignored", "does not overlap", GST_USV_POSE_STATE_IDLE},
  };
  for (const Case &c : cases) {
    g_print("roi %s\n", roi_string(c.roi).c_str());
    GstBus *bus = gst_bus_new();
    GstHarness *h = usvpose_harness(
        [&](GstElement *el) {
          gst_util_set_object_arg(G_OBJECT(el), "algorithm", "histogramming");
          set_roi(el, c.roi);
          gst_element_set_bus(el, bus);
        },
        caps_string("BGR", kSize.width, kSize.height));
    fail_unless(get_roi(h->element) == c.roi, "the property keeps what was set");
    GstBuffer *out = push_pull(h, bgr_buffer(boat_frame()));
    check_sane(out, kSize.width, kSize.height, roi_string(c.roi).c_str());
    const GstUsvPoseMeta pose = pose_of(out);
    gst_buffer_unref(out);
    const auto msgs = errors_and_warnings(bus);
    fail_unless_equals_int(msgs.size(), !c.warning ? 0 : c.then ? 2 : 1);
    if (c.warning) {
      expect_message(msgs[0], GST_MESSAGE_WARNING, GST_OBJECT(h->element), GST_LIBRARY_ERROR,
                     GST_LIBRARY_ERROR_SETTINGS, c.warning);
      fail_unless(msgs[0].debug.find(c.debug) != std::string::npos, "debug '%s' lacks '%s'",
                  msgs[0].debug.c_str(), c.debug);
    }
    if (c.then)
      expect_message(msgs[1], GST_MESSAGE_WARNING, GST_OBJECT(h->element), GST_LIBRARY_ERROR,
                     GST_LIBRARY_ERROR_SETTINGS, c.then);
    assert_state(pose, c.state);
    // Warned once, not per frame.
    out = push_pull(h, bgr_buffer(boat_frame(2)));
    gst_buffer_unref(out);
    fail_unless_equals_int(errors_and_warnings(bus).size(), 0);
    gst_harness_teardown(h);
    release_bus(bus);
  }
}
GST_END_TEST;

GST_START_TEST(test_roi_rejected_values_keep_the_old_one) {
  GstElement *e = new_usvpose();
  set_roi(e, {10, 20, 30, 40});
  const std::vector<std::vector<int>> bad = {
      {10, 10, 0, 5}, {10, 10, 5, 0}, {10, 10, -1, 5}, {10, 10, 5, -1},
      {0, 0, G_MININT, G_MININT}, {0, 0, 0, 0}, {1}, {1, 2, 3}, {1, 2, 3, 4, 5}};
  for (const auto &roi : bad) {
    ASSERT_WARNING(set_roi(e, roi));
    fail_unless(get_roi(e) == std::vector<int>({10, 20, 30, 40}), "%s was taken",
                roi_string(roi).c_str());
  }
  // From a string as gst-launch gives it: the same rules.
  ASSERT_WARNING(gst_util_set_object_arg(G_OBJECT(e), "roi", "<1, 2, 0, 4>"));
  fail_unless(get_roi(e) == std::vector<int>({10, 20, 30, 40}));
  // Not integers, or not an array: such a string either does not
  // deserialize (what gst-launch and gst_util_set_object_arg do first), so
  // nothing reaches the element, or it does and the element refuses it with
  // a warning. (gst_util_set_object_arg itself leaks the GValue when the
  // string does not deserialize, in 1.22.)
  GParamSpec *pspec = g_object_class_find_property(G_OBJECT_GET_CLASS(e), "roi");
  for (const char *text : {"<1.5, 2, 3, 4>", "<a, b, c, d>", "garbage", "<1, 2, 3, 4", ""}) {
    GValue v = G_VALUE_INIT;
    g_value_init(&v, pspec->value_type);
    if (gst_value_deserialize_with_pspec(&v, text, pspec))
      ASSERT_WARNING(g_object_set_property(G_OBJECT(e), "roi", &v));
    g_value_unset(&v);
  }
  fail_unless(get_roi(e) == std::vector<int>({10, 20, 30, 40}));
  gst_util_set_object_arg(G_OBJECT(e), "roi", "<5, 6, 7, 8>");
  fail_unless(get_roi(e) == std::vector<int>({5, 6, 7, 8}));
  gst_util_set_object_arg(G_OBJECT(e), "roi", "<>");
  fail_unless(get_roi(e).empty());
  gst_object_unref(e);
}
GST_END_TEST;

GST_START_TEST(test_roi_nested_and_typed_strings) {
  // What gst-launch does with roi=STRING: deserialize against the property's
  // spec, then set. Nested arrays and lists (<<1>>, <{1,2}>) made GStreamer
  // 1.22 crash in the deserializer when the roi's spec named an int element
  // type; typed values (<(string)a>) raised a critical. Now each is either
  // not parsed (nothing set) or parsed and refused by the element with a
  // warning; the old roi stays. (Not "<<" or "<{1": on an unterminated
  // nested array or list GStreamer 1.22's deserializer leaks the inner
  // value, whatever the property.)
  GstElement *e = new_usvpose();
  set_roi(e, {10, 20, 30, 40});
  GParamSpec *pspec = g_object_class_find_property(G_OBJECT_GET_CLASS(e), "roi");
  const std::vector<std::string> texts = {
      "<<1>>", "<<1>", "<1, <2>>", "<{1,2}>", "<[1,2], 3, 4, 5>", "<(string)a, 2, 3, 4>",
      "<(double)1, 2, 3, 4>", "<1.5, 2, 3, 4>", "<99999999999, 1, 1, 1>", "<(GstCaps)x>"};
  for (const std::string &ts : texts) {
    const char *text = ts.c_str();
    GValue v = G_VALUE_INIT;
    g_value_init(&v, pspec->value_type);
    if (gst_value_deserialize_with_pspec(&v, text, pspec)) {
      g_print("roi=%s parses; refused by the element\n", text);
      ASSERT_WARNING(g_object_set_property(G_OBJECT(e), "roi", &v));
    } else {
      g_print("roi=%s does not parse\n", text);
    }
    g_value_unset(&v);
    fail_unless(get_roi(e) == std::vector<int>({10, 20, 30, 40}), "roi=%s changed the roi", text);
  }
  gst_object_unref(e);

  // And through gst_parse_launch, as gst-launch-1.0 runs it.
  GstElement *p = nullptr;
  ASSERT_WARNING(p = gst_parse_launch("fakesrc ! usvpose name=u roi=<<1>> ! fakesink", nullptr));
  fail_unless(p != nullptr);
  GstElement *u = gst_bin_get_by_name(GST_BIN(p), "u");
  fail_unless(get_roi(u).empty());
  gst_object_unref(u);
  gst_object_unref(p);
}
GST_END_TEST;

GST_START_TEST(test_roi_changed_and_cleared_while_playing) {
  GstBus *bus = gst_bus_new();
  GstHarness *h = usvpose_harness(
      [&](GstElement *el) {
        gst_util_set_object_arg(G_OBJECT(el), "algorithm", "histogramming");
        gst_element_set_bus(el, bus);
      },
      caps_string("BGR", kSize.width, kSize.height));
  GstBuffer *out = push_pull(h, bgr_buffer(boat_frame()));
  assert_state(pose_of(out), GST_USV_POSE_STATE_IDLE);
  gst_buffer_unref(out);
  expect_one_warning(bus, h->element, "No selection: drag a box", "learns the boat's colours");
  set_roi(h->element, {75, 57, 10, 6});
  out = push_pull(h, bgr_buffer(boat_frame()));
  assert_state(pose_of(out), GST_USV_POSE_STATE_TRACKING);
  gst_buffer_unref(out);
  // Cleared: idle at once, and the user is told again.
  set_roi(h->element, {});
  out = push_pull(h, bgr_buffer(boat_frame()));
  assert_state(pose_of(out), GST_USV_POSE_STATE_IDLE);
  gst_buffer_unref(out);
  expect_one_warning(bus, h->element, "No selection: drag a box", "learns the boat's colours");
  // Moved outside while playing: ignored with a warning, no model.
  set_roi(h->element, {1000, 1000, 10, 10});
  out = push_pull(h, bgr_buffer(boat_frame()));
  assert_state(pose_of(out), GST_USV_POSE_STATE_IDLE);
  gst_buffer_unref(out);
  expect_one_warning(bus, h->element, "lies outside the frame; ignored", "<1000, 1000, 10, 10>");
  gst_harness_teardown(h);
  release_bus(bus);
}
GST_END_TEST;

/* ---- every property at both ends of its range ---- */

namespace {

struct Setting {
  std::string name, value;  // as gst_util_set_object_arg takes it
};

std::string double_string(double v) {
  char buf[G_ASCII_DTOSTR_BUF_SIZE];
  return g_ascii_dtostr(buf, sizeof buf, v);
}

// Every writable property of usvpose except pose-log and name/parent, at
// each end of its range (ints), each value (enums, booleans) or none/all
// (flags).
std::vector<Setting> extreme_settings(GstElement *e) {
  std::vector<Setting> out;
  guint n = 0;
  GParamSpec **specs = g_object_class_list_properties(G_OBJECT_GET_CLASS(e), &n);
  for (guint i = 0; i < n; ++i) {
    GParamSpec *p = specs[i];
    const std::string name = p->name;
    if (!(p->flags & G_PARAM_WRITABLE) || name == "name" || name == "parent" ||
        name == "pose-log" || name == "roi" || name == "target" || name == "camera-distortion")
      continue;  // the arrays: their parsing is tested in element-geometry
    if (G_IS_PARAM_SPEC_INT(p)) {
      const GParamSpecInt *ip = G_PARAM_SPEC_INT(p);
      int lo = ip->minimum, hi = ip->maximum;
      if (name == "blur" && hi % 2 == 0) --hi;  // the largest odd value
      out.push_back({name, std::to_string(lo)});
      out.push_back({name, std::to_string(hi)});
    } else if (G_IS_PARAM_SPEC_ENUM(p)) {
      GEnumClass *ec = G_PARAM_SPEC_ENUM(p)->enum_class;
      for (guint v = 0; v < ec->n_values; ++v) out.push_back({name, ec->values[v].value_nick});
    } else if (G_IS_PARAM_SPEC_FLAGS(p)) {
      GFlagsClass *fc = G_PARAM_SPEC_FLAGS(p)->flags_class;
      out.push_back({name, "0"});
      out.push_back({name, std::to_string(fc->mask)});
    } else if (G_IS_PARAM_SPEC_BOOLEAN(p)) {
      out.push_back({name, "false"});
      out.push_back({name, "true"});
    } else if (G_IS_PARAM_SPEC_DOUBLE(p)) {
      // The camera: each end, NaN (unknown) between. The element refuses
      // the open ends (pitch -90 and 90, hfov 0 and 180, altitude 0, heading 360)
      // itself: the values just inside them.
      const GParamSpecDouble *dp = G_PARAM_SPEC_DOUBLE(p);
      const bool open_low =
          name == "camera-pitch" || name == "camera-hfov" || name == "camera-altitude";
      const bool open_high =
          name == "camera-pitch" || name == "camera-hfov" || name == "camera-heading";
      const double lo = open_low ? std::nextafter(dp->minimum, dp->maximum) : dp->minimum;
      const double hi = open_high ? std::nextafter(dp->maximum, dp->minimum) : dp->maximum;
      out.push_back({name, double_string(lo)});
      out.push_back({name, "nan"});
      out.push_back({name, double_string(hi)});
    } else {
      fail("property %s of an unexpected type %s: add it to the matrix", p->name,
           g_type_name(G_PARAM_SPEC_VALUE_TYPE(p)));
    }
  }
  g_free(specs);
  return out;
}

std::string value_of(GstElement *e, const char *name) {
  GParamSpec *p = g_object_class_find_property(G_OBJECT_GET_CLASS(e), name);
  GValue v = G_VALUE_INIT;
  g_value_init(&v, G_PARAM_SPEC_VALUE_TYPE(p));
  g_object_get_property(G_OBJECT(e), name, &v);
  std::string s;
  if (G_VALUE_HOLDS_ENUM(&v)) {
    GEnumValue *ev = g_enum_get_value(G_PARAM_SPEC_ENUM(p)->enum_class, g_value_get_enum(&v));
    s = ev ? ev->value_nick : "?";
  } else if (G_VALUE_HOLDS_FLAGS(&v)) {
    s = std::to_string(g_value_get_flags(&v));
  } else if (G_VALUE_HOLDS_BOOLEAN(&v)) {
    s = g_value_get_boolean(&v) ? "true" : "false";
  } else if (G_VALUE_HOLDS_INT(&v)) {
    s = std::to_string(g_value_get_int(&v));
  } else if (G_VALUE_HOLDS_DOUBLE(&v)) {
    s = std::isnan(g_value_get_double(&v)) ? "nan" : double_string(g_value_get_double(&v));
  }
  g_value_unset(&v);
  return s;
}

// Runs three boat frames with every output on and `settings` applied;
// returns the last pose. Fails on any error or a non-settings warning.
GstUsvPoseMeta run_with(const std::vector<Setting> &settings, const char *algorithm,
                        const TempDir &dir) {
  const std::string log = dir.file("extreme.jsonl");
  GstBus *bus = gst_bus_new();
  GstHarness *h = usvpose_harness(
      [&](GstElement *el) {
        gst_util_set_object_arg(G_OBJECT(el), "algorithm", algorithm);
        set_roi(el, {75, 57, 10, 6});
        g_object_set(el, "post-messages", TRUE, "pose-log", log.c_str(), nullptr);
        for (const Setting &s : settings) {
          gst_util_set_object_arg(G_OBJECT(el), s.name.c_str(), s.value.c_str());
          fail_unless(value_of(el, s.name.c_str()) == s.value, "%s=%s not taken (%s)",
                      s.name.c_str(), s.value.c_str(), value_of(el, s.name.c_str()).c_str());
        }
        gst_element_set_bus(el, bus);
      },
      caps_string("BGR", kSize.width, kSize.height));
  GstUsvPoseMeta last{};
  for (guint i = 0; i < 3; ++i) {
    GstBuffer *out = push_pull(h, bgr_buffer(boat_frame(i), i * kFrameDuration));
    std::string what = algorithm;
    for (const Setting &s : settings) what += " " + s.name + "=" + s.value;
    check_sane(out, kSize.width, kSize.height, what.c_str());
    last = pose_of(out);
    fail_unless_equals_uint64(last.frame, i);
    gst_buffer_unref(out);
  }
  bool messages = true;
  for (const Setting &s : settings)
    if (s.name == "post-messages") messages = s.value == "true";
  // The pose messages (usvpose-state, on changes of state, is not counted).
  auto elements = pop_element_messages(bus, "usvpose");
  fail_unless_equals_int(elements.size(), messages ? 3 : 0);
  unref_all(elements);
  for (const Message &m : errors_and_warnings(bus))
    fail_unless(m.type == GST_MESSAGE_WARNING && m.domain == GST_LIBRARY_ERROR &&
                    m.code == GST_LIBRARY_ERROR_SETTINGS,
                "unexpected message: %s", m.text.c_str());
  gst_harness_teardown(h);
  release_bus(bus);
  fail_unless_equals_int(read_log(log).size(), 3);
  return last;
}

// The state after three frames with `s` (kBoat in every frame), and where it tracks, the pose on the
// boat. Settings that leave nothing to find: no pixel passes the gate
// (saturation-min=255: the boat's S is 218; saturation-max=0; value-max=0),
// blur=255 smears the boat over the 160x120 frame, and, with thresholding
// only (histogramming has no morphology), erode-size=255 or
// erode-iterations=100 erase every blob. Then thresholding searches (never
// seen), and histogramming's selection has no model (idle). Everything else
// tracks, within 1.5 px (dilate-size=255 makes the blob the whole frame:
// its centre, 1.4 px off) and 0.1 rad (orientation=rectangle snaps to
// 0.38 at this size). algorithm=hybrid needs some frames of evidence first:
// searching or tracking.
void expect_what_is_left(const GstUsvPoseMeta &m, const Setting &s, const char *algorithm) {
  const bool thresholding = s.name == "algorithm" ? s.value == "thresholding"
                                                  : g_str_equal(algorithm, "thresholding");
  const bool hybrid = s.name == "algorithm" ? s.value == "hybrid" : false;
  const bool nothing =
      (s.name == "saturation-min" && s.value == "255") ||
      ((s.name == "saturation-max" || s.name == "value-max") && s.value == "0") ||
      (s.name == "blur" && s.value == "255") ||
      (thresholding && ((s.name == "erode-size" && s.value == "255") ||
                        (s.name == "erode-iterations" && s.value == "100")));
  const std::string what = std::string(algorithm) + " " + s.name + "=" + s.value;
  if (nothing) {
    fail_unless(m.state == (thresholding ? GST_USV_POSE_STATE_SEARCHING : GST_USV_POSE_STATE_IDLE),
                "%s: %s, nothing to find", what.c_str(), state_name(m.state));
    return;
  }
  if (hybrid && m.state == GST_USV_POSE_STATE_SEARCHING) return;
  fail_unless(m.state == GST_USV_POSE_STATE_TRACKING, "%s: %s, the boat in view", what.c_str(),
              state_name(m.state));
  fail_unless(std::hypot(m.x - kBoat.cx, m.y - kBoat.cy) <= 1.5 &&
                  axis_error(m.theta, kBoat.angle) <= 0.1,
              "%s: (%.2f, %.2f, %.3f), the boat at (%.1f, %.1f, %.1f)", what.c_str(), m.x, m.y,
              m.theta, kBoat.cx, kBoat.cy, kBoat.angle);
}

}  // namespace

GST_START_TEST(test_every_property_at_both_ends) {
  TempDir dir;
  GstElement *probe = new_usvpose();
  const std::vector<Setting> all = extreme_settings(probe);
  gst_object_unref(probe);
  fail_unless(all.size() >= 40, "only %zu settings", all.size());
  std::vector<Setting> lows, highs;
  for (const char *algorithm : {"thresholding", "histogramming"}) {
    for (const Setting &s : all) {
      const gint64 t0 = g_get_monotonic_time();
      const GstUsvPoseMeta m = run_with({s}, algorithm, dir);
      g_print("%-14s %s=%s: %s (%.2f, %.2f, %.3f) (%.1f ms)\n", algorithm, s.name.c_str(),
              s.value.c_str(), state_name(m.state), m.x, m.y, m.theta,
              (g_get_monotonic_time() - t0) / 1000.0);
      expect_what_is_left(m, s, algorithm);
    }
  }
  // Everything at its lowest, then at its highest, at once.
  std::map<std::string, std::vector<Setting>> by_name;
  for (const Setting &s : all) by_name[s.name].push_back(s);
  for (auto &[name, values] : by_name) {
    if (name == "algorithm") continue;
    lows.push_back(values.front());
    highs.push_back(values.back());
  }
  // Both leave nothing to find: at the lowest saturation-max and value-max
  // are 0; at the highest saturation-min is 255 (the boat's S is 218).
  for (const char *algorithm : {"thresholding", "histogramming"}) {
    const GstUsvPoseState none = g_str_equal(algorithm, "thresholding")
                                     ? GST_USV_POSE_STATE_SEARCHING
                                     : GST_USV_POSE_STATE_IDLE;
    assert_state(run_with(lows, algorithm, dir), none);
    assert_state(run_with(highs, algorithm, dir), none);
  }
}
GST_END_TEST;

GST_START_TEST(test_values_past_the_ends_rejected) {
  GstElement *e = new_usvpose();
  guint n = 0;
  GParamSpec **specs = g_object_class_list_properties(G_OBJECT_GET_CLASS(e), &n);
  int checked = 0;
  for (guint i = 0; i < n; ++i) {
    if (!G_IS_PARAM_SPEC_INT(specs[i])) continue;
    const GParamSpecInt *ip = G_PARAM_SPEC_INT(specs[i]);
    const char *name = specs[i]->name;
    const int before = std::stoi(value_of(e, name));
    for (gint64 bad : {gint64(ip->minimum) - 1, gint64(ip->maximum) + 1, gint64(G_MININT),
                       gint64(G_MAXINT)}) {
      if (bad < G_MININT || bad > G_MAXINT) continue;
      if (bad >= ip->minimum && bad <= ip->maximum) continue;
      ASSERT_WARNING(g_object_set(e, name, int(bad), nullptr));
      fail_unless_equals_int(std::stoi(value_of(e, name)), before);
      ++checked;
    }
  }
  g_free(specs);
  fail_unless(checked >= 36, "only %d values checked", checked);
  // Even blur values inside the range, too.
  for (int even : {2, 100, 254}) {
    ASSERT_WARNING(g_object_set(e, "blur", even, nullptr));
    fail_unless_equals_int(std::stoi(value_of(e, "blur")), 21);
  }
  // Enums and flags out of range (the algorithm keeps its default, hybrid).
  fail_unless(value_of(e, "algorithm") == "hybrid");
  ASSERT_WARNING(g_object_set(e, "algorithm", 7, nullptr));
  fail_unless(value_of(e, "algorithm") == "hybrid");
  ASSERT_WARNING(g_object_set(e, "algorithm", 3, nullptr));  // just past hybrid (2)
  fail_unless(value_of(e, "algorithm") == "hybrid");
  ASSERT_WARNING(g_object_set(e, "view", -1, nullptr));
  fail_unless(value_of(e, "view") == "frame");
  ASSERT_WARNING(g_object_set(e, "overlay", 0x100u, nullptr));
  fail_unless(value_of(e, "overlay") == "63");
  gst_object_unref(e);
}
GST_END_TEST;

GST_START_TEST(test_pose_log_changed_while_playing_rejected) {
  TempDir dir;
  const std::string log = dir.file("first.jsonl"), other = dir.file("second.jsonl");
  GstHarness *h = usvpose_harness(
      [&](GstElement *el) { g_object_set(el, "pose-log", log.c_str(), nullptr); },
      caps_string("BGR", kSize.width, kSize.height));
  GstBuffer *out = push_pull(h, bgr_buffer(boat_frame()));
  gst_buffer_unref(out);
  // The open log can't change under the stream: refused, the old name kept.
  ASSERT_WARNING(g_object_set(h->element, "pose-log", other.c_str(), nullptr));
  gchar *now = nullptr;
  g_object_get(h->element, "pose-log", &now, nullptr);
  fail_unless_equals_string(now, log.c_str());
  g_free(now);
  out = push_pull(h, bgr_buffer(boat_frame()));
  gst_buffer_unref(out);
  gst_harness_teardown(h);
  fail_unless_equals_int(read_log(log).size(), 2);
  fail_if(g_file_test(other.c_str(), G_FILE_TEST_EXISTS));
}
GST_END_TEST;

/* ---- navigation events with absurd coordinates ---- */

GST_START_TEST(test_navigation_absurd_coordinates) {
  GstHarness *h = usvpose_harness(
      [](GstElement *el) { gst_util_set_object_arg(G_OBJECT(el), "algorithm", "histogramming"); },
      caps_string("BGR", kSize.width, kSize.height));
  const double inf = INFINITY, nan = NAN;
  struct Case {
    double x0, y0, x1, y1;
    std::vector<int> roi;  // the selection it makes, <> for none
  };
  // Non-finite points select nothing; far-off ones are kept within +-1e9
  // (then clipped to the frame, with the usual warning, at the next frame).
  const Case cases[] = {
      {nan, nan, nan, nan, {}},
      {10, 10, nan, 50, {}},
      {nan, 10, 50, 50, {}},
      {10, 10, inf, inf, {}},
      {-inf, -inf, 10, 10, {}},
      {10, 10, 1e300, 1e300, {10, 10, 999999990, 999999990}},
      {-1e300, -1e300, 10, 10, {-1000000000, -1000000000, 1000000010, 1000000010}},
      {-1e300, 10, 1e300, 50, {-1000000000, 10, 2000000000, 40}},
      {1e10, 1e10, 1e10 + 100, 1e10 + 100, {}},  // one point after clamping: a click
      {20.5, 30.5, -1e-300, 1e-300, {-1, 0, 22, 31}},
  };
  for (const Case &c : cases) {
    fail_unless(gst_harness_push_upstream_event(
        h, gst_navigation_event_new_mouse_button_press(1, c.x0, c.y0,
                                                       GST_NAVIGATION_MODIFIER_NONE)));
    fail_unless(gst_harness_push_upstream_event(
        h, gst_navigation_event_new_mouse_button_release(1, c.x1, c.y1,
                                                         GST_NAVIGATION_MODIFIER_NONE)));
    const std::vector<int> roi = get_roi(h->element);
    g_print("drag (%g, %g) -> (%g, %g): roi %s\n", c.x0, c.y0, c.x1, c.y1,
            roi_string(roi).c_str());
    fail_unless(roi == c.roi, "drag (%g, %g) -> (%g, %g): roi %s, expected %s", c.x0, c.y0, c.x1,
                c.y1, roi_string(roi).c_str(), roi_string(c.roi).c_str());
    GstBuffer *out = push_pull(h, bgr_buffer(boat_frame()));
    check_sane(out, kSize.width, kSize.height, "after a drag");
    gst_buffer_unref(out);
    set_roi(h->element, {});
  }
  gst_harness_teardown(h);
}
GST_END_TEST;

/* ---- properties hammered from other threads while buffers flow ---- */

namespace {

struct Hammer {
  GstElement *e;
  std::atomic<bool> stop{false};
  std::atomic<guint64> sets{0};
};

void hammer(Hammer *hm, guint32 seed) {
  GRand *r = g_rand_new_with_seed(seed);
  GstElement *e = hm->e;
  const char *ints[][3] = {{"hue-min", "0", "179"},          {"hue-max", "0", "179"},
                           {"saturation-min", "0", "255"},   {"saturation-max", "0", "255"},
                           {"value-min", "0", "255"},        {"value-max", "0", "255"},
                           {"erode-size", "1", "9"},         {"erode-iterations", "0", "3"},
                           {"dilate-size", "1", "20"},       {"dilate-iterations", "0", "3"},
                           {"histogram-bins", "2", "180"}};
  const char *algorithms[] = {"thresholding", "histogramming"};
  const char *orientations[] = {"ellipse", "rectangle", "line", "pca"};
  const char *views[] = {"frame", "mask", "backprojection"};
  while (!hm->stop.load()) {
    switch (g_rand_int_range(r, 0, 11)) {
      case 0: case 1: case 2: {
        const auto &p = ints[g_rand_int_range(r, 0, G_N_ELEMENTS(ints))];
        g_object_set(e, p[0], g_rand_int_range(r, atoi(p[1]), atoi(p[2]) + 1), nullptr);
        break;
      }
      case 3: {
        const int b = g_rand_int_range(r, 0, 16);
        g_object_set(e, "blur", b == 0 ? 0 : 2 * b + 1, nullptr);
        break;
      }
      case 4:
        gst_util_set_object_arg(G_OBJECT(e), "algorithm", algorithms[g_rand_int_range(r, 0, 2)]);
        break;
      case 5:
        gst_util_set_object_arg(G_OBJECT(e), "orientation", orientations[g_rand_int_range(r, 0, 4)]);
        break;
      case 6:
        gst_util_set_object_arg(G_OBJECT(e), "view", views[g_rand_int_range(r, 0, 3)]);
        break;
      case 7:
        g_object_set(e, "overlay", guint(g_rand_int_range(r, 0, 32)), nullptr);
        break;
      case 8:
        g_object_set(e, "equalize", g_rand_boolean(r), "post-messages", g_rand_boolean(r), nullptr);
        break;
      case 9: {
        // Any roi with a positive size, often partly or wholly outside.
        const int x = g_rand_int_range(r, -200, 400), y = g_rand_int_range(r, -200, 300);
        if (g_rand_int_range(r, 0, 8) == 0)
          set_roi(e, {});
        else
          set_roi(e, {x, y, g_rand_int_range(r, 1, 300), g_rand_int_range(r, 1, 300)});
        break;
      }
      default: {
        // Reads of everything.
        gint i;
        gchar *s = nullptr;
        g_object_get(e, "hue-min", &i, "blur", &i, "pose-log", &s, nullptr);
        g_free(s);
        get_roi(e);
        break;
      }
    }
    hm->sets++;
  }
  g_rand_free(r);
}

}  // namespace

GST_START_TEST(test_properties_hammered_while_playing) {
  TempDir dir;
  const std::string log = dir.file("hammer.jsonl");
  GstBus *bus = gst_bus_new();
  GstHarness *h = logging_harness(log, bus, kSize);
  Hammer hm;
  hm.e = h->element;
  std::thread t1(hammer, &hm, 1u), t2(hammer, &hm, 2u);
  // Drags from a third thread, as a video window would send them.
  std::thread t3([&] {
    GRand *r = g_rand_new_with_seed(3);
    while (!hm.stop.load()) {
      gst_harness_push_upstream_event(
          h, gst_navigation_event_new_mouse_button_press(1, g_rand_double_range(r, -50, 200),
                                                         g_rand_double_range(r, -50, 150),
                                                         GST_NAVIGATION_MODIFIER_NONE));
      gst_harness_push_upstream_event(
          h, gst_navigation_event_new_mouse_button_release(1, g_rand_double_range(r, -50, 200),
                                                           g_rand_double_range(r, -50, 150),
                                                           GST_NAVIGATION_MODIFIER_NONE));
      g_usleep(200);
    }
    g_rand_free(r);
  });

  const guint n = 300;
  guint64 last_message = 0;
  guint messages = 0;
  for (guint i = 0; i < n; ++i) {
    GstBuffer *out = push_pull(h, bgr_buffer(boat_frame(i), i * kFrameDuration));
    check_sane(out, kSize.width, kSize.height, "hammered");
    fail_unless_equals_uint64(pose_of(out).frame, i);
    gst_buffer_unref(out);
    // post-messages flips: the messages that come are in order, one per frame at most.
    // (Only the pose messages: usvpose-state comes whatever post-messages says.)
    for (GstMessage *msg : pop_element_messages(bus, "usvpose")) {
      guint64 f = 0;
      fail_unless(gst_structure_get_uint64(gst_message_get_structure(msg), "frame", &f));
      fail_unless(messages == 0 || f > last_message, "message for frame %" G_GUINT64_FORMAT
                  " after %" G_GUINT64_FORMAT, f, last_message);
      fail_unless(f <= i);
      last_message = f;
      ++messages;
      gst_message_unref(msg);
    }
  }
  hm.stop = true;
  t1.join();
  t2.join();
  t3.join();
  g_print("%" G_GUINT64_FORMAT " property operations during %u frames, %u messages\n",
          hm.sets.load(), n, messages);
  fail_unless(hm.sets.load() > n, "the hammer threads barely ran");
  for (const Message &m : errors_and_warnings(bus))
    fail_unless(m.type == GST_MESSAGE_WARNING && m.src == GST_OBJECT(h->element) &&
                    m.domain == GST_LIBRARY_ERROR && m.code == GST_LIBRARY_ERROR_SETTINGS,
                "unexpected message: %s", m.text.c_str());
  gst_harness_teardown(h);
  release_bus(bus);
  const auto lines = read_log(log);
  fail_unless_equals_int(lines.size(), n);
  for (guint i = 0; i < n; ++i) fail_unless_equals_uint64(lines[i].frame, i);
}
GST_END_TEST;

/* ---- state changes in a loop ---- */

namespace {

struct Counter {
  std::atomic<guint> buffers{0};
};

GstPadProbeReturn count_buffer(GstPad *, GstPadProbeInfo *, gpointer data) {
  static_cast<Counter *>(data)->buffers++;
  return GST_PAD_PROBE_OK;
}

void set_state_and_wait(GstElement *p, GstState s) {
  const GstStateChangeReturn r = gst_element_set_state(p, s);
  fail_if(r == GST_STATE_CHANGE_FAILURE, "-> %s failed", gst_element_state_get_name(s));
  GstState now = GST_STATE_VOID_PENDING;
  fail_unless_equals_int(gst_element_get_state(p, &now, nullptr, 30 * GST_SECOND),
                         GST_STATE_CHANGE_SUCCESS);
  fail_unless_equals_int(now, s);
}

void wait_for_buffers(Counter &c, guint at_least) {
  const gint64 deadline = g_get_monotonic_time() + 30 * G_USEC_PER_SEC;
  while (c.buffers.load() < at_least && g_get_monotonic_time() < deadline) g_usleep(1000);
  fail_unless(c.buffers.load() >= at_least, "only %u buffers", c.buffers.load());
}

}  // namespace

GST_START_TEST(test_state_loop_playing_paused_null) {
  TempDir dir;
  const std::string log = dir.file("loop.jsonl");
  const int fds_before = open_fds();
  GstElement *pipeline = launch(
      "videotestsrc pattern=smpte ! video/x-raw,format=BGR,width=160,height=120,framerate=30/1 ! "
      "usvpose name=pose post-messages=true pose-log=" + log + " ! fakesink name=sink sync=true");
  GstElement *pose = gst_bin_get_by_name(GST_BIN(pipeline), "pose");
  GstPad *sink = gst_element_get_static_pad(pose, "sink");
  Counter counter;
  gst_pad_add_probe(sink, GST_PAD_PROBE_TYPE_BUFFER, count_buffer, &counter, nullptr);
  gst_object_unref(sink);
  GstBus *bus = gst_element_get_bus(pipeline);

  for (int round = 0; round < 12; ++round) {
    counter.buffers = 0;
    set_state_and_wait(pipeline, GST_STATE_PLAYING);
    wait_for_buffers(counter, 2);
    set_state_and_wait(pipeline, GST_STATE_PAUSED);
    set_state_and_wait(pipeline, GST_STATE_PLAYING);
    wait_for_buffers(counter, counter.buffers.load() + 2);
    set_state_and_wait(pipeline, GST_STATE_PAUSED);
    if (round % 3 == 1) {
      set_state_and_wait(pipeline, GST_STATE_READY);
      counter.buffers = 0;  // the log restarts at the next start
      set_state_and_wait(pipeline, GST_STATE_PAUSED);
      set_state_and_wait(pipeline, GST_STATE_PLAYING);
      wait_for_buffers(counter, 2);
    }
    set_state_and_wait(pipeline, GST_STATE_NULL);
    // Stopped: the log holds exactly one line per buffer since the start,
    // numbered from 0.
    const auto lines = read_log(log);
    fail_unless_equals_int(lines.size(), counter.buffers.load());
    for (size_t i = 0; i < lines.size(); ++i) fail_unless_equals_uint64(lines[i].frame, i);
    for (const Message &m : errors_and_warnings(bus))
      fail("round %d: %s", round, m.text.c_str());
    gst_bus_set_flushing(bus, TRUE);  // drop the element messages
    gst_bus_set_flushing(bus, FALSE);
  }
  release_bus(bus);
  gst_object_unref(pose);
  gst_object_unref(pipeline);
  fail_unless_equals_int(open_fds(), fds_before);
}
GST_END_TEST;

GST_START_TEST(test_element_state_cycles_without_data) {
  TempDir dir;
  const std::string log = dir.file("cycle.jsonl");
  const int fds_before = open_fds();
  GstElement *e = new_usvpose();
  g_object_set(e, "pose-log", log.c_str(), nullptr);
  const GstState cycle[] = {GST_STATE_READY,   GST_STATE_PAUSED, GST_STATE_PLAYING,
                            GST_STATE_PAUSED,  GST_STATE_NULL,   GST_STATE_PLAYING,
                            GST_STATE_NULL,    GST_STATE_PAUSED, GST_STATE_READY,
                            GST_STATE_PLAYING, GST_STATE_READY,  GST_STATE_NULL};
  for (int round = 0; round < 50; ++round)
    for (GstState s : cycle) {
      fail_unless_equals_int(gst_element_set_state(e, s), GST_STATE_CHANGE_SUCCESS);
      if (s >= GST_STATE_PAUSED) fail_unless_equals_int(open_fds(), fds_before + 1);
      if (s <= GST_STATE_READY) fail_unless_equals_int(open_fds(), fds_before);
    }
  gst_object_unref(e);
  fail_unless_equals_int(read_lines(log).size(), 0);
  fail_unless_equals_int(open_fds(), fds_before);
}
GST_END_TEST;

static Suite *reliability_control_suite(void) {
  Suite *s = suite_create("usvpose-reliability-control");
  TCase *tc = tcase_create("control");
  tcase_set_timeout(tc, 300);
  suite_add_tcase(s, tc);
  tcase_add_test(tc, test_roi_outside_partly_outside_extreme);
  tcase_add_test(tc, test_roi_rejected_values_keep_the_old_one);
  tcase_add_test(tc, test_roi_nested_and_typed_strings);
  tcase_add_test(tc, test_roi_changed_and_cleared_while_playing);
  tcase_add_test(tc, test_every_property_at_both_ends);
  tcase_add_test(tc, test_values_past_the_ends_rejected);
  tcase_add_test(tc, test_pose_log_changed_while_playing_rejected);
  tcase_add_test(tc, test_navigation_absurd_coordinates);
  tcase_add_test(tc, test_properties_hammered_while_playing);
  tcase_add_test(tc, test_state_loop_playing_paused_null);
  tcase_add_test(tc, test_element_state_cycles_without_data);
  return s;
}

GST_CHECK_MAIN(reliability_control);
