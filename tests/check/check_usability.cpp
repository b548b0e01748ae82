// What a new user meets first: with silent=false every pose goes into
// last-message (gst-launch-1.0 -v prints it, like fakesink's and identity's),
// and histogramming without a selection says so once instead of staying
// idle without a word.
#include "check_common.h"

using namespace check;

namespace {

const cv::Size kSize(kWidth, kHeight);

struct Notified {
  int count = 0;
  std::vector<std::string> messages;  // last-message read in each notify
};

void on_last_message(GObject *object, GParamSpec *, gpointer data) {
  auto *n = static_cast<Notified *>(data);
  gchar *s = nullptr;
  g_object_get(object, "last-message", &s, nullptr);
  n->count++;
  n->messages.push_back(s ? s : "");
  g_free(s);
}

// The warnings on the bus whose message contains `text`; the others are
// dropped.
int warnings_with(GstBus *bus, const char *text) {
  int n = 0;
  for (GstMessage *msg : pop_all(bus, GST_MESSAGE_WARNING)) {
    GError *err = nullptr;
    gst_message_parse_warning(msg, &err, nullptr);
    g_print("warning: %s\n", err->message);
    n += strstr(err->message, text) != nullptr;
    g_error_free(err);
    gst_message_unref(msg);
  }
  return n;
}

}  // namespace

GST_START_TEST(test_silent_and_last_message_defaults) {
  GstElement *e = new_usvpose();
  gboolean silent = FALSE;
  static gchar unset[] = "unset";  // g_object_get overwrites it without freeing
  gchar *last = unset;
  g_object_get(e, "silent", &silent, "last-message", &last, nullptr);
  fail_unless(silent, "silent should default to true (fakesink's convention)");
  fail_unless(last == nullptr, "last-message before any frame: %s", last);
  GParamSpec *spec = g_object_class_find_property(G_OBJECT_GET_CLASS(e), "last-message");
  fail_unless(spec != nullptr && (spec->flags & G_PARAM_READABLE) &&
                  !(spec->flags & G_PARAM_WRITABLE),
              "last-message should be read-only");
  gst_object_unref(e);
}
GST_END_TEST;

GST_START_TEST(test_last_message_per_frame_when_not_silent) {
  for (const bool silent : {false, true}) {
    Notified notified;
    GstHarness *h = usvpose_harness([&](GstElement *e) {
      g_object_set(e, "silent", silent, nullptr);
      g_signal_connect(e, "notify::last-message", G_CALLBACK(on_last_message), &notified);
    });
    std::vector<GstUsvPoseMeta> metas;
    for (int i = 0; i < 3; ++i) {
      const cv::Mat frame = i == 0 ? synth::water(kSize, 1)
                                   : synth::scene(kSize, ellipse(300.4 + 9 * i, 220.7, 40, 16, 0.3),
                                                  guint(i));
      GstBuffer *out = push_pull(h, bgr_buffer(frame, i * kFrameDuration));
      metas.push_back(pose_of(out));
      gst_buffer_unref(out);
    }
    gchar *last = nullptr;
    g_object_get(h->element, "last-message", &last, nullptr);
    g_print("silent=%d: %d notifications, last-message %s\n", silent, notified.count,
            last ? last : "(null)");
    if (silent) {
      fail_unless_equals_int(notified.count, 0);
      fail_unless(last == nullptr);
    } else {
      // One notification per frame, each with that frame's pose log line.
      fail_unless_equals_int(notified.count, 3);
      for (int i = 0; i < 3; ++i) {
        const std::string &m = notified.messages[size_t(i)];
        const std::string head = "{\"frame\":" + std::to_string(i) + ",\"pts\":" +
                                 std::to_string(i * kFrameDuration) + ",\"state\":\"" +
                                 state_name(metas[size_t(i)].state) + "\"";
        fail_unless(m.rfind(head, 0) == 0, "frame %d: last-message %s", i, m.c_str());
        fail_unless(m.back() == '}', "frame %d: not one JSON object: %s", i, m.c_str());
      }
      assert_state(metas[2], GST_USV_POSE_STATE_TRACKING);
      fail_unless(strstr(last, "\"x\":") != nullptr && strstr(last, "\"x\":null") == nullptr);
      fail_unless_equals_string(last, notified.messages.back().c_str());
    }
    g_free(last);
    gst_harness_teardown(h);
  }
}
GST_END_TEST;

GST_START_TEST(test_histogramming_without_selection_warns_once) {
  const cv::Mat frame = synth::scene(kSize, ellipse(320.4, 240.6, 40, 16, 0.3), 3);
  // Without a selection: idle on every frame, one warning that says what to do.
  GstBus *bus = nullptr;
  GstHarness *h = usvpose_harness([&](GstElement *e) {
    gst_util_set_object_arg(G_OBJECT(e), "algorithm", "histogramming");
    bus = attach_bus(e);
  });
  int warned = 0;
  for (int i = 0; i < 5; ++i) {
    GstBuffer *out = push_pull(h, bgr_buffer(frame, i * kFrameDuration));
    assert_state(pose_of(out), GST_USV_POSE_STATE_IDLE);
    gst_buffer_unref(out);
    warned += warnings_with(bus, "No selection: drag a box in the video window or set roi");
  }
  fail_unless_equals_int(warned, 1);
  // A selection ends it: tracking, and no such warning.
  set_roi(h->element, {300, 230, 40, 20});
  GstBuffer *out = push_pull(h, bgr_buffer(frame, 5 * kFrameDuration));
  assert_state(pose_of(out), GST_USV_POSE_STATE_TRACKING);
  gst_buffer_unref(out);
  fail_unless_equals_int(warnings_with(bus, "No selection"), 0);
  gst_harness_teardown(h);
  release_bus(bus);

  // The other algorithms need no selection, and say nothing about one.
  for (const char *algorithm : {"thresholding", "hybrid"}) {
    h = usvpose_harness([&](GstElement *e) {
      gst_util_set_object_arg(G_OBJECT(e), "algorithm", algorithm);
      bus = attach_bus(e);
    });
    for (int i = 0; i < 3; ++i) gst_buffer_unref(push_pull(h, bgr_buffer(frame, i * kFrameDuration)));
    fail_unless_equals_int(warnings_with(bus, "No selection"), 0);
    gst_harness_teardown(h);
    release_bus(bus);
  }
}
GST_END_TEST;

static Suite *usvpose_usability_suite(void) {
  Suite *s = suite_create("usvpose-usability");
  TCase *tc = tcase_create("usability");
  suite_add_tcase(s, tc);
  tcase_add_test(tc, test_silent_and_last_message_defaults);
  tcase_add_test(tc, test_last_message_per_frame_when_not_silent);
  tcase_add_test(tc, test_histogramming_without_selection_warns_once);
  return s;
}

GST_CHECK_MAIN(usvpose_usability);
