// Reliability: what a frame can be. Tiny, odd and huge sizes in every
// format, padded strides, extreme content, format and size changes in the
// middle of a stream, and buffers that do not match their caps.
#include "rel_common.h"

using namespace rel;

namespace {

// Every message is a known warning of the element (LIBRARY/SETTINGS).
void expect_only_settings_warnings(const std::vector<Message> &msgs, GstElement *e,
                                   const char *what) {
  for (const Message &m : msgs) {
    fail_unless(m.type == GST_MESSAGE_WARNING, "%s: an error: %s", what, m.text.c_str());
    fail_unless(m.src == GST_OBJECT(e) && m.domain == GST_LIBRARY_ERROR &&
                    m.code == GST_LIBRARY_ERROR_SETTINGS,
                "%s: unexpected warning %s/%d: %s", what, g_quark_to_string(m.domain), m.code,
                m.text.c_str());
  }
}

}  // namespace

/* ---- tiny and odd sizes, every format, every output and view ---- */

GST_START_TEST(test_tiny_and_odd_sizes_every_format) {
  const cv::Size sizes[] = {{1, 1}, {2, 3}, {3, 2}, {1, 7}, {7, 1}, {5, 5}, {33, 17}, {641, 3}};
  TempDir dir;
  for (const cv::Size &size : sizes) {
    for (const char *format : kAllFormats) {
      // The overlay drawn into the pixels, and as a composition meta for a
      // downstream that blends them.
      for (const bool composition : {false, true}) {
        const std::string caps = caps_string(format, size.width, size.height);
        const std::string log = dir.file("tiny.jsonl");
        GstBus *bus = gst_bus_new();
        GstHarness *h = usvpose_harness(
            [&](GstElement *e) {
              gst_util_set_object_arg(G_OBJECT(e), "algorithm", "histogramming");
              set_roi(e, {0, 0, size.width, size.height});
              g_object_set(e, "post-messages", TRUE, "pose-log", log.c_str(), nullptr);
              gst_element_set_bus(e, bus);
            },
            caps);
        if (composition)
          gst_harness_add_propose_allocation_meta(h, GST_VIDEO_OVERLAY_COMPOSITION_META_API_TYPE,
                                                  nullptr);
        // Histogramming in each view, then thresholding in each view.
        const char *const steps[][2] = {{"histogramming", "frame"}, {"histogramming", "mask"},
                                        {"histogramming", "backprojection"},
                                        {"thresholding", "frame"},  {"thresholding", "mask"},
                                        {"thresholding", "backprojection"}};
        guint frames = 0;
        for (const auto &step : steps) {
          gst_util_set_object_arg(G_OBJECT(h->element), "algorithm", step[0]);
          gst_util_set_object_arg(G_OBJECT(h->element), "view", step[1]);
          GstBuffer *in = noise_buffer(caps, frames + 7);
          GST_BUFFER_PTS(in) = frames * kFrameDuration;
          const gsize in_size = gst_buffer_get_size(in);
          GstBuffer *out = push_pull(h, in);
          const std::string what = std::string(format) + " " + std::to_string(size.width) + "x" +
                                   std::to_string(size.height) + " " + step[0] + "/" + step[1];
          check_sane(out, size.width, size.height, what.c_str());
          fail_unless_equals_uint64(pose_of(out).frame, frames);
          fail_unless_equals_uint64(gst_buffer_get_size(out), in_size);
          gst_buffer_unref(out);
          ++frames;
        }
        auto msgs = pop_element_messages(bus, "usvpose");
        fail_unless_equals_int(msgs.size(), frames);
        unref_all(msgs);
        expect_only_settings_warnings(errors_and_warnings(bus), h->element, caps.c_str());
        gst_harness_teardown(h);
        release_bus(bus);
        fail_unless_equals_int(read_log(log).size(), frames);
      }
    }
  }
}
GST_END_TEST;

/* ---- padded strides: same pose, padding untouched ---- */

GST_START_TEST(test_padded_strides_every_format) {
  const cv::Size sizes[] = {{64, 48}, {33, 17}, {161, 121}};
  for (const cv::Size &size : sizes) {
    const synth::Ellipse e = ellipse(size.width * 0.45 + 0.3, size.height * 0.55 + 0.2,
                                     std::max(5.0, size.width / 8.0),
                                     std::max(3.0, size.width / 20.0), 0.4);
    const cv::Mat bgr = synth::scene(size, e, 3);
    for (const char *format : kAllFormats) {
      std::string caps;
      GstBuffer *tight = convert(bgr, format, caps);
      for (const char *view : {"frame", "mask"}) {
        // The tight buffer's pose is the reference.
        auto setup = [&](GstElement *el) {
          gst_util_set_object_arg(G_OBJECT(el), "view", view);
          g_object_set(el, "blur", 3, nullptr);
        };
        GstHarness *h = usvpose_harness(setup, caps);
        GstBuffer *ref_out = push_pull(h, gst_buffer_copy_deep(tight));
        const GstUsvPoseMeta ref = pose_of(ref_out);
        gst_buffer_unref(ref_out);
        gst_harness_teardown(h);

        for (int pad : {1, 13, 64}) {
          GstBuffer *padded = padded_copy(tight, caps, pad, 7);
          h = usvpose_harness(setup, caps);
          GstBuffer *out = push_pull(h, padded);
          const GstUsvPoseMeta m = pose_of(out);
          const std::string what = std::string(format) + " " + std::to_string(size.width) + "x" +
                                   std::to_string(size.height) + " pad " + std::to_string(pad) +
                                   " view " + view;
          check_sane(out, size.width, size.height, what.c_str());
          fail_unless_equals_int(m.state, ref.state);
          fail_unless(std::fabs(m.x - ref.x) < 1e-9 && std::fabs(m.y - ref.y) < 1e-9 &&
                          std::fabs(m.theta - ref.theta) < 1e-9,
                      "%s: (%f, %f, %f), tight (%f, %f, %f)", what.c_str(), m.x, m.y, m.theta,
                      ref.x, ref.y, ref.theta);
          fail_unless_equals_int(padding_damage(out), 0);
          gst_buffer_unref(out);
          gst_harness_teardown(h);
        }
      }
      gst_buffer_unref(tight);
    }
  }
}
GST_END_TEST;

/* ---- 8K ---- */

GST_START_TEST(test_8k_frames) {
  const cv::Size size(7680, 4320);
  const synth::Ellipse e = ellipse(5000.3, 1500.6, 160, 60, -0.6);
  const cv::Mat bgr = synth::scene(size, e, 11);
  TempDir dir;
  const std::string log = dir.file("8k.jsonl");

  // BGR, and I420 as a decoder would deliver it.
  GstHarness *h = usvpose_harness(
      [&](GstElement *el) {
        g_object_set(el, "post-messages", TRUE, "pose-log", log.c_str(), nullptr);
      },
      caps_string("BGR", size.width, size.height));
  gint64 t0 = g_get_monotonic_time();
  GstBuffer *out = push_pull(h, bgr_buffer(bgr, 0));
  g_print("8K BGR: %.2f s\n", (g_get_monotonic_time() - t0) / 1e6);
  check_sane(out, size.width, size.height, "8K BGR");
  GstUsvPoseMeta m = pose_of(out);
  assert_state(m, GST_USV_POSE_STATE_TRACKING);
  fail_unless(std::fabs(m.x - e.cx) < 1.0 && std::fabs(m.y - e.cy) < 1.0, "8K BGR (%f, %f)", m.x,
              m.y);
  gst_buffer_unref(out);

  cv::Mat i420;
  cv::cvtColor(bgr, i420, cv::COLOR_BGR2YUV_I420);
  gst_harness_set_src_caps_str(h, caps_string("I420", size.width, size.height).c_str());
  GstBuffer *buf = gst_buffer_new_allocate(nullptr, i420.total(), nullptr);
  gst_buffer_fill(buf, 0, i420.data, i420.total());
  GST_BUFFER_PTS(buf) = kFrameDuration;
  t0 = g_get_monotonic_time();
  out = push_pull(h, buf);
  g_print("8K I420: %.2f s\n", (g_get_monotonic_time() - t0) / 1e6);
  check_sane(out, size.width, size.height, "8K I420");
  m = pose_of(out);
  assert_state(m, GST_USV_POSE_STATE_TRACKING);
  fail_unless(std::fabs(m.x - e.cx) < 1.5 && std::fabs(m.y - e.cy) < 1.5, "8K I420 (%f, %f)", m.x,
              m.y);
  gst_buffer_unref(out);
  gst_harness_teardown(h);
  fail_unless_equals_int(read_log(log).size(), 2);
}
GST_END_TEST;

/* ---- extreme content ---- */

namespace {

struct Content {
  const char *name;
  cv::Mat bgr;
  std::vector<int> roi = {150, 110, 20, 20};  // for histogramming
};

std::vector<Content> extreme_content(const cv::Size &size) {
  std::vector<Content> out;
  out.push_back({"black", cv::Mat(size, CV_8UC3, cv::Scalar(0, 0, 0))});
  out.push_back({"white", cv::Mat(size, CV_8UC3, cv::Scalar(255, 255, 255))});
  out.push_back({"red", cv::Mat(size, CV_8UC3, cv::Scalar(0, 0, 255))});
  cv::Mat noise(size, CV_8UC3);
  cv::RNG rng(5);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
  out.push_back({"noise", noise});
  // A boat bigger than the frame: red everywhere but the corners.
  out.push_back({"boat filling the frame",
                 synth::scene(size, ellipse(size.width / 2.0 - 0.5, size.height / 2.0 - 0.5,
                                            size.width * 0.62, size.height * 0.62, 0.0),
                              2)});
  // A boat cut by the frame's edge.
  out.push_back({"boat cut by the edge",
                 synth::scene(size, ellipse(size.width - 10.0, size.height / 2.0, 40, 16, 0.0), 2),
                 {size.width - 20, size.height / 2 - 5, 15, 10}});
  return out;
}

}  // namespace

GST_START_TEST(test_extreme_content) {
  const cv::Size size(320, 240);
  const double cx = (size.width - 1) / 2.0, cy = (size.height - 1) / 2.0;
  for (const Content &c : extreme_content(size)) {
    for (const char *algorithm : {"thresholding", "histogramming"}) {
      for (const char *format : {"BGR", "I420"}) {
        GstBus *bus = gst_bus_new();
        std::string caps;
        GstBuffer *in = convert(c.bgr, format, caps);
        GstHarness *h = usvpose_harness(
            [&](GstElement *el) {
              gst_util_set_object_arg(G_OBJECT(el), "algorithm", algorithm);
              set_roi(el, c.roi);
              gst_element_set_bus(el, bus);
            },
            caps);
        std::vector<GstUsvPoseMeta> poses;
        for (int i = 0; i < 2; ++i) {
          GstBuffer *out = push_pull(h, gst_buffer_copy_deep(in));
          const std::string what = std::string(c.name) + " " + algorithm + " " + format;
          check_sane(out, size.width, size.height, what.c_str());
          poses.push_back(pose_of(out));
          gst_buffer_unref(out);
        }
        gst_buffer_unref(in);
        const auto msgs = errors_and_warnings(bus);
        const GstUsvPoseMeta &m = poses[1];
        g_print("%-22s %-14s %-4s: %s (%.2f, %.2f) %.1fx%.1f conf %.3f, %zu warnings\n", c.name,
                algorithm, format, state_name(m.state), m.x, m.y, m.width, m.height,
                m.confidence, msgs.size());
        const std::string name = c.name;
        const bool hist = g_str_equal(algorithm, "histogramming");
        if (name == "black" || name == "white") {
          // No saturation: nothing passes the gate.
          assert_state(m, hist ? GST_USV_POSE_STATE_IDLE : GST_USV_POSE_STATE_SEARCHING);
          fail_unless_equals_int(msgs.size(), hist ? 1 : 0);
          if (hist)
            expect_message(msgs[0], GST_MESSAGE_WARNING, GST_OBJECT(h->element),
                           GST_LIBRARY_ERROR, GST_LIBRARY_ERROR_SETTINGS,
                           "No pixel of the selection passes");
        } else if (name == "red" || name == "boat filling the frame") {
          // The whole frame (or nearly) is the blob: its centre is the frame's
          // (histogramming: within a pixel more, as findContours leaves out
          // the image's 1-pixel border).
          assert_state(m, GST_USV_POSE_STATE_TRACKING);
          fail_unless(std::fabs(m.x - cx) <= 1.0 && std::fabs(m.y - cy) <= 1.0,
                      "%s: centre (%f, %f)", c.name, m.x, m.y);
          // Thresholding's blob is the frame; CamShift's search area is
          // bounded by its window, so histogramming's can be smaller.
          if (!hist) fail_unless(m.width >= 0.9 * size.width, "%s: width %f", c.name, m.width);
          fail_unless_equals_int(msgs.size(), 0);
        } else if (name == "boat cut by the edge") {
          assert_state(m, GST_USV_POSE_STATE_TRACKING);
          fail_unless(m.x > size.width - 40 && m.x < size.width, "x %f", m.x);
          fail_unless(std::fabs(m.y - size.height / 2.0) < 1.0, "y %f", m.y);
        } else {
          // Noise: no boat, and after the 21x21 blur no red either. Never
          // tracking, in either frame: thresholding searches (never seen, so
          // not lost); histogramming's selection on noise gives no model
          // (idle, with the gate's warning) or a model that finds nothing
          // (searching). Sane (checked above), and only settings warnings.
          for (const GstUsvPoseMeta &p : poses) {
            if (hist)
              fail_unless(p.state == GST_USV_POSE_STATE_IDLE ||
                              p.state == GST_USV_POSE_STATE_SEARCHING,
                          "noise %s %s: %s", algorithm, format, state_name(p.state));
            else
              assert_state(p, GST_USV_POSE_STATE_SEARCHING);
          }
          expect_only_settings_warnings(msgs, h->element, c.name);
        }
        gst_harness_teardown(h);
        release_bus(bus);
      }
    }
  }
}
GST_END_TEST;

/* ---- format and size changes in the middle of a stream ---- */

GST_START_TEST(test_format_and_size_changes_midstream) {
  TempDir dir;
  const std::string log = dir.file("changes.jsonl");
  GstBus *bus = gst_bus_new();
  GstHarness *h = logging_harness(log, bus, cv::Size(kWidth, kHeight), [](GstElement *el) {
    gst_util_set_object_arg(G_OBJECT(el), "algorithm", "histogramming");
    set_roi(el, {150, 110, 20, 20});
    g_object_set(el, "post-messages", TRUE, nullptr);
  });
  struct Step {
    const char *format;
    int w, h;
  };
  const Step steps[] = {{"BGR", 320, 240}, {"I420", 641, 481}, {"RGBA", 1, 1}, {"NV12", 2, 3},
                        {"xRGB", 8, 8},    {"BGR", 7680, 2},   {"NV12", 321, 241},
                        {"BGR", 320, 240}};
  guint64 frame = 0;
  for (const Step &s : steps) {
    const cv::Size size(s.w, s.h);
    const synth::Ellipse e = ellipse(s.w * 0.5, s.h * 0.5, std::max(1.0, s.w / 16.0),
                                     std::max(1.0, s.w / 40.0), 0.2);
    const cv::Mat bgr = synth::scene(size, e, guint(frame));
    std::string caps;
    GstBuffer *in = convert(bgr, s.format, caps);
    gst_harness_set_src_caps_str(h, caps.c_str());
    for (int i = 0; i < 2; ++i) {
      GstBuffer *b = gst_buffer_copy_deep(in);
      GST_BUFFER_PTS(b) = frame * kFrameDuration;
      GstBuffer *out = push_pull(h, b);
      const std::string what = caps;
      check_sane(out, s.w, s.h, what.c_str());
      const GstUsvPoseMeta m = pose_of(out);
      fail_unless_equals_uint64(m.frame, frame);
      // The first frame after the change starts a new stream: never "lost".
      if (i == 0) fail_if(m.state == GST_USV_POSE_STATE_LOST, "%s: lost", caps.c_str());
      if (s.h >= 240) assert_state(m, GST_USV_POSE_STATE_TRACKING);
      gst_buffer_unref(out);
      ++frame;
    }
    gst_buffer_unref(in);
  }
  auto msgs = pop_element_messages(bus, "usvpose");
  fail_unless_equals_int(msgs.size(), frame);
  unref_all(msgs);
  expect_only_settings_warnings(errors_and_warnings(bus), h->element, "caps changes");
  gst_harness_teardown(h);
  release_bus(bus);
  const auto lines = read_log(log);
  fail_unless_equals_int(lines.size(), frame);
  for (size_t i = 0; i < lines.size(); ++i) fail_unless_equals_uint64(lines[i].frame, i);
}
GST_END_TEST;

GST_START_TEST(test_format_change_same_size_leaves_old_buffer_alone) {
  // A BGR frame is analysed in place, without a copy. A frame of another
  // format and the same size after it must not be converted into the memory
  // of that earlier BGR buffer (still held here, as a queue downstream would).
  const cv::Size size(160, 120);
  const synth::Ellipse e = ellipse(80.3, 60.6, 20, 8, 0.3);
  const cv::Mat bgr = synth::scene(size, e, 1);
  for (const char *format : kAllFormats) {
    if (g_str_equal(format, "BGR")) continue;
    GstHarness *h = usvpose_harness([](GstElement *el) {
      gst_util_set_object_arg(G_OBJECT(el), "overlay", "0");
    }, caps_string("BGR", size.width, size.height));
    GstBuffer *first = push_pull(h, bgr_buffer(bgr, 0));
    assert_state(pose_of(first), GST_USV_POSE_STATE_TRACKING);
    const std::vector<guint8> before = bytes_of(first);

    std::string caps;
    GstBuffer *in = convert(bgr, format, caps);
    gst_harness_set_src_caps_str(h, caps.c_str());
    GstBuffer *out = push_pull(h, in);
    check_sane(out, size.width, size.height, format);
    assert_state(pose_of(out), GST_USV_POSE_STATE_TRACKING);
    fail_unless(bytes_of(first) == before, "BGR -> %s: the earlier BGR buffer was overwritten",
                format);
    gst_buffer_unref(out);
    gst_buffer_unref(first);
    gst_harness_teardown(h);
  }
}
GST_END_TEST;

/* ---- buffers that don't match their caps ---- */

GST_START_TEST(test_buffer_smaller_than_caps) {
  // A buffer too small for its caps is not a frame: GstVideoFilter can't map
  // it, warns, and passes it on untouched, without a pose; the stream goes on.
  TempDir dir;
  const std::string log = dir.file("short.jsonl");
  GstBus *bus = gst_bus_new();
  const cv::Size size(64, 48);
  GstHarness *h = logging_harness(log, bus, size);
  GstBuffer *out = push_scene(h, size, 0, 1);
  fail_unless_equals_uint64(pose_of(out).frame, 0);
  gst_buffer_unref(out);

  GstBuffer *short_buf = gst_buffer_new_allocate(nullptr, 64 * 48 * 3 - 1, nullptr);
  gst_buffer_memset(short_buf, 0, 0x40, gst_buffer_get_size(short_buf));
  GST_BUFFER_PTS(short_buf) = kFrameDuration;
  out = push_pull(h, short_buf);
  fail_unless(gst_buffer_get_usv_pose_meta(out) == nullptr, "a pose on a buffer that isn't a frame");
  fail_unless_equals_uint64(gst_buffer_get_size(out), 64 * 48 * 3 - 1);
  gst_buffer_unref(out);
  const auto msgs = errors_and_warnings(bus);
  fail_unless_equals_int(msgs.size(), 1);
  expect_message(msgs[0], GST_MESSAGE_WARNING, GST_OBJECT(h->element), GST_CORE_ERROR,
                 GST_CORE_ERROR_NOT_IMPLEMENTED, "");
  fail_unless(msgs[0].debug.find("invalid video buffer received") != std::string::npos);

  // An empty buffer likewise, then the stream goes on as frame 1.
  GstBuffer *empty = gst_buffer_new();
  GST_BUFFER_PTS(empty) = 2 * kFrameDuration;
  out = push_pull(h, empty);
  fail_unless(gst_buffer_get_usv_pose_meta(out) == nullptr);
  gst_buffer_unref(out);
  fail_unless_equals_int(errors_and_warnings(bus).size(), 1);
  out = push_scene(h, size, 3 * kFrameDuration, 1);
  fail_unless_equals_uint64(pose_of(out).frame, 1);
  gst_buffer_unref(out);

  // A larger buffer than needed is a frame (the tail is ignored).
  GstBuffer *big = gst_buffer_new_allocate(nullptr, 64 * 48 * 3 + 100, nullptr);
  gst_buffer_memset(big, 0, 0x40, gst_buffer_get_size(big));
  out = push_pull(h, big);
  fail_unless_equals_uint64(pose_of(out).frame, 2);
  gst_buffer_unref(out);
  fail_unless_equals_int(errors_and_warnings(bus).size(), 0);
  gst_harness_teardown(h);
  release_bus(bus);
  // Three frames, three lines.
  fail_unless_equals_int(read_log(log).size(), 3);
}
GST_END_TEST;

static Suite *reliability_frames_suite(void) {
  Suite *s = suite_create("usvpose-reliability-frames");
  TCase *tc = tcase_create("frames");
  tcase_set_timeout(tc, 300);
  suite_add_tcase(s, tc);
  tcase_add_test(tc, test_tiny_and_odd_sizes_every_format);
  tcase_add_test(tc, test_padded_strides_every_format);
  tcase_add_test(tc, test_8k_frames);
  tcase_add_test(tc, test_extreme_content);
  tcase_add_test(tc, test_format_and_size_changes_midstream);
  tcase_add_test(tc, test_format_change_same_size_leaves_old_buffer_alone);
  tcase_add_test(tc, test_buffer_smaller_than_caps);
  return s;
}

GST_CHECK_MAIN(reliability_frames);
