// The element glue of the hybrid algorithm (the default): usvpose-state
// messages, DISCONT, the roi and a click as hints, and the reset on flush.
// The vision itself is tested in tests/core/test_hybrid.cpp.
#include "check_common.h"

using namespace check;

namespace {

constexpr int kW = 320, kH = 240;
constexpr double kTol = 1.5;
constexpr GstClockTime kDt = GST_SECOND / 30;

// The boat of frame i: 28 x 12 px, moving 3 px right and 1 px down a frame.
synth::Ellipse boat(int i) { return ellipse(80.3 + 3.0 * i, 110.6 + 1.0 * i, 14, 6, std::atan2(1.0, 3.0)); }

cv::Mat water_frame(int i) { return synth::water(cv::Size(kW, kH), guint(1000 + i)); }
cv::Mat boat_frame(int i, const synth::Ellipse &e) { return synth::scene(cv::Size(kW, kH), e, guint(1000 + i)); }
cv::Mat boat_frame(int i) { return boat_frame(i, boat(i)); }

GstVideoInfo video_info(GstVideoFormat format) {
  GstVideoInfo info;
  gst_video_info_set_format(&info, format, kW, kH);
  GST_VIDEO_INFO_FPS_N(&info) = 30;
  GST_VIDEO_INFO_FPS_D(&info) = 1;
  return info;
}

std::string caps_of(const GstVideoInfo &info) {
  GstCaps *caps = gst_video_info_to_caps(&info);
  gchar *s = gst_caps_to_string(caps);
  std::string out = s;
  g_free(s);
  gst_caps_unref(caps);
  return out;
}

// A buffer of `info`'s format holding `bgr` (I420 through OpenCV's BT.601
// conversion), with the given PTS.
GstBuffer *frame_buffer(const GstVideoInfo &info, const cv::Mat &bgr, GstClockTime pts) {
  GstBuffer *buf = gst_buffer_new_allocate(nullptr, GST_VIDEO_INFO_SIZE(&info), nullptr);
  GstVideoFrame frame;
  fail_unless(gst_video_frame_map(&frame, &info, buf, GST_MAP_WRITE));
  const auto copy_plane = [&](int plane, const cv::Mat &src, size_t row_bytes) {
    for (int y = 0; y < src.rows; ++y)
      memcpy(static_cast<guint8 *>(GST_VIDEO_FRAME_PLANE_DATA(&frame, plane)) +
                 size_t(y) * size_t(GST_VIDEO_FRAME_PLANE_STRIDE(&frame, plane)),
             src.ptr(y), row_bytes);
  };
  if (GST_VIDEO_INFO_FORMAT(&info) == GST_VIDEO_FORMAT_BGR) {
    copy_plane(0, bgr, size_t(kW) * 3);
  } else {
    fail_unless(GST_VIDEO_INFO_FORMAT(&info) == GST_VIDEO_FORMAT_I420);
    cv::Mat yuv;
    cv::cvtColor(bgr, yuv, cv::COLOR_BGR2YUV_I420);  // kH * 3 / 2 rows of kW
    const cv::Mat y = yuv.rowRange(0, kH);
    const cv::Mat u = yuv.rowRange(kH, kH + kH / 4).reshape(1, kH / 2);
    const cv::Mat v = yuv.rowRange(kH + kH / 4, kH + kH / 2).reshape(1, kH / 2);
    copy_plane(0, y, kW);
    copy_plane(1, u, kW / 2);
    copy_plane(2, v, kW / 2);
  }
  gst_video_frame_unmap(&frame);
  GST_BUFFER_PTS(buf) = pts;
  GST_BUFFER_DURATION(buf) = kDt;
  return buf;
}

// A harness around a default usvpose (hybrid), with its own bus.
struct Rig {
  GstHarness *h = nullptr;
  GstBus *bus = nullptr;
  GstVideoInfo info;

  explicit Rig(GstVideoFormat format = GST_VIDEO_FORMAT_BGR, bool post_messages = false) {
    GstElement *e = new_usvpose();
    g_object_set(e, "post-messages", post_messages, nullptr);
    bus = attach_bus(e);
    h = gst_harness_new_with_element(e, "sink", "src");
    gst_object_unref(e);
    info = video_info(format);
    gst_harness_set_src_caps_str(h, caps_of(info).c_str());
  }
  ~Rig() {
    gst_harness_teardown(h);
    release_bus(bus);
  }

  GstUsvPoseMeta push(const cv::Mat &bgr, GstClockTime pts, bool discont = false) {
    GstBuffer *buf = frame_buffer(info, bgr, pts);
    if (discont) GST_BUFFER_FLAG_SET(buf, GST_BUFFER_FLAG_DISCONT);
    GstBuffer *out = push_pull(h, buf);
    const GstUsvPoseMeta m = pose_of(out);
    gst_buffer_unref(out);
    return m;
  }
};

struct StateMessage {
  guint64 frame = 0, timestamp = 0;
  std::string old_state, new_state, reason;
};

// Everything queued on a bus, sorted out. (gst_bus_pop_filtered() drops
// the messages that do not match, so the bus is drained once, by hand.)
struct Drained {
  std::vector<StateMessage> states;  // usvpose-state, oldest first
  size_t poses = 0;                  // per-frame "usvpose" messages
  std::vector<std::string> warnings;
};

Drained drain(GstBus *bus) {
  Drained out;
  while (GstMessage *m = gst_bus_pop(bus)) {
    if (GST_MESSAGE_TYPE(m) == GST_MESSAGE_WARNING) {
      GError *err = nullptr;
      gchar *dbg = nullptr;
      gst_message_parse_warning(m, &err, &dbg);
      g_print("warning: %s (%s)\n", err->message, dbg ? dbg : "");
      out.warnings.push_back(err->message);
      g_error_free(err);
      g_free(dbg);
    } else if (GST_MESSAGE_TYPE(m) == GST_MESSAGE_ELEMENT) {
      const GstStructure *s = gst_message_get_structure(m);
      if (gst_structure_has_name(s, "usvpose")) {
        out.poses++;
      } else if (gst_structure_has_name(s, "usvpose-state")) {
        fail_unless(gst_structure_get_field_type(s, "frame") == G_TYPE_UINT64);
        fail_unless(gst_structure_get_field_type(s, "timestamp") == G_TYPE_UINT64);
        fail_unless(gst_structure_get_field_type(s, "old-state") == G_TYPE_STRING);
        fail_unless(gst_structure_get_field_type(s, "new-state") == G_TYPE_STRING);
        fail_unless(gst_structure_get_field_type(s, "reason") == G_TYPE_STRING);
        StateMessage sm;
        fail_unless(gst_structure_get_uint64(s, "frame", &sm.frame));
        fail_unless(gst_structure_get_uint64(s, "timestamp", &sm.timestamp));
        sm.old_state = gst_structure_get_string(s, "old-state");
        sm.new_state = gst_structure_get_string(s, "new-state");
        sm.reason = gst_structure_get_string(s, "reason");
        out.states.push_back(sm);
      }
    }
    gst_message_unref(m);
  }
  return out;
}

std::vector<StateMessage> state_messages(GstBus *bus) { return drain(bus).states; }

bool starts_with(const std::string &s, const char *prefix) { return s.rfind(prefix, 0) == 0; }

void expect_on(const GstUsvPoseMeta &m, const synth::Ellipse &e, const char *what) {
  assert_state(m, GST_USV_POSE_STATE_TRACKING);
  fail_unless(std::hypot(m.x - e.cx, m.y - e.cy) <= kTol, "%s: frame %" G_GUINT64_FORMAT
              ": centre (%.2f, %.2f), truth (%.2f, %.2f)", what, m.frame, m.x, m.y, e.cx, e.cy);
}

// Pushes boat frames first..last-1 (PTS i * kDt) until tracking; returns the
// frame it started tracking on (fails if it does not within `last`).
int acquire(Rig &r, int first, int last) {
  for (int i = first; i < last; ++i) {
    const GstUsvPoseMeta m = r.push(boat_frame(i), GstClockTime(i) * kDt);
    if (m.state == GST_USV_POSE_STATE_TRACKING) return i;
  }
  fail("not tracking after frame %d", last - 1);
  return -1;
}

}  // namespace

/* ---- the default algorithm ---- */

GST_START_TEST(test_default_algorithm_is_hybrid) {
  GstElement *e = new_usvpose();
  gint value = -1;
  g_object_get(e, "algorithm", &value, nullptr);
  GParamSpec *spec = g_object_class_find_property(G_OBJECT_GET_CLASS(e), "algorithm");
  fail_unless(spec != nullptr && G_IS_PARAM_SPEC_ENUM(spec));
  GEnumClass *klass = G_PARAM_SPEC_ENUM(spec)->enum_class;
  const GEnumValue *hybrid = g_enum_get_value_by_nick(klass, "hybrid");
  fail_unless(hybrid != nullptr, "no enum nick \"hybrid\"");
  fail_unless_equals_int(value, hybrid->value);
  fail_unless_equals_int(G_PARAM_SPEC_ENUM(spec)->default_value, hybrid->value);
  // The paper's algorithms are still there.
  fail_unless(g_enum_get_value_by_nick(klass, "thresholding") != nullptr);
  fail_unless(g_enum_get_value_by_nick(klass, "histogramming") != nullptr);
  // And set by nick, as gst-launch does.
  gst_util_set_object_arg(G_OBJECT(e), "algorithm", "thresholding");
  gst_util_set_object_arg(G_OBJECT(e), "algorithm", "hybrid");
  g_object_get(e, "algorithm", &value, nullptr);
  fail_unless_equals_int(value, hybrid->value);
  gst_object_unref(e);
}
GST_END_TEST;

/* ---- usvpose-state messages ---- */

GST_START_TEST(test_state_messages) {
  for (GstVideoFormat format : {GST_VIDEO_FORMAT_BGR, GST_VIDEO_FORMAT_I420}) {
    for (bool post : {true, false}) {
      const char *fmt = gst_video_format_to_string(format);
      g_print("state messages: %s, post-messages=%d\n", fmt, post);
      Rig r(format, post);
      constexpr int kBoat = 15, kGone = 10;
      std::vector<StateMessage> all;
      size_t poses = 0;
      std::vector<guint64> changed;  // frames whose state differs from the one before
      GstUsvPoseState prev = GST_USV_POSE_STATE_IDLE;
      for (int i = 0; i < kBoat + kGone; ++i) {
        const GstClockTime pts = GST_SECOND + GstClockTime(i) * kDt;  // not from 0
        const GstUsvPoseMeta m = r.push(i < kBoat ? boat_frame(i) : water_frame(i), pts);
        const Drained d = drain(r.bus);
        const std::vector<StateMessage> &now = d.states;
        poses += d.poses;
        fail_unless(d.warnings.empty());
        if (m.state != prev) {
          fail_unless_equals_int(now.size(), 1);
          fail_unless_equals_uint64(now[0].frame, m.frame);
          fail_unless_equals_uint64(now[0].timestamp, pts);
          fail_unless_equals_string(now[0].old_state.c_str(), state_name(prev));
          fail_unless_equals_string(now[0].new_state.c_str(), state_name(m.state));
          changed.push_back(m.frame);
        } else {
          fail_unless(now.empty(), "%s: frame %d: a state message without a change (%s -> %s)",
                      fmt, i, now.empty() ? "" : now[0].old_state.c_str(),
                      now.empty() ? "" : now[0].new_state.c_str());
        }
        if (i >= 5 && i < kBoat) expect_on(m, boat(i), fmt);
        prev = m.state;
        all.insert(all.end(), now.begin(), now.end());
      }
      for (const StateMessage &s : all)
        g_print("  frame %" G_GUINT64_FORMAT ": %s -> %s (%s)\n", s.frame, s.old_state.c_str(),
                s.new_state.c_str(), s.reason.c_str());
      fail_unless_equals_int(all.size(), 3);
      fail_unless_equals_uint64(all[0].frame, 0);
      fail_unless_equals_string(all[0].old_state.c_str(), "idle");
      fail_unless_equals_string(all[0].new_state.c_str(), "searching");
      fail_unless_equals_string(all[1].old_state.c_str(), "searching");
      fail_unless_equals_string(all[1].new_state.c_str(), "tracking");
      fail_unless_equals_string(all[1].reason.c_str(), "acquired");
      fail_unless(all[1].frame >= 1 && all[1].frame <= 5, "acquired on frame %" G_GUINT64_FORMAT,
                  all[1].frame);
      fail_unless_equals_string(all[2].old_state.c_str(), "tracking");
      fail_unless_equals_string(all[2].new_state.c_str(), "lost");
      fail_unless(starts_with(all[2].reason, "lost"), "reason \"%s\"", all[2].reason.c_str());
      fail_unless(all[2].frame >= kBoat && all[2].frame <= kBoat + 5,
                  "lost on frame %" G_GUINT64_FORMAT, all[2].frame);

      // The per-frame "usvpose" messages follow post-messages.
      fail_unless_equals_int(poses, post ? kBoat + kGone : 0);
    }
  }
}
GST_END_TEST;

/* ---- DISCONT ---- */

namespace {

void discont_run(bool discont) {
  Rig r;
  const int got = acquire(r, 0, 10);
  for (int i = got + 1; i < 15; ++i) expect_on(r.push(boat_frame(i), GstClockTime(i) * kDt), boat(i), "before");
  (void)state_messages(r.bus);

  // 700 ms later, flagged DISCONT, the boat where it was, and a second red
  // hull where constant velocity would have put the boat (63 px on, 21 px
  // down): the velocity is forgotten, so the track stays on the boat. (Without
  // the DISCONT flag the track goes to the second hull: the control below.)
  const GstClockTime jump = 14 * kDt + 700 * GST_MSECOND;
  synth::Ellipse decoy = boat(14);
  decoy.cx += 90.0 * 0.7;
  decoy.cy += 30.0 * 0.7;
  const auto frame = [&](int i, const synth::Ellipse &e) {
    cv::Mat f = boat_frame(i, e);
    synth::paint_ellipse(f, decoy, cv::Scalar(30, 30, 210));
    return f;
  };
  const GstUsvPoseMeta m = r.push(frame(15, boat(14)), jump, discont);
  g_print("DISCONT=%d: (%.2f, %.2f), boat (%.2f, %.2f), decoy (%.2f, %.2f)\n", discont, m.x, m.y,
          boat(14).cx, boat(14).cy, decoy.cx, decoy.cy);
  if (!discont) {
    fail_unless(std::hypot(m.x - decoy.cx, m.y - decoy.cy) <= kTol,
                "control: without DISCONT the track was expected on the decoy");
    return;
  }
  expect_on(m, boat(14), "the DISCONT buffer");
  fail_unless(state_messages(r.bus).empty(), "the DISCONT buffer changed the state");
  // And it goes on from there, at the boat's speed again.
  for (int i = 1; i <= 5; ++i) {
    const GstUsvPoseMeta n = r.push(frame(15 + i, boat(14 + i)), jump + GstClockTime(i) * kDt);
    expect_on(n, boat(14 + i), "after the DISCONT");
  }
  fail_unless(state_messages(r.bus).empty());
}

}  // namespace

GST_START_TEST(test_discont_keeps_the_track) { discont_run(true); }
GST_END_TEST;

// The control: the same frames without the flag.
GST_START_TEST(test_without_discont_the_track_follows_the_velocity) { discont_run(false); }
GST_END_TEST;

/* ---- the roi as a hint ---- */

GST_START_TEST(test_roi_loose_box_selects) {
  Rig r;
  const synth::Ellipse e = boat(0);
  // 3x the boat's box (84 x 36), off-centre.
  set_roi(r.h->element, {int(e.cx) - 30, int(e.cy) - 15, 84, 36});
  const GstUsvPoseMeta m = r.push(boat_frame(0), 0);
  expect_on(m, e, "the frame with the roi");
  const Drained d = drain(r.bus);
  const std::vector<StateMessage> &msgs = d.states;
  fail_unless_equals_int(msgs.size(), 1);
  fail_unless_equals_string(msgs[0].old_state.c_str(), "idle");
  fail_unless_equals_string(msgs[0].new_state.c_str(), "tracking");
  fail_unless_equals_string(msgs[0].reason.c_str(), "selection");
  fail_unless(m.confidence >= 0.5, "confidence %.3f", m.confidence);
  fail_unless(d.warnings.empty());
  for (int i = 1; i < 8; ++i) expect_on(r.push(boat_frame(i), GstClockTime(i) * kDt), boat(i), "after the roi");
}
GST_END_TEST;

GST_START_TEST(test_roi_on_water_warns) {
  Rig r;
  set_roi(r.h->element, {220, 170, 60, 40});  // the boat is near (80, 110)
  const GstUsvPoseMeta m = r.push(boat_frame(0), 0);
  assert_state(m, GST_USV_POSE_STATE_SEARCHING);
  const Drained d = drain(r.bus);
  fail_unless_equals_int(d.warnings.size(), 1);
  fail_unless(d.warnings[0].find("Nothing boat-like") != std::string::npos, "warning \"%s\"",
              d.warnings[0].c_str());
  fail_unless_equals_int(d.states.size(), 1);
  fail_unless_equals_string(d.states[0].old_state.c_str(), "idle");
  fail_unless_equals_string(d.states[0].new_state.c_str(), "searching");
  // The roi is used once: no more warnings, still searching on the next
  // frame (which holds no boat).
  assert_state(r.push(water_frame(1), kDt), GST_USV_POSE_STATE_SEARCHING);
  const Drained after = drain(r.bus);
  fail_unless(after.warnings.empty());
  fail_unless(after.states.empty());
}
GST_END_TEST;

/* ---- a click ---- */

GST_START_TEST(test_click_selects) {
  Rig r;
  assert_state(r.push(water_frame(0), 0), GST_USV_POSE_STATE_SEARCHING);
  (void)state_messages(r.bus);
  const synth::Ellipse e = boat(1);
  const double x = e.cx + 5.2, y = e.cy + 1.7;  // on the hull, off its centre
  fail_unless(gst_harness_push_upstream_event(
      r.h, gst_navigation_event_new_mouse_button_press(1, x, y, GST_NAVIGATION_MODIFIER_NONE)));
  fail_unless(gst_harness_push_upstream_event(
      r.h, gst_navigation_event_new_mouse_button_release(1, x, y, GST_NAVIGATION_MODIFIER_BUTTON1_MASK)));
  const std::vector<int> want = {int(std::floor(x)), int(std::floor(y)), 1, 1};
  fail_unless(get_roi(r.h->element) == want, "roi %s, expected %s",
              roi_string(get_roi(r.h->element)).c_str(), roi_string(want).c_str());
  const GstUsvPoseMeta m = r.push(boat_frame(1), kDt);
  expect_on(m, e, "after the click");
  const Drained d = drain(r.bus);
  const std::vector<StateMessage> &msgs = d.states;
  fail_unless_equals_int(msgs.size(), 1);
  fail_unless_equals_string(msgs[0].old_state.c_str(), "searching");
  fail_unless_equals_string(msgs[0].new_state.c_str(), "tracking");
  fail_unless_equals_string(msgs[0].reason.c_str(), "selection");
  fail_unless(d.warnings.empty());
  for (int i = 2; i < 6; ++i) expect_on(r.push(boat_frame(i), GstClockTime(i) * kDt), boat(i), "after the click");
}
GST_END_TEST;

/* ---- flush ---- */

GST_START_TEST(test_flush_restarts_the_track) {
  Rig r;
  acquire(r, 0, 10);
  (void)state_messages(r.bus);

  fail_unless(gst_harness_push_event(r.h, gst_event_new_flush_start()));
  fail_unless(gst_harness_push_event(r.h, gst_event_new_flush_stop(TRUE)));
  GstSegment segment;
  gst_segment_init(&segment, GST_FORMAT_TIME);
  fail_unless(gst_harness_push_event(r.h, gst_event_new_segment(&segment)));

  // From idle again: searching first (not tracking on from the old track,
  // not lost), then acquired anew ("acquired", not "re-acquired").
  const int base = 30;  // the boat elsewhere in the new stream
  const GstUsvPoseMeta m = r.push(boat_frame(base), 0);
  assert_state(m, GST_USV_POSE_STATE_SEARCHING);
  std::vector<StateMessage> msgs = state_messages(r.bus);
  fail_unless_equals_int(msgs.size(), 1);
  fail_unless_equals_string(msgs[0].old_state.c_str(), "idle");
  fail_unless_equals_string(msgs[0].new_state.c_str(), "searching");
  fail_unless_equals_uint64(msgs[0].timestamp, 0);

  int got = -1;
  for (int i = 1; i < 10 && got < 0; ++i) {
    const GstUsvPoseMeta n = r.push(boat_frame(base + i), GstClockTime(i) * kDt);
    if (n.state == GST_USV_POSE_STATE_TRACKING) {
      got = i;
      expect_on(n, boat(base + i), "after the flush");
    } else {
      assert_state(n, GST_USV_POSE_STATE_SEARCHING);
    }
  }
  fail_unless(got >= 1, "not acquired after the flush");
  msgs = state_messages(r.bus);
  fail_unless_equals_int(msgs.size(), 1);
  fail_unless_equals_string(msgs[0].new_state.c_str(), "tracking");
  fail_unless_equals_string(msgs[0].reason.c_str(), "acquired");
}
GST_END_TEST;

/* ---- a far boat ---- */

// The paper's smallest boat, about 80 px at 180 m (a 5 px radius), at
// 1920x1080 and through a real H.264 encoder at a drone link's bitrate: the
// search finds it with no selection and the track stays on it; the same
// stream without the boat is never tracked.
GST_START_TEST(test_a_far_boat_through_h264) {
  const cv::Size size(1920, 1080);
  constexpr int kFrames = 24;
  const auto far_boat = [](int i) { return ellipse(700.3 + 2.0 * i, 540.6 + 0.7 * i, 8.0, 3.2, 0.35); };
  fail_unless(std::fabs(synth::area(far_boat(0)) - 80.0) < 1.0);
  std::vector<cv::Mat> with, without;
  for (int i = 0; i < kFrames; ++i) {
    without.push_back(synth::water(size, guint(2000 + i)));
    with.push_back(without.back().clone());
    synth::paint_ellipse(with.back(), far_boat(i), cv::Scalar(30, 30, 210));
  }
  const std::string line = "appsrc name=src format=time caps=\"" +
                           caps_string("BGR", size.width, size.height) +
                           "\" ! videoconvert ! video/x-raw,format=I420 ! x264enc bitrate=2500 "
                           "speed-preset=ultrafast key-int-max=30 bframes=0 ! h264parse ! "
                           "avdec_h264 ! usvpose ! appsink name=out sync=false async=false";
  int first = -1, confident = 0;
  std::vector<std::vector<GstSample *>> got = run_pipeline(launch(line), with, {"out"});
  fail_unless_equals_uint64(got[0].size(), kFrames);
  for (int i = 0; i < kFrames; ++i) {
    const GstUsvPoseMeta m = pose_of(gst_sample_get_buffer(got[0][i]));
    if (first < 0 && m.state == GST_USV_POSE_STATE_TRACKING) first = i;
    if (first < 0) continue;
    expect_on(m, far_boat(i), "the far boat");
    confident += m.confidence >= 0.5;
  }
  g_print("far boat: tracked from frame %d, %d of %d frames at confidence >= 0.5\n", first,
          confident, kFrames - first);
  fail_unless(first >= 0 && first <= 4, "the far boat was first tracked in frame %d", first);
  fail_unless(confident >= kFrames - first - 6, "only %d frames at confidence >= 0.5", confident);
  for (GstSample *x : got[0]) gst_sample_unref(x);

  got = run_pipeline(launch(line), without, {"out"});
  fail_unless_equals_uint64(got[0].size(), kFrames);
  for (int i = 0; i < kFrames; ++i)
    assert_state(pose_of(gst_sample_get_buffer(got[0][i])), GST_USV_POSE_STATE_SEARCHING);
  for (GstSample *x : got[0]) gst_sample_unref(x);
}
GST_END_TEST;

static Suite *usvpose_hybrid_suite(void) {
  Suite *s = suite_create("usvpose-hybrid");
  TCase *tc = tcase_create("hybrid");
  suite_add_tcase(s, tc);
  tcase_add_test(tc, test_default_algorithm_is_hybrid);
  tcase_add_test(tc, test_state_messages);
  tcase_add_test(tc, test_discont_keeps_the_track);
  tcase_add_test(tc, test_without_discont_the_track_follows_the_velocity);
  tcase_add_test(tc, test_roi_loose_box_selects);
  tcase_add_test(tc, test_roi_on_water_warns);
  tcase_add_test(tc, test_click_selects);
  tcase_add_test(tc, test_flush_restarts_the_track);
  tcase_add_test(tc, test_a_far_boat_through_h264);
  return s;
}

GST_CHECK_MAIN(usvpose_hybrid);
