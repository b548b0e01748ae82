// Reliability: what a stream can do. Flushes and seeks in the middle, GAP
// events and gap buffers, DISCONT, timestamps missing or going backwards,
// caps the element can't take, and H.264 files that are truncated,
// corrupted or not H.264 at all.
#include "rel_common.h"

#include <mutex>

#include <gst/app/gstappsrc.h>

using namespace rel;

namespace {

const cv::Size kSize(160, 120);

GstBuffer *frame(guint i, GstClockTime pts, bool boat = true) {
  const cv::Mat bgr = boat ? synth::scene(kSize, ellipse(80.3, 60.6, 20, 8, 0.3), i)
                           : synth::water(kSize, i);
  GstBuffer *b = bgr_buffer(bgr, pts);
  if (!GST_CLOCK_TIME_IS_VALID(pts)) GST_BUFFER_DURATION(b) = GST_CLOCK_TIME_NONE;
  return b;
}

// With a message per frame as well.
GstHarness *stream_harness(const std::string &log, GstBus *bus) {
  return logging_harness(log, bus, kSize,
                         [](GstElement *el) { g_object_set(el, "post-messages", TRUE, nullptr); });
}

void push_segment(GstHarness *h, GstClockTime start = 0) {
  GstSegment segment;
  gst_segment_init(&segment, GST_FORMAT_TIME);
  segment.start = start;
  segment.time = start;
  segment.position = start;
  fail_unless(gst_harness_push_event(h, gst_event_new_segment(&segment)));
}

// Sends a caps event straight to `pad`; returns whether it was accepted.
bool send_caps(GstPad *pad, const char *caps) {
  GstCaps *c = gst_caps_from_string(caps);
  const bool ok = gst_pad_send_event(pad, gst_event_new_caps(c));
  gst_caps_unref(c);
  return ok;
}

guint64 field(const GstStructure *s, const char *name) {
  guint64 v = 0;
  fail_unless(gst_structure_get_uint64(s, name, &v), "no %s", name);
  return v;
}

}  // namespace

/* ---- flush in the middle ---- */

GST_START_TEST(test_flush_mid_stream) {
  TempDir dir;
  const std::string log = dir.file("flush.jsonl");
  GstHarness *h = stream_harness(log, nullptr);
  for (guint i = 0; i < 4; ++i) gst_buffer_unref(push_pull(h, frame(i, i * kFrameDuration)));

  fail_unless(gst_harness_push_event(h, gst_event_new_flush_start()));
  // While flushing nothing is analysed or logged.
  fail_unless_equals_int(gst_harness_push(h, frame(4, 4 * kFrameDuration)), GST_FLOW_FLUSHING);
  fail_unless_equals_int(read_log(log).size(), 4);
  fail_unless(gst_harness_push_event(h, gst_event_new_flush_stop(TRUE)));
  push_segment(h);
  // The stream starts over (searching, not lost) and the frame count goes on.
  GstBuffer *out = push_pull(h, frame(5, 0, false));
  const GstUsvPoseMeta m = pose_of(out);
  assert_state(m, GST_USV_POSE_STATE_SEARCHING);
  fail_unless_equals_uint64(m.frame, 4);
  gst_buffer_unref(out);
  for (guint i = 1; i < 4; ++i) gst_buffer_unref(push_pull(h, frame(5 + i, i * kFrameDuration)));
  gst_harness_teardown(h);
  const auto lines = read_log(log);
  fail_unless_equals_int(lines.size(), 8);
  for (guint i = 0; i < 8; ++i) fail_unless_equals_uint64(lines[i].frame, i);
  fail_unless_equals_uint64(*lines[4].pts, 0);  // the pts restarted with the new segment
}
GST_END_TEST;

/* ---- seeks in a real pipeline ---- */

namespace {

struct Seen {
  std::mutex lock;
  std::vector<GstClockTime> pts;
};

GstPadProbeReturn record_pts(GstPad *, GstPadProbeInfo *info, gpointer data) {
  auto *s = static_cast<Seen *>(data);
  std::lock_guard<std::mutex> g(s->lock);
  s->pts.push_back(GST_BUFFER_PTS(GST_PAD_PROBE_INFO_BUFFER(info)));
  return GST_PAD_PROBE_OK;
}

size_t seen_count(Seen &s) {
  std::lock_guard<std::mutex> g(s.lock);
  return s.pts.size();
}

bool seen_pts_at_least(Seen &s, GstClockTime t) {
  std::lock_guard<std::mutex> g(s.lock);
  return !s.pts.empty() && GST_CLOCK_TIME_IS_VALID(s.pts.back()) && s.pts.back() >= t;
}

}  // namespace

GST_START_TEST(test_seek_forward_and_back_while_playing) {
  TempDir dir;
  const std::string log = dir.file("seek.jsonl");
  GstElement *pipeline = launch(
      "videotestsrc pattern=ball foreground-color=0xffd21e1e background-color=0xff235f96 ! "
      "video/x-raw,format=BGR,width=160,height=120,framerate=30/1 ! "
      "usvpose name=pose post-messages=true pose-log=" + log + " ! fakesink sync=false");
  GstElement *pose = gst_bin_get_by_name(GST_BIN(pipeline), "pose");
  GstPad *sink = gst_element_get_static_pad(pose, "sink");
  Seen seen;
  gst_pad_add_probe(sink, GST_PAD_PROBE_TYPE_BUFFER, record_pts, &seen, nullptr);
  gst_object_unref(sink);
  GstBus *bus = gst_element_get_bus(pipeline);

  fail_unless(gst_element_set_state(pipeline, GST_STATE_PAUSED) != GST_STATE_CHANGE_FAILURE);
  fail_unless_equals_int(gst_element_get_state(pipeline, nullptr, nullptr, 30 * GST_SECOND),
                         GST_STATE_CHANGE_SUCCESS);
  // Forward to [20 s, 30 s), then play.
  fail_unless(gst_element_seek(pipeline, 1.0, GST_FORMAT_TIME,
                               GstSeekFlags(GST_SEEK_FLAG_FLUSH | GST_SEEK_FLAG_ACCURATE),
                               GST_SEEK_TYPE_SET, 20 * GST_SECOND, GST_SEEK_TYPE_SET,
                               30 * GST_SECOND));
  fail_unless_equals_int(gst_element_get_state(pipeline, nullptr, nullptr, 30 * GST_SECOND),
                         GST_STATE_CHANGE_SUCCESS);
  fail_unless(gst_element_set_state(pipeline, GST_STATE_PLAYING) != GST_STATE_CHANGE_FAILURE);
  const gint64 deadline = g_get_monotonic_time() + 30 * G_USEC_PER_SEC;
  while (!seen_pts_at_least(seen, 25 * GST_SECOND) && g_get_monotonic_time() < deadline)
    g_usleep(1000);
  fail_unless(seen_pts_at_least(seen, 25 * GST_SECOND), "never got to 25 s");
  // Back to [1 s, 2 s) while playing; EOS at its end.
  fail_unless(gst_element_seek(pipeline, 1.0, GST_FORMAT_TIME,
                               GstSeekFlags(GST_SEEK_FLAG_FLUSH | GST_SEEK_FLAG_ACCURATE),
                               GST_SEEK_TYPE_SET, 1 * GST_SECOND, GST_SEEK_TYPE_SET,
                               2 * GST_SECOND));
  bool eos = false;
  const auto msgs = run_to_end(pipeline, eos);
  fail_unless(eos, "no EOS after the seeks");
  fail_unless_equals_int(msgs.size(), 0);
  gst_element_set_state(pipeline, GST_STATE_NULL);

  // One line per buffer the element got, in order, with its pts; the pts
  // went forward past 20 s and then back to 1 s.
  const auto lines = read_log(log);
  std::lock_guard<std::mutex> g(seen.lock);
  fail_unless_equals_int(lines.size(), seen.pts.size());
  bool back = false;
  for (size_t i = 0; i < lines.size(); ++i) {
    fail_unless_equals_uint64(lines[i].frame, i);
    fail_unless(lines[i].pts && *lines[i].pts == seen.pts[i]);
    if (i > 0 && seen.pts[i] < seen.pts[i - 1]) back = true;
  }
  fail_unless(back, "the pts never went back");
  fail_unless_equals_uint64(*lines.back().pts, gst_util_uint64_scale_int(59, GST_SECOND, 30));
  g_print("%zu buffers across two seeks\n", lines.size());
  release_bus(bus);
  gst_object_unref(pose);
  gst_object_unref(pipeline);
}
GST_END_TEST;

/* ---- GAP events and gap buffers ---- */

GST_START_TEST(test_gap_events_and_gap_buffers) {
  TempDir dir;
  const std::string log = dir.file("gap.jsonl");
  GstHarness *h = stream_harness(log, nullptr);
  gst_buffer_unref(push_pull(h, frame(0, 0)));
  // A GAP event: no frame, so no pose and no line; it goes on downstream.
  while (GstEvent *ev = gst_harness_try_pull_event(h)) gst_event_unref(ev);
  fail_unless(gst_harness_push_event(h, gst_event_new_gap(kFrameDuration, 5 * kFrameDuration)));
  bool gap = false;
  while (GstEvent *ev = gst_harness_try_pull_event(h)) {
    gap |= GST_EVENT_TYPE(ev) == GST_EVENT_GAP;
    gst_event_unref(ev);
  }
  fail_unless(gap, "the GAP event was not forwarded");
  fail_unless_equals_int(read_log(log).size(), 1);
  // A buffer flagged GAP is still a frame: analysed and logged.
  GstBuffer *b = frame(1, 6 * kFrameDuration);
  GST_BUFFER_FLAG_SET(b, GST_BUFFER_FLAG_GAP);
  GstBuffer *out = push_pull(h, b);
  fail_unless_equals_uint64(pose_of(out).frame, 1);
  assert_state(pose_of(out), GST_USV_POSE_STATE_TRACKING);
  gst_buffer_unref(out);
  gst_buffer_unref(push_pull(h, frame(2, 7 * kFrameDuration)));
  gst_harness_teardown(h);
  const auto lines = read_log(log);
  fail_unless_equals_int(lines.size(), 3);
  fail_unless_equals_uint64(*lines[1].pts, 6 * kFrameDuration);
}
GST_END_TEST;

/* ---- DISCONT, timestamps missing, backwards, odd ---- */

GST_START_TEST(test_discont_and_odd_timestamps) {
  TempDir dir;
  const std::string log = dir.file("ts.jsonl");
  GstBus *bus = gst_bus_new();
  GstHarness *h = stream_harness(log, bus);
  const GstClockTime N = GST_CLOCK_TIME_NONE;
  // Missing, going backwards, repeated, a jump, a DISCONT, the largest valid.
  const GstClockTime pts[] = {0,  N, 2 * GST_SECOND, GST_SECOND, GST_SECOND, N, N,
                              3600 * GST_SECOND, 0, G_MAXUINT64 - 1};
  const bool discont[] = {false, false, true, false, false, true, false, true, true, false};
  for (guint i = 0; i < G_N_ELEMENTS(pts); ++i) {
    GstBuffer *b = frame(i, pts[i]);
    if (discont[i]) GST_BUFFER_FLAG_SET(b, GST_BUFFER_FLAG_DISCONT);
    GstBuffer *out = push_pull(h, b);
    fail_unless_equals_uint64(GST_BUFFER_PTS(out), pts[i]);
    fail_unless_equals_int(GST_BUFFER_FLAG_IS_SET(out, GST_BUFFER_FLAG_DISCONT), discont[i]);
    const GstUsvPoseMeta m = pose_of(out);
    fail_unless_equals_uint64(m.frame, i);
    assert_state(m, GST_USV_POSE_STATE_TRACKING);  // timestamps don't matter to the pose
    gst_buffer_unref(out);
    auto msgs = pop_element_messages(bus, "usvpose");
    fail_unless_equals_int(msgs.size(), 1);
    const GstStructure *s = gst_message_get_structure(msgs[0]);
    fail_unless_equals_uint64(field(s, "timestamp"), pts[i]);
    // Default segment from 0: stream and running time are the pts, or NONE.
    fail_unless_equals_uint64(field(s, "stream-time"), pts[i]);
    fail_unless_equals_uint64(field(s, "running-time"), pts[i]);
    unref_all(msgs);
  }
  // Before the segment's start: no stream or running time.
  push_segment(h, 10 * GST_SECOND);
  GstBuffer *out = push_pull(h, frame(20, 5 * GST_SECOND));
  gst_buffer_unref(out);
  auto msgs = pop_element_messages(bus, "usvpose");
  fail_unless_equals_int(msgs.size(), 1);
  const GstStructure *s = gst_message_get_structure(msgs[0]);
  fail_unless_equals_uint64(field(s, "timestamp"), 5 * GST_SECOND);
  fail_unless_equals_uint64(field(s, "stream-time"), GST_CLOCK_TIME_NONE);
  fail_unless_equals_uint64(field(s, "running-time"), GST_CLOCK_TIME_NONE);
  unref_all(msgs);
  fail_unless_equals_int(errors_and_warnings(bus).size(), 0);
  gst_harness_teardown(h);
  release_bus(bus);

  const auto lines = read_log(log);
  fail_unless_equals_int(lines.size(), G_N_ELEMENTS(pts) + 1);
  for (guint i = 0; i < G_N_ELEMENTS(pts); ++i) {
    fail_unless_equals_uint64(lines[i].frame, i);
    if (GST_CLOCK_TIME_IS_VALID(pts[i]))
      fail_unless(lines[i].pts && *lines[i].pts == pts[i], "line %u pts", i);
    else
      fail_unless(!lines[i].pts, "line %u: pts should be null", i);
  }
  // The log line of the largest pts, exactly.
  fail_unless(read_lines(log)[9].find("\"pts\":18446744073709551614,") != std::string::npos);
}
GST_END_TEST;

/* ---- caps the element can't take ---- */

GST_START_TEST(test_unsupported_caps_refused) {
  TempDir dir;
  const std::string log = dir.file("caps.jsonl");
  GstHarness *h = usvpose_harness(
      [&](GstElement *el) { g_object_set(el, "pose-log", log.c_str(), nullptr); },
      caps_string("BGR", kSize.width, kSize.height));
  gst_buffer_unref(push_pull(h, frame(0, 0)));
  // Caps outside the pad template (16-bit grey, 10-bit 4:4:4 as x264 makes
  // of some inputs, not video): refused, and the stream goes on with the old
  // caps.
  GstPad *sink = gst_element_get_static_pad(h->element, "sink");
  guint64 logged = 1;
  for (const char *caps : {"video/x-raw,format=GRAY16_LE,width=160,height=120,framerate=30/1",
                           "video/x-raw,format=Y444_10LE,width=160,height=120,framerate=30/1",
                           "video/x-h264,stream-format=byte-stream"}) {
    fail_if(send_caps(sink, caps),
            "caps accepted: %s", caps);
    GstBuffer *out = push_pull(h, frame(1, kFrameDuration));
    fail_unless_equals_uint64(pose_of(out).frame, logged++);
    gst_buffer_unref(out);
  }
  // Caps the template allows but that describe no frame (no format, no
  // size): refused, and the element is not negotiated until good caps come;
  // buffers meanwhile are refused (GST_FLOW_NOT_NEGOTIATED), not logged.
  for (const char *caps : {"video/x-raw,width=160,height=120",
                           "video/x-raw,format=BGR,width=0,height=0,framerate=30/1"}) {
    fail_if(send_caps(sink, caps),
            "caps accepted: %s", caps);
    fail_unless_equals_int(gst_harness_push(h, frame(1, kFrameDuration)),
                           GST_FLOW_NOT_NEGOTIATED);
  }
  // (Caps equal to the last good ones would be skipped as unchanged.)
  fail_unless(send_caps(sink, "video/x-raw,format=BGR,width=160,height=120,framerate=25/1"));
  gst_object_unref(sink);
  GstBuffer *out = push_pull(h, frame(1, kFrameDuration));
  fail_unless_equals_uint64(pose_of(out).frame, logged++);
  gst_buffer_unref(out);
  gst_harness_teardown(h);
  fail_unless_equals_int(read_log(log).size(), logged);

  // A new element that never got caps: buffers are refused as not negotiated.
  GstHarness *h2 = gst_harness_new("usvpose");
  GstSegment segment;
  gst_segment_init(&segment, GST_FORMAT_TIME);
  gst_harness_push_event(h2, gst_event_new_stream_start("no-caps"));
  gst_harness_push_event(h2, gst_event_new_segment(&segment));
  fail_unless_equals_int(gst_harness_push(h2, frame(0, 0)), GST_FLOW_NOT_NEGOTIATED);
  gst_harness_teardown(h2);
}
GST_END_TEST;

/* ---- H.264 files: intact, truncated, corrupted, not H.264 ---- */

namespace {

// Encodes `n` frames of a red ball on blue (320x240, I420, a key frame every
// 10) into an H.264 byte stream.
std::string encode_h264(const std::string &path, int n) {
  for (const char *f : {"x264enc", "h264parse", "avdec_h264"}) {
    GstElementFactory *factory = gst_element_factory_find(f);
    fail_unless(factory != nullptr,
                "%s missing: install gstreamer1.0-plugins-ugly, -bad and gstreamer1.0-libav "
                "(pipelines/setup.sh does)",
                f);
    gst_object_unref(factory);
  }
  GstElement *p = launch(
      "videotestsrc num-buffers=" + std::to_string(n) +
      " pattern=ball foreground-color=0xffd21e1e background-color=0xff235f96 ! "
      "video/x-raw,format=I420,width=320,height=240,framerate=30/1 ! "
      "x264enc key-int-max=10 bframes=0 speed-preset=ultrafast tune=zerolatency ! "
      "video/x-h264,stream-format=byte-stream ! filesink location=" + path);
  fail_unless(gst_element_set_state(p, GST_STATE_PLAYING) != GST_STATE_CHANGE_FAILURE);
  bool eos = false;
  const auto msgs = run_to_end(p, eos);
  fail_unless(eos && msgs.empty(), "encoding failed");
  gst_element_set_state(p, GST_STATE_NULL);
  gst_object_unref(p);
  return read_file(path);
}

struct Decoded {
  bool eos = false;
  std::vector<Message> msgs;
  size_t buffers = 0;  // that reached usvpose
  size_t lines = 0;
  GstElement *pose = nullptr;  // not owned after the pipeline is gone: compare only
};

Decoded decode(const std::string &file, const std::string &log) {
  GstElement *p = launch("filesrc location=" + file +
                         " ! h264parse ! avdec_h264 ! usvpose name=pose pose-log=" + log +
                         " post-messages=true ! fakesink sync=false");
  Decoded d;
  GstElement *pose = gst_bin_get_by_name(GST_BIN(p), "pose");
  d.pose = pose;
  GstPad *sink = gst_element_get_static_pad(pose, "sink");
  Seen seen;
  gst_pad_add_probe(sink, GST_PAD_PROBE_TYPE_BUFFER, record_pts, &seen, nullptr);
  gst_object_unref(sink);
  const GstStateChangeReturn r = gst_element_set_state(p, GST_STATE_PLAYING);
  if (r != GST_STATE_CHANGE_FAILURE) d.msgs = run_to_end(p, d.eos);
  else {
    GstBus *bus = gst_element_get_bus(p);
    d.msgs = errors_and_warnings(bus);
    gst_object_unref(bus);
  }
  fail_unless_equals_int(gst_element_set_state(p, GST_STATE_NULL), GST_STATE_CHANGE_SUCCESS);
  // Nothing from usvpose itself, whatever the file.
  for (const Message &m : d.msgs)
    fail_if(m.src == GST_OBJECT(pose), "usvpose said: %s", m.text.c_str());
  d.buffers = seen_count(seen);
  d.lines = read_log(log).size();
  gst_object_unref(pose);
  gst_object_unref(p);
  return d;
}

}  // namespace

GST_START_TEST(test_h264_files_truncated_corrupted_garbage) {
  TempDir dir;
  const int n = 30;
  const std::string data = encode_h264(dir.file("intact.h264"), n);
  fail_unless(data.size() > 5000, "only %zu bytes encoded", data.size());

  // Intact: every frame, EOS.
  Decoded d = decode(dir.file("intact.h264"), dir.file("intact.jsonl"));
  fail_unless(d.eos && d.msgs.empty());
  fail_unless_equals_int(d.buffers, n);
  fail_unless_equals_int(d.lines, n);

  // Truncated (in the middle of a NAL unit, and after the first few bytes):
  // the frames before the cut, then EOS.
  for (size_t cut : {data.size() / 2 + 7, size_t(100)}) {
    const std::string f = dir.file("truncated.h264");
    g_file_set_contents(f.c_str(), data.data(), gssize(cut), nullptr);
    d = decode(f, dir.file("truncated.jsonl"));
    g_print("truncated to %zu bytes: %zu frames, eos %d, %zu messages\n", cut, d.buffers, d.eos,
            d.msgs.size());
    fail_unless_equals_int(d.lines, d.buffers);
    fail_unless(d.buffers < size_t(n));
    if (cut > 1000) {
      fail_unless(d.eos && d.buffers > 0);
      fail_unless_equals_int(d.msgs.size(), 0);
    } else {
      // Not even the stream headers: the parser gives up.
      fail_unless_equals_int(d.buffers, 0);
      fail_unless_equals_int(d.msgs.size(), 1);
      fail_unless(d.msgs[0].type == GST_MESSAGE_ERROR && d.msgs[0].domain == GST_STREAM_ERROR);
    }
  }

  // Corrupted: garbage over three stretches. The decoder conceals or drops
  // what it can't decode; usvpose logs every frame it gets; no errors.
  std::string bad = data;
  GRand *r = g_rand_new_with_seed(1);
  for (double at : {0.3, 0.5, 0.7})
    for (size_t i = 0; i < 200; ++i) bad[size_t(at * bad.size()) + i] = char(g_rand_int(r));
  const std::string corrupt = dir.file("corrupt.h264");
  g_file_set_contents(corrupt.c_str(), bad.data(), gssize(bad.size()), nullptr);
  d = decode(corrupt, dir.file("corrupt.jsonl"));
  g_print("corrupted: %zu frames, eos %d, %zu messages\n", d.buffers, d.eos, d.msgs.size());
  fail_unless(d.eos);
  for (const Message &m : d.msgs) fail_unless(m.type == GST_MESSAGE_WARNING, "%s", m.text.c_str());
  fail_unless_equals_int(d.lines, d.buffers);
  fail_unless(d.buffers > 0 && d.buffers <= size_t(n));

  // Not H.264 at all, and empty: the parser gives up; usvpose never sees a
  // buffer and says nothing.
  std::string noise(20000, '\0');
  for (char &c : noise) c = char(g_rand_int(r));
  g_rand_free(r);
  for (const std::string &content : {noise, std::string()}) {
    const std::string f = dir.file("garbage.h264");
    g_file_set_contents(f.c_str(), content.data(), gssize(content.size()), nullptr);
    d = decode(f, dir.file("garbage.jsonl"));
    g_print("%zu bytes of garbage: %zu frames, eos %d, %zu messages\n", content.size(),
            d.buffers, d.eos, d.msgs.size());
    fail_unless_equals_int(d.buffers, 0);
    fail_unless_equals_int(d.lines, 0);
    fail_unless(!d.msgs.empty() && d.msgs.back().type == GST_MESSAGE_ERROR &&
                    d.msgs.back().domain == GST_STREAM_ERROR,
                "expected a stream error from the parser");
  }
}
GST_END_TEST;

static Suite *reliability_stream_suite(void) {
  Suite *s = suite_create("usvpose-reliability-stream");
  TCase *tc = tcase_create("stream");
  tcase_set_timeout(tc, 300);
  suite_add_tcase(s, tc);
  tcase_add_test(tc, test_flush_mid_stream);
  tcase_add_test(tc, test_seek_forward_and_back_while_playing);
  tcase_add_test(tc, test_gap_events_and_gap_buffers);
  tcase_add_test(tc, test_discont_and_odd_timestamps);
  tcase_add_test(tc, test_unsupported_caps_refused);
  tcase_add_test(tc, test_h264_files_truncated_corrupted_garbage);
  return s;
}

GST_CHECK_MAIN(reliability_stream);
