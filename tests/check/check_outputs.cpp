// What the element puts out: the meta, the ROI meta, the bus message and the
// pose log agree; the metas survive videoscale; the overlay and the debug
// views change the picture as documented; an unwritable pose log fails.
#include "check_common.h"

#include <gst/app/gstappsink.h>
#include <gst/app/gstappsrc.h>
#include <glib/gstdio.h>

using namespace check;

namespace {

constexpr double kTol = 1e-5;

/* ---- a minimal parser for the pose log's flat JSON objects ---- */

struct LogValue {
  enum Kind { Null, Number, String } kind = Null;
  std::string text;  // the token as written (numbers) or the string's contents
  double number = 0.0;
};
using LogLine = std::vector<std::pair<std::string, LogValue>>;

// Parses {"key":value,...} with values null, a number or a string without
// escapes. Returns false (with `why`) on anything else.
bool parse_log_line(const std::string &line, LogLine &out, std::string &why) {
  size_t i = 0;
  auto expect = [&](char c) {
    if (i < line.size() && line[i] == c) {
      ++i;
      return true;
    }
    why = std::string("expected '") + c + "' at " + std::to_string(i);
    return false;
  };
  auto string = [&](std::string &s) {
    if (!expect('"')) return false;
    const size_t end = line.find('"', i);
    if (end == std::string::npos) {
      why = "unterminated string";
      return false;
    }
    s = line.substr(i, end - i);
    if (s.find('\\') != std::string::npos) {
      why = "unexpected escape";
      return false;
    }
    i = end + 1;
    return true;
  };
  out.clear();
  if (!expect('{')) return false;
  while (true) {
    std::string key;
    if (!string(key) || !expect(':')) return false;
    LogValue v;
    if (i < line.size() && line[i] == '"') {
      v.kind = LogValue::String;
      if (!string(v.text)) return false;
    } else if (line.compare(i, 4, "null") == 0) {
      v.kind = LogValue::Null;
      i += 4;
    } else {
      const size_t end = line.find_first_not_of("-+0123456789.eE", i);
      v.text = line.substr(i, end == std::string::npos ? std::string::npos : end - i);
      gchar *stop = nullptr;
      v.number = g_ascii_strtod(v.text.c_str(), &stop);
      if (v.text.empty() || *stop != '\0') {
        why = "bad number '" + v.text + "' for " + key;
        return false;
      }
      v.kind = LogValue::Number;
      i += v.text.size();
    }
    out.emplace_back(key, v);
    if (i < line.size() && line[i] == ',') {
      ++i;
      continue;
    }
    if (!expect('}')) return false;
    if (i != line.size()) {
      why = "trailing characters";
      return false;
    }
    return true;
  }
}

std::vector<std::string> read_lines(const std::string &path) {
  std::ifstream f(path);
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(f, line)) lines.push_back(line);
  return lines;
}

// Compares a structure from gst_usv_pose_meta_to_structure() with the meta.
void check_structure(const GstStructure *s, const GstUsvPoseMeta &m, const char *what) {
  guint64 frame = G_MAXUINT64;
  fail_unless(gst_structure_get_uint64(s, "frame", &frame), "%s: no frame", what);
  fail_unless_equals_uint64(frame, m.frame);
  fail_unless_equals_string(gst_structure_get_string(s, "state"), state_name(m.state));
  const bool tracking = m.state == GST_USV_POSE_STATE_TRACKING;
  const std::pair<const char *, double> fields[] = {
      {"x", m.x}, {"y", m.y}, {"theta", m.theta}, {"width", m.width}, {"height", m.height}};
  for (const auto &[name, value] : fields) {
    if (!tracking) {
      fail_if(gst_structure_has_field(s, name), "%s: %s present while %s", what, name,
              state_name(m.state));
      continue;
    }
    gdouble v = NAN;
    fail_unless(gst_structure_get_double(s, name, &v), "%s: no %s while tracking", what, name);
    fail_unless(std::fabs(v - value) <= kTol, "%s: %s %.9f, meta %.9f", what, name, v, value);
  }
  fail_unless_equals_int(gst_structure_has_field(s, "heading"), m.has_heading);
  if (m.has_heading) {
    gdouble v = NAN;
    fail_unless(gst_structure_get_double(s, "heading", &v));
    fail_unless(std::fabs(v - m.heading) <= kTol, "%s: heading %.9f, meta %.9f", what, v,
                m.heading);
  }
  gdouble c = NAN;
  fail_unless(gst_structure_get_double(s, "confidence", &c), "%s: no confidence", what);
  fail_unless(std::fabs(c - m.confidence) <= kTol, "%s: confidence %.9f, meta %.9f", what, c,
              m.confidence);
}

void check_log_line(const std::string &line, const GstUsvPoseMeta &m, GstClockTime pts) {
  LogLine l;
  std::string why;
  fail_unless(parse_log_line(line, l, why), "bad log line '%s': %s", line.c_str(), why.c_str());
  // The documented fields first, in their order. Fields may be added, never
  // removed (the log's contract), so more may follow; each is a key once.
  const char *const order[] = {"frame", "pts",     "state",      "x",     "y",
                               "theta", "heading", "confidence", "width", "height"};
  fail_unless(l.size() >= G_N_ELEMENTS(order), "%zu fields in '%s'", l.size(), line.c_str());
  for (size_t i = 0; i < G_N_ELEMENTS(order); ++i)
    fail_unless_equals_string(l[i].first.c_str(), order[i]);
  for (size_t i = 0; i < l.size(); ++i)
    for (size_t j = i + 1; j < l.size(); ++j)
      fail_if(l[i].first == l[j].first, "field %s twice in '%s'", l[i].first.c_str(), line.c_str());

  fail_unless(l[0].second.kind == LogValue::Number);
  fail_unless_equals_uint64(g_ascii_strtoull(l[0].second.text.c_str(), nullptr, 10), m.frame);
  fail_unless(l[1].second.kind == LogValue::Number);
  fail_unless_equals_uint64(g_ascii_strtoull(l[1].second.text.c_str(), nullptr, 10), pts);
  fail_unless(l[2].second.kind == LogValue::String);
  fail_unless_equals_string(l[2].second.text.c_str(), state_name(m.state));

  const bool tracking = m.state == GST_USV_POSE_STATE_TRACKING;
  const std::pair<size_t, double> fields[] = {{3, m.x},     {4, m.y},      {5, m.theta},
                                              {7, m.confidence}, {8, m.width}, {9, m.height}};
  for (const auto &[i, value] : fields) {
    const LogValue &v = l[i].second;
    const bool valid = tracking || i == 7;  // confidence is always a number
    if (!valid) {
      fail_unless(v.kind == LogValue::Null, "frame %" G_GUINT64_FORMAT ": %s is not null while %s",
                  m.frame, l[i].first.c_str(), state_name(m.state));
      continue;
    }
    fail_unless(v.kind == LogValue::Number, "frame %" G_GUINT64_FORMAT ": %s is not a number",
                m.frame, l[i].first.c_str());
    fail_unless(std::fabs(v.number - value) <= kTol, "frame %" G_GUINT64_FORMAT
                ": log %s %.9f, meta %.9f", m.frame, l[i].first.c_str(), v.number, value);
  }
  const LogValue &heading = l[6].second;
  if (m.has_heading) {
    fail_unless(heading.kind == LogValue::Number);
    fail_unless(std::fabs(heading.number - m.heading) <= kTol);
  } else {
    fail_unless(heading.kind == LogValue::Null);
  }
}

}  // namespace

/* ---- meta, ROI meta, bus message and pose log agree ---- */

GST_START_TEST(test_meta_roi_message_log_agree) {
  gchar *dir = g_dir_make_tmp("usvpose-check-XXXXXX", nullptr);
  fail_unless(dir != nullptr);
  const std::string log = std::string(dir) + "/poses.jsonl";
  GstBus *bus = gst_bus_new();
  GstHarness *h = usvpose_harness([&](GstElement *e) {
    g_object_set(e, "post-messages", TRUE, "pose-log", log.c_str(), nullptr);
    gst_element_set_bus(e, bus);
  });

  // Water first (searching), the boat moving (tracking), water (lost), the
  // boat again (tracking).
  std::vector<bool> boat;
  for (int i = 0; i < 14; ++i) boat.push_back(!(i < 2 || i == 8 || i == 9));
  const cv::Size size(kWidth, kHeight);
  std::vector<GstUsvPoseMeta> metas;
  bool saw[4] = {false, false, false, false};
  for (size_t i = 0; i < boat.size(); ++i) {
    const synth::Ellipse e = ellipse(200.3 + 17.1 * i, 150.7 + 9.3 * i, 40, 16, -0.9 + 0.13 * i);
    const cv::Mat frame = boat[i] ? synth::scene(size, e, guint(i)) : synth::water(size, guint(i));
    const GstClockTime pts = i * kFrameDuration;
    GstBuffer *out = push_pull(h, bgr_buffer(frame, pts));
    const GstUsvPoseMeta m = pose_of(out);
    metas.push_back(m);
    saw[m.state] = true;
    fail_unless_equals_uint64(m.frame, i);
    fail_unless_equals_uint64(GST_BUFFER_PTS(out), pts);

    // The ROI meta: the box around a tracked boat, with the meta's values
    // in its usv-pose param; none without a pose (a ROI is a detection).
    if (m.state != GST_USV_POSE_STATE_TRACKING) {
      fail_unless_equals_int(count_usv_rois(out), 0);
    } else {
      GstVideoRegionOfInterestMeta *roi = usv_roi_of(out);
      fail_unless(roi->w > 0 && roi->h > 0);
      fail_unless(roi->x <= m.x && m.x <= roi->x + roi->w, "x %.2f outside roi %u+%u", m.x,
                  roi->x, roi->w);
      fail_unless(roi->y <= m.y && m.y <= roi->y + roi->h, "y %.2f outside roi %u+%u", m.y,
                  roi->y, roi->h);
      fail_unless(roi->x + roi->w <= guint(kWidth) && roi->y + roi->h <= guint(kHeight));
      const GstStructure *param = gst_video_region_of_interest_meta_get_param(roi, "usv-pose");
      fail_unless(param != nullptr, "no usv-pose param");
      check_structure(param, m, "roi param");
    }
    gst_buffer_unref(out);

    // Exactly one element message named usvpose per buffer, from the
    // element. The element also posts usvpose-state on every change of
    // state (whatever post-messages says): exactly when the state differs
    // from the last frame's (idle before the first frame).
    auto all = pop_all(bus, GST_MESSAGE_ELEMENT);
    std::vector<GstMessage *> msgs, state_msgs;
    for (GstMessage *msg : all) {
      const GstStructure *st = gst_message_get_structure(msg);
      if (gst_structure_has_name(st, "usvpose-state")) state_msgs.push_back(msg);
      else msgs.push_back(msg);
    }
    const GstUsvPoseState was = i == 0 ? GST_USV_POSE_STATE_IDLE : metas[i - 1].state;
    fail_unless_equals_int(state_msgs.size(), m.state != was ? 1 : 0);
    for (GstMessage *msg : state_msgs) {
      fail_unless(GST_MESSAGE_SRC(msg) == GST_OBJECT(h->element));
      const GstStructure *st = gst_message_get_structure(msg);
      guint64 frame = G_MAXUINT64, ts = 0;
      fail_unless(gst_structure_get_uint64(st, "frame", &frame));
      fail_unless_equals_uint64(frame, m.frame);
      fail_unless(gst_structure_get_uint64(st, "timestamp", &ts));
      fail_unless_equals_uint64(ts, pts);
      fail_unless_equals_string(gst_structure_get_string(st, "old-state"), state_name(was));
      fail_unless_equals_string(gst_structure_get_string(st, "new-state"), state_name(m.state));
      fail_unless(gst_structure_get_string(st, "reason") != nullptr);
    }
    unref_all(state_msgs);
    fail_unless_equals_int(msgs.size(), 1);
    fail_unless(GST_MESSAGE_SRC(msgs[0]) == GST_OBJECT(h->element));
    const GstStructure *s = gst_message_get_structure(msgs[0]);
    fail_unless(gst_structure_has_name(s, "usvpose"));
    check_structure(s, m, "message");
    guint64 ts = 0, stream_time = 0, running_time = 0, duration = 0;
    fail_unless(gst_structure_get_uint64(s, "timestamp", &ts));
    fail_unless(gst_structure_get_uint64(s, "stream-time", &stream_time));
    fail_unless(gst_structure_get_uint64(s, "running-time", &running_time));
    fail_unless(gst_structure_get_uint64(s, "duration", &duration));
    fail_unless_equals_uint64(ts, pts);
    fail_unless_equals_uint64(stream_time, pts);   // default segment from 0
    fail_unless_equals_uint64(running_time, pts);
    fail_unless_equals_uint64(duration, kFrameDuration);
    unref_all(msgs);

    // The log is flushed per line: one line per buffer so far.
    fail_unless_equals_int(read_lines(log).size(), i + 1);
  }
  fail_unless(saw[GST_USV_POSE_STATE_SEARCHING] && saw[GST_USV_POSE_STATE_TRACKING] &&
                  saw[GST_USV_POSE_STATE_LOST],
              "the sequence should pass through searching, tracking and lost");

  gst_harness_teardown(h);
  const std::vector<std::string> lines = read_lines(log);
  fail_unless_equals_int(lines.size(), metas.size());
  for (size_t i = 0; i < lines.size(); ++i) check_log_line(lines[i], metas[i], i * kFrameDuration);

  release_bus(bus);
  g_unlink(log.c_str());
  g_rmdir(dir);
  g_free(dir);
}
GST_END_TEST;

/* ---- the metas through videoscale ---- */

struct Before {
  GMutex lock;
  int n = 0;
  GstUsvPoseMeta pose{};
  guint x = 0, y = 0, w = 0, h = 0;
};

static GstPadProbeReturn record_before_scale(GstPad *, GstPadProbeInfo *info, gpointer data) {
  auto *b = static_cast<Before *>(data);
  GstBuffer *buf = GST_PAD_PROBE_INFO_BUFFER(info);
  g_mutex_lock(&b->lock);
  b->n++;
  b->pose = pose_of(buf);
  const GstVideoRegionOfInterestMeta *roi = usv_roi_of(buf);
  b->x = roi->x;
  b->y = roi->y;
  b->w = roi->w;
  b->h = roi->h;
  g_mutex_unlock(&b->lock);
  return GST_PAD_PROBE_OK;
}

GST_START_TEST(test_metas_survive_videoscale) {
  const std::string caps = caps_string("BGR", kWidth, kHeight);
  const std::string desc = "appsrc name=src format=time caps=\"" + caps +
                           "\" ! usvpose name=pose algorithm=thresholding ! videoscale ! "
                           "video/x-raw,width=320,height=240 ! appsink name=sink sync=false";
  GstElement *pipeline = launch(desc);
  GstElement *src = gst_bin_get_by_name(GST_BIN(pipeline), "src");
  GstElement *sink = gst_bin_get_by_name(GST_BIN(pipeline), "sink");
  GstElement *pose = gst_bin_get_by_name(GST_BIN(pipeline), "pose");
  Before before;
  g_mutex_init(&before.lock);
  GstPad *pose_src = gst_element_get_static_pad(pose, "src");
  gst_pad_add_probe(pose_src, GST_PAD_PROBE_TYPE_BUFFER, record_before_scale, &before, nullptr);
  gst_object_unref(pose_src);

  fail_unless(gst_element_set_state(pipeline, GST_STATE_PLAYING) != GST_STATE_CHANGE_FAILURE);
  const synth::Ellipse e = ellipse(333.37, 221.61, 40, 16, 0.61);
  fail_unless_equals_int(
      gst_app_src_push_buffer(GST_APP_SRC(src),
                              bgr_buffer(synth::scene(cv::Size(kWidth, kHeight), e, 3), 0)),
      GST_FLOW_OK);
  gst_app_src_end_of_stream(GST_APP_SRC(src));
  GstSample *sample = gst_app_sink_try_pull_sample(GST_APP_SINK(sink), 60 * GST_SECOND);
  fail_unless(sample != nullptr, "no output from the pipeline");

  GstVideoInfo info;
  fail_unless(gst_video_info_from_caps(&info, gst_sample_get_caps(sample)));
  fail_unless_equals_int(GST_VIDEO_INFO_WIDTH(&info), 320);
  fail_unless_equals_int(GST_VIDEO_INFO_HEIGHT(&info), 240);
  GstBuffer *buf = gst_sample_get_buffer(sample);
  const GstUsvPoseMeta out = pose_of(buf);
  const GstVideoRegionOfInterestMeta *roi = usv_roi_of(buf);

  g_mutex_lock(&before.lock);
  fail_unless_equals_int(before.n, 1);
  const GstUsvPoseMeta in = before.pose;
  g_print("before videoscale: (%.3f, %.3f, %.4f) %.2fx%.2f roi <%u, %u, %u, %u>\n", in.x, in.y,
          in.theta, in.width, in.height, before.x, before.y, before.w, before.h);
  g_print("after videoscale:  (%.3f, %.3f, %.4f) %.2fx%.2f roi <%u, %u, %u, %u>\n", out.x, out.y,
          out.theta, out.width, out.height, roi->x, roi->y, roi->w, roi->h);
  assert_state(in, GST_USV_POSE_STATE_TRACKING);
  assert_state(out, GST_USV_POSE_STATE_TRACKING);
  fail_unless_equals_uint64(out.frame, in.frame);
  // Pixel centres at integer coordinates: x' = (x + 0.5) * s - 0.5, a
  // quarter pixel below x * s at half scale.
  const double want_x = (in.x + 0.5) / 2 - 0.5, want_y = (in.y + 0.5) / 2 - 0.5;
  fail_unless(std::fabs(out.x - want_x) <= 0.01, "x %.4f, expected %.4f", out.x, want_x);
  fail_unless(std::fabs(out.y - want_y) <= 0.01, "y %.4f, expected %.4f", out.y, want_y);
  fail_unless(axis_error(out.theta, in.theta) <= 1e-6, "theta %.6f, was %.6f", out.theta,
              in.theta);
  fail_unless(std::fabs(out.width - in.width / 2) <= 0.01);
  fail_unless(std::fabs(out.height - in.height / 2) <= 0.01);
  fail_unless(before.w > 0 && before.h > 0);
  fail_unless(std::fabs(double(roi->x) - before.x / 2.0) <= 1.0, "roi x %u, was %u", roi->x,
              before.x);
  fail_unless(std::fabs(double(roi->y) - before.y / 2.0) <= 1.0, "roi y %u, was %u", roi->y,
              before.y);
  fail_unless(std::fabs(double(roi->w) - before.w / 2.0) <= 1.0, "roi w %u, was %u", roi->w,
              before.w);
  fail_unless(std::fabs(double(roi->h) - before.h / 2.0) <= 1.0, "roi h %u, was %u", roi->h,
              before.h);
  g_mutex_unlock(&before.lock);
  gst_sample_unref(sample);

  gst_element_set_state(pipeline, GST_STATE_NULL);
  g_mutex_clear(&before.lock);
  gst_object_unref(src);
  gst_object_unref(sink);
  gst_object_unref(pose);
  gst_object_unref(pipeline);
}
GST_END_TEST;

/* ---- overlay ---- */

namespace {

// Pushes `in` (with `caps`) through usvpose with `overlay` (nullptr: the
// default) and returns how many bytes the element changed; `state` receives
// the pose's state.
size_t changed_bytes(GstBuffer *in, const std::string &caps, const char *overlay,
                     GstUsvPoseState *state) {
  GstHarness *h = usvpose_harness(
      [&](GstElement *e) {
        if (overlay) gst_util_set_object_arg(G_OBJECT(e), "overlay", overlay);
      },
      caps);
  const std::vector<guint8> before = bytes_of(in);
  GstBuffer *out = push_pull(h, in);
  const std::vector<guint8> after = bytes_of(out);
  *state = pose_of(out).state;
  gst_buffer_unref(out);
  gst_harness_teardown(h);
  fail_unless_equals_int(after.size(), before.size());
  size_t n = 0;
  for (size_t i = 0; i < before.size(); ++i) n += before[i] != after[i];
  return n;
}

}  // namespace

GST_START_TEST(test_overlay_only_when_enabled) {
  const cv::Mat frame = synth::scene(cv::Size(kWidth, kHeight),
                                     ellipse(320.37, 240.61, 40, 16, 0.4), 5);
  for (const char *format : {"BGR", "I420"}) {
    std::string caps;
    GstBuffer *in = convert(frame, format, caps);
    GstUsvPoseState state;
    // overlay=0: every byte as it came in, although the boat is tracked.
    GstBuffer *copy = gst_buffer_copy_deep(in);
    fail_unless_equals_int(changed_bytes(copy, caps, "0", &state), 0);
    fail_unless_equals_int(state, GST_USV_POSE_STATE_TRACKING);
    // The default overlay draws.
    copy = gst_buffer_copy_deep(in);
    const size_t n = changed_bytes(copy, caps, nullptr, &state);
    g_print("%s: the default overlay changed %zu bytes\n", format, n);
    fail_unless_equals_int(state, GST_USV_POSE_STATE_TRACKING);
    fail_unless(n >= 100, "%s: the default overlay changed only %zu bytes", format, n);
    gst_buffer_unref(in);
  }
}
GST_END_TEST;

/* ---- debug views ---- */

GST_START_TEST(test_view_mask_thresholding) {
  const synth::Ellipse e = ellipse(320.37, 240.61, 40, 16, 0.4);
  const cv::Mat frame = synth::scene(cv::Size(kWidth, kHeight), e, 5);
  GstHarness *h = usvpose_harness([](GstElement *el) {
    gst_util_set_object_arg(G_OBJECT(el), "view", "mask");
    gst_util_set_object_arg(G_OBJECT(el), "overlay", "0");
  });
  GstBuffer *out = push_pull(h, bgr_buffer(frame));
  assert_state(pose_of(out), GST_USV_POSE_STATE_TRACKING);
  const cv::Mat img = bgr_mat(out, kWidth, kHeight);
  gst_buffer_unref(out);
  gst_harness_teardown(h);
  size_t white = 0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      const cv::Vec3b p = img.at<cv::Vec3b>(y, x);
      fail_unless(p[0] == p[1] && p[1] == p[2] && (p[0] == 0 || p[0] == 255),
                  "mask pixel (%d, %d) = (%d, %d, %d)", x, y, p[0], p[1], p[2]);
      white += p[0] == 255;
    }
  const int cx = int(std::lround(e.cx)), cy = int(std::lround(e.cy));
  for (int y = cy - 3; y <= cy + 3; ++y)
    for (int x = cx - 3; x <= cx + 3; ++x)
      fail_unless_equals_int(img.at<cv::Vec3b>(y, x)[0], 255);
  // Far from the boat the mask is empty.
  fail_unless_equals_int(cv::countNonZero(img(cv::Rect(0, 0, 160, 120)).reshape(1)), 0);
  g_print("mask: %zu white pixels (ellipse area %.0f)\n", white, synth::area(e));
  fail_unless(white > 0.5 * synth::area(e) && white < 4 * synth::area(e));

  // In I420 (limited range) the map is grey: Y only 16 or 235, U = V = 128.
  std::string caps;
  GstBuffer *in = convert(frame, "I420", caps);
  h = usvpose_harness(
      [](GstElement *el) {
        gst_util_set_object_arg(G_OBJECT(el), "view", "mask");
        gst_util_set_object_arg(G_OBJECT(el), "overlay", "0");
      },
      caps);
  out = push_pull(h, in);
  GstVideoInfo info;
  GstCaps *c = gst_caps_from_string(caps.c_str());
  fail_unless(gst_video_info_from_caps(&info, c));
  gst_caps_unref(c);
  GstVideoFrame vf;
  fail_unless(gst_video_frame_map(&vf, &info, out, GST_MAP_READ));
  const auto *yp = static_cast<const guint8 *>(GST_VIDEO_FRAME_PLANE_DATA(&vf, 0));
  const int ys = GST_VIDEO_FRAME_PLANE_STRIDE(&vf, 0);
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x) {
      const guint8 v = yp[y * ys + x];
      fail_unless(v == 16 || v == 235, "I420 mask Y(%d, %d) = %d", x, y, v);
    }
  fail_unless_equals_int(yp[cy * ys + cx], 235);
  for (int p = 1; p <= 2; ++p) {
    const auto *cp = static_cast<const guint8 *>(GST_VIDEO_FRAME_PLANE_DATA(&vf, p));
    const int cs = GST_VIDEO_FRAME_PLANE_STRIDE(&vf, p);
    for (int y = 0; y < GST_VIDEO_FRAME_COMP_HEIGHT(&vf, p); ++y)
      for (int x = 0; x < GST_VIDEO_FRAME_COMP_WIDTH(&vf, p); ++x)
        fail_unless_equals_int(cp[y * cs + x], 128);
  }
  gst_video_frame_unmap(&vf);
  gst_buffer_unref(out);
  gst_harness_teardown(h);
}
GST_END_TEST;

GST_START_TEST(test_view_backprojection_histogramming) {
  const synth::Ellipse e = ellipse(320.37, 240.61, 40, 16, 0.4);
  const cv::Mat frame = synth::scene(cv::Size(kWidth, kHeight), e, 5);
  GstBus *bus = gst_bus_new();
  GstHarness *h = usvpose_harness([&](GstElement *el) {
    gst_util_set_object_arg(G_OBJECT(el), "algorithm", "histogramming");
    gst_util_set_object_arg(G_OBJECT(el), "view", "backprojection");
    gst_util_set_object_arg(G_OBJECT(el), "overlay", "0");
    set_roi(el, {316, 237, 8, 8});
    gst_element_set_bus(el, bus);
  });
  for (int i = 0; i < 2; ++i) {
    GstBuffer *out = push_pull(h, bgr_buffer(frame));
    assert_state(pose_of(out), GST_USV_POSE_STATE_TRACKING);
    const cv::Mat img = bgr_mat(out, kWidth, kHeight);
    gst_buffer_unref(out);
    std::vector<cv::Mat> ch;
    cv::split(img, ch);
    fail_unless_equals_int(cv::countNonZero(ch[0] != ch[1]), 0);
    fail_unless_equals_int(cv::countNonZero(ch[1] != ch[2]), 0);
    const int cx = int(std::lround(e.cx)), cy = int(std::lround(e.cy));
    const cv::Mat centre = ch[0](cv::Rect(cx - 3, cy - 3, 7, 7));
    fail_unless_equals_int(cv::countNonZero(centre), 49);
    // Water far from the boat has none of the boat's hue.
    fail_unless_equals_int(cv::countNonZero(ch[0](cv::Rect(0, 0, 160, 120))), 0);
    fail_unless_equals_int(cv::countNonZero(ch[0](cv::Rect(480, 360, 160, 120))), 0);
  }
  fail_unless_equals_int(count_warnings(bus), 0);
  gst_harness_teardown(h);
  release_bus(bus);
}
GST_END_TEST;

GST_START_TEST(test_view_backprojection_thresholding_is_black) {
  const cv::Mat frame = synth::scene(cv::Size(kWidth, kHeight),
                                     ellipse(320.37, 240.61, 40, 16, 0.4), 5);
  GstBus *bus = gst_bus_new();
  GstHarness *h = usvpose_harness([&](GstElement *el) {
    gst_util_set_object_arg(G_OBJECT(el), "view", "backprojection");
    gst_util_set_object_arg(G_OBJECT(el), "overlay", "0");
    gst_element_set_bus(el, bus);
  });
  for (int i = 0; i < 3; ++i) {
    GstBuffer *out = push_pull(h, bgr_buffer(frame));
    assert_state(pose_of(out), GST_USV_POSE_STATE_TRACKING);
    const std::vector<guint8> bytes = bytes_of(out);
    gst_buffer_unref(out);
    size_t nonzero = 0;
    for (guint8 b : bytes) nonzero += b != 0;
    fail_unless_equals_int(nonzero, 0);
  }
  // One warning, not one per frame.
  fail_unless_equals_int(count_warnings(bus), 1);
  gst_harness_teardown(h);
  release_bus(bus);
}
GST_END_TEST;

/* ---- an unwritable pose log ---- */

namespace {

void check_open_write_error(GstBus *bus, GstElement *element, const std::string &path) {
  GstMessage *msg = gst_bus_pop_filtered(bus, GST_MESSAGE_ERROR);
  fail_unless(msg != nullptr, "no ERROR message");
  fail_unless(GST_MESSAGE_SRC(msg) == GST_OBJECT(element));
  GError *err = nullptr;
  gchar *dbg = nullptr;
  gst_message_parse_error(msg, &err, &dbg);
  g_print("pose-log error: %s (%s)\n", err->message, dbg ? dbg : "");
  fail_unless(g_error_matches(err, GST_RESOURCE_ERROR, GST_RESOURCE_ERROR_OPEN_WRITE),
              "error %s %d: %s", g_quark_to_string(err->domain), err->code, err->message);
  fail_unless(strstr(err->message, path.c_str()) != nullptr, "'%s' does not mention %s",
              err->message, path.c_str());
  g_error_free(err);
  g_free(dbg);
  gst_message_unref(msg);
}

}  // namespace

GST_START_TEST(test_unwritable_pose_log_fails_at_start) {
  const std::string path = "/nonexistent-usvpose-dir/sub/poses.jsonl";
  fail_if(g_file_test("/nonexistent-usvpose-dir", G_FILE_TEST_EXISTS));

  // The element alone.
  GstElement *e = new_usvpose();
  g_object_set(e, "pose-log", path.c_str(), nullptr);
  GstBus *bus = attach_bus(e);
  fail_unless_equals_int(gst_element_set_state(e, GST_STATE_PLAYING), GST_STATE_CHANGE_FAILURE);
  check_open_write_error(bus, e, path);
  gst_element_set_state(e, GST_STATE_NULL);
  gst_object_unref(e);
  release_bus(bus);

  // In a real pipeline.
  const std::string desc =
      "videotestsrc num-buffers=2 ! video/x-raw,format=BGR,width=320,height=240 ! "
      "usvpose name=pose pose-log=" + path + " ! fakesink";
  GstElement *pipeline = launch(desc);
  GstElement *pose = gst_bin_get_by_name(GST_BIN(pipeline), "pose");
  bus = gst_element_get_bus(pipeline);
  fail_unless_equals_int(gst_element_set_state(pipeline, GST_STATE_PLAYING),
                         GST_STATE_CHANGE_FAILURE);
  check_open_write_error(bus, pose, path);
  gst_element_set_state(pipeline, GST_STATE_NULL);
  release_bus(bus);
  gst_object_unref(pose);
  gst_object_unref(pipeline);
}
GST_END_TEST;

static Suite *usvpose_outputs_suite(void) {
  Suite *s = suite_create("usvpose-outputs");
  TCase *tc = tcase_create("outputs");
  suite_add_tcase(s, tc);
  tcase_add_test(tc, test_meta_roi_message_log_agree);
  tcase_add_test(tc, test_metas_survive_videoscale);
  tcase_add_test(tc, test_overlay_only_when_enabled);
  tcase_add_test(tc, test_view_mask_thresholding);
  tcase_add_test(tc, test_view_backprojection_histogramming);
  tcase_add_test(tc, test_view_backprojection_thresholding_is_black);
  tcase_add_test(tc, test_unwritable_pose_log_fails_at_start);
  return s;
}

GST_CHECK_MAIN(usvpose_outputs);
