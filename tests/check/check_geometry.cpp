// The camera and the target: the camera-* and target properties (unknown by
// default, ranges, the array parsing), the usvpose-camera event (forwarded,
// applied from the next buffer, per field the later of event and property,
// forgotten on flush), the geometry rules of gst/geometry.h, a right-click
// setting the target, and the pose's new fields in the meta (layout,
// videoscale, structure) and in the pose log (gst/poselog.cpp compiled in).
#include <cstddef>
#include <mutex>

#include "check_common.h"

#include <glib/gstdio.h>
#include <gst/video/navigation.h>

#include "geometry.h"
#include "poselog.h"

using namespace check;
using usvpose::CameraField;

namespace {

const char *const kScalarProps[] = {"camera-pitch",   "camera-roll",     "camera-hfov",
                                    "camera-altitude", "camera-heading", "camera-latitude",
                                    "camera-longitude"};

double get_double(GstElement *e, const char *name) {
  gdouble v = 12345.0;
  g_object_get(e, name, &v, nullptr);
  return v;
}

void set_array(GstElement *e, const char *name, const std::vector<GValue *> &values) {
  GValue array = G_VALUE_INIT;
  g_value_init(&array, GST_TYPE_ARRAY);
  for (GValue *v : values) {
    gst_value_array_append_and_take_value(&array, v);
    g_free(v);
  }
  g_object_set_property(G_OBJECT(e), name, &array);
  g_value_unset(&array);
}

GValue *dbl(double d) {
  GValue *v = g_new0(GValue, 1);
  g_value_init(v, G_TYPE_DOUBLE);
  g_value_set_double(v, d);
  return v;
}

GValue *integer(int i) {
  GValue *v = g_new0(GValue, 1);
  g_value_init(v, G_TYPE_INT);
  g_value_set_int(v, i);
  return v;
}

GValue *str(const char *s) {
  GValue *v = g_new0(GValue, 1);
  g_value_init(v, G_TYPE_STRING);
  g_value_set_string(v, s);
  return v;
}

std::vector<double> get_array(GstElement *e, const char *name) {
  GValue array = G_VALUE_INIT;
  g_value_init(&array, GST_TYPE_ARRAY);
  g_object_get_property(G_OBJECT(e), name, &array);
  std::vector<double> out;
  for (guint i = 0; i < gst_value_array_get_size(&array); ++i)
    out.push_back(g_value_get_double(gst_value_array_get_value(&array, i)));
  g_value_unset(&array);
  return out;
}

std::string array_string(const std::vector<double> &v) {
  std::string s = "<";
  for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + std::to_string(v[i]);
  return s + ">";
}

// The element's "geometry from frame N: ..." debug lines, collected while
// alive (the element logs the geometry it hands to the estimator whenever
// it changes).
class GeometryLog {
 public:
  GeometryLog() {
    gst_debug_set_active(TRUE);
    gst_debug_set_threshold_for_name("usvpose", GST_LEVEL_INFO);
    gst_debug_remove_log_function(gst_debug_log_default);
    gst_debug_add_log_function(&GeometryLog::capture, this, nullptr);
  }
  ~GeometryLog() {
    gst_debug_remove_log_function_by_data(this);
    gst_debug_add_log_function(gst_debug_log_default, nullptr, nullptr);
    gst_debug_set_threshold_for_name("usvpose", GST_LEVEL_NONE);
  }
  // Frame index -> the geometry described from that frame on.
  std::vector<std::pair<guint64, std::string>> lines() {
    std::lock_guard<std::mutex> lock(mutex_);
    return lines_;
  }

 private:
  static void capture(GstDebugCategory *cat, GstDebugLevel, const gchar *, const gchar *, gint,
                      GObject *, GstDebugMessage *message, gpointer data) {
    if (std::strcmp(gst_debug_category_get_name(cat), "usvpose") != 0) return;
    const gchar *text = gst_debug_message_get(message);
    guint64 frame;
    int used = 0;
    if (!text || std::sscanf(text, "geometry from frame %" G_GUINT64_FORMAT ": %n", &frame, &used) != 1 ||
        used == 0)
      return;
    auto *self = static_cast<GeometryLog *>(data);
    std::lock_guard<std::mutex> lock(self->mutex_);
    self->lines_.emplace_back(frame, text + used);
  }
  std::mutex mutex_;
  std::vector<std::pair<guint64, std::string>> lines_;
};

bool has(const std::string &s, const char *part) { return s.find(part) != std::string::npos; }

GstEvent *camera_event(GstStructure *s, bool sticky = false) {
  return gst_event_new_custom(sticky ? GST_EVENT_CUSTOM_DOWNSTREAM_STICKY : GST_EVENT_CUSTOM_DOWNSTREAM, s);
}

// Pushes a boat frame and drops the output.
void push_frame(GstHarness *h, const cv::Mat &frame, GstClockTime pts) {
  gst_buffer_unref(push_pull(h, bgr_buffer(frame, pts)));
}

// The usvpose-camera events the harness's sink got so far.
int forwarded_camera_events(GstHarness *h) {
  int n = 0;
  while (GstEvent *ev = gst_harness_try_pull_event(h)) {
    const GstStructure *s = gst_event_get_structure(ev);
    if ((GST_EVENT_TYPE(ev) == GST_EVENT_CUSTOM_DOWNSTREAM ||
         GST_EVENT_TYPE(ev) == GST_EVENT_CUSTOM_DOWNSTREAM_STICKY) &&
        s && gst_structure_has_name(s, "usvpose-camera"))
      ++n;
    gst_event_unref(ev);
  }
  return n;
}

const cv::Mat &boat() {
  static const cv::Mat frame =
      synth::scene(cv::Size(kWidth, kHeight), ellipse(320.4, 240.6, 40, 16, 0.4), 3);
  return frame;
}

}  // namespace

/* ---- properties ---- */

GST_START_TEST(test_camera_properties_default_unknown) {
  GstElement *e = new_usvpose();
  for (const char *name : kScalarProps)
    fail_unless(std::isnan(get_double(e, name)), "%s: default %g, expected NaN", name,
                get_double(e, name));
  fail_unless(get_array(e, "camera-distortion").empty());
  fail_unless(get_array(e, "target").empty());
  // The default is NaN in the spec too (gst-inspect prints it).
  GParamSpec *spec = g_object_class_find_property(G_OBJECT_GET_CLASS(e), "camera-pitch");
  fail_unless(spec != nullptr && G_IS_PARAM_SPEC_DOUBLE(spec));
  fail_unless(std::isnan(G_PARAM_SPEC_DOUBLE(spec)->default_value));
  fail_unless(spec->flags & GST_PARAM_MUTABLE_PLAYING);
  gst_object_unref(e);
}
GST_END_TEST;

GST_START_TEST(test_camera_properties_round_trip_and_ranges) {
  GstElement *e = new_usvpose();
  const double good[] = {30.5, -12.25, 78.0, 120.0, 359.5, 45.123456789, -122.987654321};
  for (size_t i = 0; i < 7; ++i) {
    g_object_set(e, kScalarProps[i], good[i], nullptr);
    fail_unless(get_double(e, kScalarProps[i]) == good[i], "%s: %g after setting %g",
                kScalarProps[i], get_double(e, kScalarProps[i]), good[i]);
  }
  // Out of range: GLib refuses (closed bounds), the element refuses the
  // open ones; the value stays.
  const std::pair<const char *, double> bad[] = {
      {"camera-pitch", -90},       {"camera-pitch", 90},       {"camera-pitch", 91},
      {"camera-roll", 180.5},      {"camera-roll", -181},      {"camera-hfov", 0},
      {"camera-hfov", 180},        {"camera-hfov", -5},        {"camera-altitude", 0},
      {"camera-altitude", -1},     {"camera-altitude", 100001}, {"camera-heading", 360},
      {"camera-heading", -0.5},    {"camera-latitude", 90.5},  {"camera-longitude", -180.5},
      {"camera-pitch", INFINITY},
  };
  for (const auto &[name, v] : bad) {
    const double before = get_double(e, name);
    ASSERT_WARNING(g_object_set(e, name, v, nullptr));
    fail_unless(get_double(e, name) == before, "%s=%g was taken: now %g", name, v,
                get_double(e, name));
  }
  // The bounds that are in the range.
  g_object_set(e, "camera-pitch", -0.5, "camera-roll", 180.0, "camera-altitude", 100000.0,
               "camera-heading", 0.0, "camera-latitude", -90.0, "camera-longitude", 180.0,
               nullptr);
  fail_unless(get_double(e, "camera-pitch") == -0.5 && get_double(e, "camera-roll") == 180 &&
              get_double(e, "camera-altitude") == 100000 && get_double(e, "camera-longitude") == 180);
  // NaN unsets.
  for (const char *name : kScalarProps) {
    g_object_set(e, name, NAN, nullptr);
    fail_unless(std::isnan(get_double(e, name)), "%s: NaN did not unset it", name);
  }
  // The gst-launch syntax.
  gst_util_set_object_arg(G_OBJECT(e), "camera-pitch", "35");
  fail_unless(get_double(e, "camera-pitch") == 35);
  gst_util_set_object_arg(G_OBJECT(e), "camera-pitch", "nan");
  fail_unless(std::isnan(get_double(e, "camera-pitch")));
  gst_object_unref(e);
}
GST_END_TEST;

GST_START_TEST(test_distortion_and_target_parsing) {
  GstElement *e = new_usvpose();
  // (A GstValueArray holds one type: all doubles, or all integers.)
  set_array(e, "camera-distortion", {integer(1), integer(0), integer(0), integer(0), integer(2)});
  fail_unless(get_array(e, "camera-distortion") == std::vector<double>({1, 0, 0, 0, 2}));
  set_array(e, "camera-distortion", {dbl(-0.12), dbl(0.03), dbl(0), dbl(0.001), dbl(1)});
  fail_unless(get_array(e, "camera-distortion") == std::vector<double>({-0.12, 0.03, 0, 0.001, 1}),
              "distortion %s", array_string(get_array(e, "camera-distortion")).c_str());
  const std::vector<double> d = get_array(e, "camera-distortion");
  // Wrong count, wrong type: refused with a warning, unchanged.
  ASSERT_WARNING(set_array(e, "camera-distortion", {dbl(1), dbl(2), dbl(3), dbl(4)}));
  ASSERT_WARNING(set_array(e, "camera-distortion",
                           {dbl(1), dbl(2), dbl(3), dbl(4), dbl(5), dbl(6)}));
  ASSERT_WARNING(set_array(e, "camera-distortion", {str("1"), str("2"), str("x"), str("4"), str("5")}));
  ASSERT_WARNING(set_array(e, "camera-distortion", {dbl(1), dbl(2), dbl(NAN), dbl(4), dbl(5)}));
  fail_unless(get_array(e, "camera-distortion") == d);
  gst_util_set_object_arg(G_OBJECT(e), "camera-distortion", "<0.5, 0, 0, 0, 0>");
  fail_unless(get_array(e, "camera-distortion") == std::vector<double>({0.5, 0, 0, 0, 0}));
  set_array(e, "camera-distortion", {});
  fail_unless(get_array(e, "camera-distortion").empty(), "<> did not clear the distortion");

  set_array(e, "target", {integer(3), integer(4)});
  fail_unless(get_array(e, "target") == std::vector<double>({3, 4}));
  set_array(e, "target", {dbl(100.5), dbl(200)});
  fail_unless(get_array(e, "target") == std::vector<double>({100.5, 200}), "target %s",
              array_string(get_array(e, "target")).c_str());
  ASSERT_WARNING(set_array(e, "target", {dbl(1)}));
  ASSERT_WARNING(set_array(e, "target", {dbl(1), dbl(2), dbl(3)}));
  ASSERT_WARNING(set_array(e, "target", {str("a"), str("2")}));
  fail_unless(get_array(e, "target") == std::vector<double>({100.5, 200}));
  gst_util_set_object_arg(G_OBJECT(e), "target", "<640, 360>");
  fail_unless(get_array(e, "target") == std::vector<double>({640, 360}));
  gst_util_set_object_arg(G_OBJECT(e), "target", "<>");
  fail_unless(get_array(e, "target").empty(), "<> did not clear the target");
  gst_object_unref(e);
}
GST_END_TEST;

/* ---- the rules, without GStreamer ---- */

GST_START_TEST(test_effective_camera_latest_wins) {
  usvpose::CameraValues props, stream;
  uint64_t clock = 0;
  usvpose::CameraInfo c = usvpose::effective_camera(props, stream);
  fail_unless(!c.pitch && !c.roll && !c.hfov && !c.altitude && !c.heading && !c.latitude &&
              !c.longitude && !c.distortion);
  props.set(CameraField::Pitch, 20, ++clock);
  props.set(CameraField::Altitude, 50, ++clock);
  stream.set(CameraField::Pitch, 30, ++clock);  // the event after the property: it wins
  c = usvpose::effective_camera(props, stream);
  fail_unless(c.pitch == 30.0 && c.altitude == 50.0 && !c.hfov);
  props.set(CameraField::Pitch, 25, ++clock);  // a property set later wins again
  c = usvpose::effective_camera(props, stream);
  fail_unless(c.pitch == 25.0);
  stream.set(CameraField::Altitude, NAN, ++clock);  // an event's NaN: unknown
  c = usvpose::effective_camera(props, stream);
  fail_unless(!c.altitude);
  stream.set_distortion(std::array<double, 5>{0.1, 0, 0, 0, 0}, ++clock);
  c = usvpose::effective_camera(props, stream);
  fail_unless(c.distortion && (*c.distortion)[0] == 0.1);
  stream.clear();  // flush-stop: the properties' values again
  c = usvpose::effective_camera(props, stream);
  fail_unless(c.pitch == 25.0 && c.altitude == 50.0 && !c.distortion);
  fail_unless(c == usvpose::effective_camera(props, stream));
  props.set(CameraField::Roll, 1, ++clock);
  fail_if(c == usvpose::effective_camera(props, stream));

  fail_unless(usvpose::camera_value_ok(CameraField::Pitch, 0) &&
              !usvpose::camera_value_ok(CameraField::Pitch, 90) &&
              usvpose::camera_value_ok(CameraField::Pitch, NAN) &&
              !usvpose::camera_value_ok(CameraField::Hfov, 0) &&
              !usvpose::camera_value_ok(CameraField::Heading, 360) &&
              usvpose::camera_value_ok(CameraField::Roll, -180) &&
              !usvpose::camera_value_ok(CameraField::Altitude, INFINITY));
}
GST_END_TEST;

/* ---- the usvpose-camera event ---- */

GST_START_TEST(test_camera_event_forwarded_and_applied_from_next_buffer) {
  GeometryLog log;
  GstHarness *h = usvpose_harness();
  g_object_set(h->element, "camera-hfov", 80.0, nullptr);
  push_frame(h, boat(), 0);
  push_frame(h, boat(), kFrameDuration);
  forwarded_camera_events(h);
  fail_unless(gst_harness_push_event(
      h, camera_event(gst_structure_new("usvpose-camera", "camera-pitch", G_TYPE_DOUBLE, 30.0,
                                        "camera-altitude", G_TYPE_INT, 50, nullptr))));
  fail_unless_equals_int(forwarded_camera_events(h), 1);  // (a) it went on downstream
  push_frame(h, boat(), 2 * kFrameDuration);
  push_frame(h, boat(), 3 * kFrameDuration);

  const auto lines = log.lines();
  for (const auto &[frame, text] : lines) g_print("geometry from frame %" G_GUINT64_FORMAT ": %s\n", frame, text.c_str());
  fail_unless_equals_int(lines.size(), 2);
  // Frames 0 and 1 (buffers 1 and 2): the properties only.
  fail_unless_equals_uint64(lines[0].first, 0);
  fail_unless(has(lines[0].second, "camera-pitch=unknown") &&
              has(lines[0].second, "camera-hfov=80") &&
              has(lines[0].second, "camera-altitude=unknown"));
  // (b) From frame 2 (buffer 3) on, the event's fields, the property's hfov kept.
  fail_unless_equals_uint64(lines[1].first, 2);
  fail_unless(has(lines[1].second, "camera-pitch=30") &&
              has(lines[1].second, "camera-altitude=50") &&
              has(lines[1].second, "camera-hfov=80") && has(lines[1].second, "camera-roll=unknown"),
              "%s", lines[1].second.c_str());
  // The property still says what it was set to.
  fail_unless(std::isnan(get_double(h->element, "camera-pitch")));
  gst_harness_teardown(h);
}
GST_END_TEST;

GST_START_TEST(test_camera_event_property_later_flush_and_sticky) {
  GeometryLog log;
  GstHarness *h = usvpose_harness();
  g_object_set(h->element, "camera-pitch", 10.0, nullptr);
  push_frame(h, boat(), 0);                                                        // frame 0
  fail_unless(gst_harness_push_event(
      h, camera_event(gst_structure_new("usvpose-camera", "camera-pitch", G_TYPE_DOUBLE, 40.0,
                                        "camera-roll", G_TYPE_DOUBLE, 5.0, nullptr),
                      true)));
  push_frame(h, boat(), kFrameDuration);                                           // frame 1
  g_object_set(h->element, "camera-pitch", 20.0, nullptr);  // later than the event: wins
  push_frame(h, boat(), 2 * kFrameDuration);                                       // frame 2
  fail_unless(gst_harness_push_event(h, gst_event_new_flush_start()));
  fail_unless(gst_harness_push_event(h, gst_event_new_flush_stop(TRUE)));
  GstSegment seg;
  gst_segment_init(&seg, GST_FORMAT_TIME);
  fail_unless(gst_harness_push_event(h, gst_event_new_segment(&seg)));
  push_frame(h, boat(), 3 * kFrameDuration);                                       // frame 3
  fail_unless(forwarded_camera_events(h) >= 1);

  const auto lines = log.lines();
  for (const auto &[frame, text] : lines) g_print("geometry from frame %" G_GUINT64_FORMAT ": %s\n", frame, text.c_str());
  fail_unless_equals_int(lines.size(), 4);
  fail_unless(lines[0].first == 0 && has(lines[0].second, "camera-pitch=10 camera-roll=unknown"));
  fail_unless(lines[1].first == 1 && has(lines[1].second, "camera-pitch=40 camera-roll=5"));
  fail_unless(lines[2].first == 2 && has(lines[2].second, "camera-pitch=20 camera-roll=5"));
  // The flush forgot the event's roll; the property's pitch stays.
  fail_unless(lines[3].first == 3 && has(lines[3].second, "camera-pitch=20 camera-roll=unknown"),
              "%s", lines[3].second.c_str());
  gst_harness_teardown(h);
}
GST_END_TEST;

GST_START_TEST(test_camera_event_malformed_fields_warned_and_ignored) {
  GeometryLog log;
  GstHarness *h = usvpose_harness();
  GstBus *bus = attach_bus(h->element);
  push_frame(h, boat(), 0);
  count_warnings(bus);
  GValue dist = G_VALUE_INIT;
  g_value_init(&dist, GST_TYPE_ARRAY);
  for (double d : {0.1, 0.2, 0.0, 0.0, 0.3}) {
    GValue *v = dbl(d);
    gst_value_array_append_and_take_value(&dist, v);
    g_free(v);
  }
  GstStructure *s = gst_structure_new("usvpose-camera", "camera-pitch", G_TYPE_STRING, "thirty",
                                      "camera-roll", G_TYPE_DOUBLE, 500.0, "camera-hfov",
                                      G_TYPE_DOUBLE, 70.0, "camera-altitud", G_TYPE_DOUBLE, 9.0,
                                      nullptr);
  gst_structure_take_value(s, "camera-distortion", &dist);
  fail_unless(gst_harness_push_event(h, camera_event(s)));
  // A distortion of the wrong count, another event.
  GstStructure *s2 = gst_structure_from_string("usvpose-camera, camera-heading=(double)90, "
                                                "camera-distortion=(double)< 1.0, 2.0 >", nullptr);
  fail_unless(s2 != nullptr);
  fail_unless(gst_harness_push_event(h, camera_event(s2)));
  push_frame(h, boat(), kFrameDuration);

  std::vector<GstMessage *> warnings = pop_all(bus, GST_MESSAGE_WARNING);
  std::string all;
  for (GstMessage *m : warnings) {
    GError *err = nullptr;
    gst_message_parse_warning(m, &err, nullptr);
    g_print("warning: %s\n", err->message);
    all += std::string(err->message) + "\n";
    g_error_free(err);
  }
  unref_all(warnings);
  fail_unless(has(all, "\"camera-pitch\" is not a number"), "%s", all.c_str());
  fail_unless(has(all, "\"camera-roll\" is out of range"), "%s", all.c_str());
  fail_unless(has(all, "unknown field \"camera-altitud\""), "%s", all.c_str());
  fail_unless(has(all, "\"camera-distortion\" is malformed"), "%s", all.c_str());
  fail_if(has(all, "camera-hfov") || has(all, "camera-heading"), "%s", all.c_str());

  const auto lines = log.lines();
  fail_unless_equals_int(lines.size(), 2);
  fail_unless(lines[1].first == 1);
  const std::string &g = lines[1].second;
  fail_unless(has(g, "camera-pitch=unknown camera-roll=unknown camera-hfov=70") &&
                  has(g, "camera-heading=90") &&
                  has(g, "camera-distortion=<0.1, 0.2, 0, 0, 0.3>"),
              "%s", g.c_str());
  release_bus(bus);
  gst_harness_teardown(h);
}
GST_END_TEST;

/* ---- the target ---- */

GST_START_TEST(test_right_click_sets_target) {
  GeometryLog log;
  GstHarness *h = usvpose_harness();
  int notified = 0;
  g_signal_connect(h->element, "notify::target",
                   G_CALLBACK(+[](GObject *, GParamSpec *, gpointer n) { ++*static_cast<int *>(n); }),
                   &notified);
  set_roi(h->element, {300, 220, 50, 40});
  push_frame(h, boat(), 0);
  fail_unless(gst_harness_push_upstream_event(
      h, gst_navigation_event_new_mouse_button_press(3, 500.5, 100.25, GST_NAVIGATION_MODIFIER_NONE)));
  fail_unless(gst_harness_push_upstream_event(
      h, gst_navigation_event_new_mouse_button_release(3, 500.5, 100.25, GST_NAVIGATION_MODIFIER_NONE)));
  fail_unless_equals_int(notified, 1);
  fail_unless(get_array(h->element, "target") == std::vector<double>({500.5, 100.25}), "target %s",
              array_string(get_array(h->element, "target")).c_str());
  // The selection is not touched by the right button.
  fail_unless(get_roi(h->element) == std::vector<int>({300, 220, 50, 40}));
  // A left click with the paper's algorithm still selects nothing, and
  // leaves the target.
  fail_unless(gst_harness_push_upstream_event(
      h, gst_navigation_event_new_mouse_button_press(1, 10, 10, GST_NAVIGATION_MODIFIER_NONE)));
  fail_unless(gst_harness_push_upstream_event(
      h, gst_navigation_event_new_mouse_button_release(1, 10, 10, GST_NAVIGATION_MODIFIER_BUTTON1_MASK)));
  fail_unless(get_array(h->element, "target") == std::vector<double>({500.5, 100.25}));
  push_frame(h, boat(), kFrameDuration);
  const auto lines = log.lines();
  fail_unless(!lines.empty() && lines.back().first == 1 &&
                  has(lines.back().second, "target=(500.5, 100.25)"),
              "the target did not reach the estimator");
  gst_harness_teardown(h);
}
GST_END_TEST;

/* ---- the meta ---- */

namespace {
// The meta's layout before the pose on the water was added: the old fields
// must keep their offsets, so that code built against the old header reads
// them right.
struct OldLayout {
  GstMeta meta;
  guint64 frame;
  GstUsvPoseState state;
  gdouble x, y;
  gdouble theta;
  gboolean has_heading;
  gdouble heading;
  gdouble confidence;
  gdouble width, height;
};
}  // namespace

GST_START_TEST(test_meta_layout_keeps_old_offsets) {
#define SAME_OFFSET(f) \
  fail_unless_equals_int(offsetof(GstUsvPoseMeta, f), offsetof(OldLayout, f))
  SAME_OFFSET(meta);
  SAME_OFFSET(frame);
  SAME_OFFSET(state);
  SAME_OFFSET(x);
  SAME_OFFSET(y);
  SAME_OFFSET(theta);
  SAME_OFFSET(has_heading);
  SAME_OFFSET(heading);
  SAME_OFFSET(confidence);
  SAME_OFFSET(width);
  SAME_OFFSET(height);
#undef SAME_OFFSET
  // New fields after the old ones, the padding last.
  fail_unless(offsetof(GstUsvPoseMeta, has_velocity) >= sizeof(OldLayout));
  fail_unless(offsetof(GstUsvPoseMeta, _gst_reserved) > offsetof(GstUsvPoseMeta, target_range_px));
  fail_unless_equals_int(sizeof(GstUsvPoseMeta) - offsetof(GstUsvPoseMeta, _gst_reserved),
                         GST_PADDING * sizeof(gpointer));
  // A new meta starts with everything unknown.
  GstBuffer *b = gst_buffer_new();
  GstUsvPoseMeta *m = gst_buffer_add_usv_pose_meta(b);
  fail_unless(!m->has_velocity && !m->has_ground && !m->has_ground_heading &&
              !m->has_ground_speed && !m->has_geodetic && !m->has_target_bearing &&
              !m->has_target_range && !m->has_target_range_px);
  fail_unless(m->vx == 0 && m->ground_x == 0 && m->latitude == 0 && m->target_range_px == 0);
  gst_buffer_unref(b);
}
GST_END_TEST;

namespace {
void fill_all(GstUsvPoseMeta *m) {
  m->frame = 7;
  m->state = GST_USV_POSE_STATE_TRACKING;
  m->x = 99.5;
  m->y = 49.5;
  m->theta = 0.3;
  m->confidence = 0.8;
  m->width = 40;
  m->height = 16;
  m->has_velocity = TRUE;
  m->vx = 12.5;
  m->vy = -6.25;
  m->has_ground = TRUE;
  m->ground_x = 31.25;
  m->ground_y = -4.5;
  m->ground_theta = 0.7;
  m->has_ground_heading = TRUE;
  m->ground_heading = -2.5;
  m->has_ground_speed = TRUE;
  m->ground_speed = 1.75;
  m->has_geodetic = TRUE;
  m->latitude = 29.123456789;
  m->longitude = -95.987654321;
  m->has_target_bearing = TRUE;
  m->target_bearing = 0.25;
  m->has_target_range = TRUE;
  m->target_range = 55.5;
  m->has_target_range_px = TRUE;
  m->target_range_px = 120.0;
}
}  // namespace

GST_START_TEST(test_meta_transform_scales_velocity) {
  // A real videoscale, 200x100 -> 400x100: sx = 2, sy = 1.
  GstHarness *h = gst_harness_new("videoscale");
  gst_harness_set_caps_str(h, caps_string("BGR", 200, 100).c_str(), caps_string("BGR", 400, 100).c_str());
  GstBuffer *in = bgr_buffer(cv::Mat(100, 200, CV_8UC3, cv::Scalar(60, 80, 40)), 0);
  fill_all(gst_buffer_add_usv_pose_meta(in));
  GstBuffer *out = push_pull(h, in);
  const GstUsvPoseMeta m = pose_of(out);
  gst_buffer_unref(out);
  gst_harness_teardown(h);
  g_print("scaled: vx %g vy %g range_px %g ground (%g, %g, %g) bearing %g\n", m.vx, m.vy,
          m.target_range_px, m.ground_x, m.ground_y, m.ground_theta, m.target_bearing);
  fail_unless(m.has_velocity && std::fabs(m.vx - 25.0) < 1e-9 && std::fabs(m.vy + 6.25) < 1e-9);
  fail_unless(m.has_target_range_px && std::fabs(m.target_range_px - 120.0 * std::sqrt(2.0)) < 1e-9);
  fail_unless(std::fabs(m.x - 199.5) < 1e-9);
  // Not in pixels: as they were.
  fail_unless(m.has_ground && m.ground_x == 31.25 && m.ground_y == -4.5 && m.ground_theta == 0.7);
  fail_unless(m.has_ground_heading && m.ground_heading == -2.5);
  fail_unless(m.has_ground_speed && m.ground_speed == 1.75);
  fail_unless(m.has_geodetic && m.latitude == 29.123456789 && m.longitude == -95.987654321);
  fail_unless(m.has_target_bearing && m.target_bearing == 0.25);
  fail_unless(m.has_target_range && m.target_range == 55.5);
}
GST_END_TEST;

GST_START_TEST(test_meta_structure_known_fields_only) {
  GstBuffer *b = gst_buffer_new();
  GstUsvPoseMeta *m = gst_buffer_add_usv_pose_meta(b);
  fill_all(m);
  const char *names[] = {"vx", "vy", "ground_x", "ground_y", "ground_theta", "ground_heading",
                         "ground_speed", "latitude", "longitude", "target_bearing",
                         "target_range", "target_range_px"};
  const double values[] = {12.5, -6.25, 31.25, -4.5, 0.7, -2.5, 1.75, 29.123456789,
                           -95.987654321, 0.25, 55.5, 120.0};
  GstStructure *s = gst_usv_pose_meta_to_structure(m, "usv-pose");
  for (size_t i = 0; i < G_N_ELEMENTS(names); ++i) {
    gdouble v;
    fail_unless(gst_structure_get_double(s, names[i], &v) && v == values[i], "%s", names[i]);
  }
  gst_structure_free(s);
  // Unknown: absent. One flag at a time.
  gboolean *flags[] = {&m->has_velocity,     &m->has_ground,         &m->has_ground_heading,
                       &m->has_ground_speed, &m->has_geodetic,       &m->has_target_bearing,
                       &m->has_target_range, &m->has_target_range_px};
  const std::vector<std::vector<const char *>> gone = {
      {"vx", "vy"},    {"ground_x", "ground_y", "ground_theta"}, {"ground_heading"},
      {"ground_speed"}, {"latitude", "longitude"},             {"target_bearing"},
      {"target_range"}, {"target_range_px"}};
  for (size_t i = 0; i < G_N_ELEMENTS(flags); ++i) {
    *flags[i] = FALSE;
    s = gst_usv_pose_meta_to_structure(m, "usv-pose");
    for (const char *n : gone[i]) fail_if(gst_structure_has_field(s, n), "%s with its flag off", n);
    gst_structure_free(s);
  }
  s = gst_usv_pose_meta_to_structure(m, "usv-pose");
  for (const char *n : names) fail_if(gst_structure_has_field(s, n), "%s", n);
  fail_unless(gst_structure_has_field(s, "x") && gst_structure_has_field(s, "height"));
  gst_structure_free(s);
  gst_buffer_unref(b);
}
GST_END_TEST;

/* ---- the pose log ---- */

namespace {
const char *const kOldFields[] = {"frame", "pts", "state", "x", "y", "theta", "heading",
                                  "confidence", "width", "height"};
const char *const kNewFields[] = {"vx", "vy", "ground_x", "ground_y", "ground_theta",
                                  "ground_heading", "ground_speed", "latitude", "longitude",
                                  "target_bearing", "target_range", "target_range_px"};

// The keys of a flat JSON object line, in order, with their raw values.
std::vector<std::pair<std::string, std::string>> fields_of(const std::string &line) {
  std::vector<std::pair<std::string, std::string>> out;
  size_t i = 1;
  while (i < line.size() && line[i] == '"') {
    const size_t end = line.find('"', i + 1);
    const std::string key = line.substr(i + 1, end - i - 1);
    size_t v = end + 2, stop = v;
    if (line[v] == '"')
      stop = line.find('"', v + 1) + 1;
    else
      stop = line.find_first_of(",}", v);
    out.emplace_back(key, line.substr(v, stop - v));
    i = stop + 1;
  }
  return out;
}
}  // namespace

GST_START_TEST(test_log_line_new_fields) {
  GstBuffer *b = gst_buffer_new();
  GstUsvPoseMeta *m = gst_buffer_add_usv_pose_meta(b);
  fill_all(m);
  const std::string line = usvpose::pose_log_line(*m, 1000);
  g_print("%s\n", line.c_str());
  const auto f = fields_of(line);
  fail_unless_equals_int(f.size(), G_N_ELEMENTS(kOldFields) + G_N_ELEMENTS(kNewFields));
  for (size_t i = 0; i < G_N_ELEMENTS(kOldFields); ++i)
    fail_unless_equals_string(f[i].first.c_str(), kOldFields[i]);
  for (size_t i = 0; i < G_N_ELEMENTS(kNewFields); ++i)
    fail_unless_equals_string(f[G_N_ELEMENTS(kOldFields) + i].first.c_str(), kNewFields[i]);
  const std::string head =
      "{\"frame\":7,\"pts\":1000,\"state\":\"tracking\",\"x\":99.500000,\"y\":49.500000,"
      "\"theta\":0.300000,\"heading\":null,\"confidence\":0.800000,\"width\":40.000000,"
      "\"height\":16.000000,";
  fail_unless(line.compare(0, head.size(), head) == 0, "the old fields changed: %s", line.c_str());
  fail_unless(has(line, "\"vx\":12.500000,\"vy\":-6.250000,\"ground_x\":31.250000,"
                        "\"ground_y\":-4.500000,\"ground_theta\":0.700000,"
                        "\"ground_heading\":-2.500000,\"ground_speed\":1.750000,"
                        "\"latitude\":29.12345679,\"longitude\":-95.98765432,"
                        "\"target_bearing\":0.250000,\"target_range\":55.500000,"
                        "\"target_range_px\":120.000000}"),
              "%s", line.c_str());
  // Unknown: null, each on its own flag.
  m->has_ground = FALSE;
  m->has_geodetic = FALSE;
  const std::string partial = usvpose::pose_log_line(*m, 1000);
  fail_unless(has(partial, "\"ground_x\":null,\"ground_y\":null,\"ground_theta\":null,"
                           "\"ground_heading\":-2.500000") &&
                  has(partial, "\"latitude\":null,\"longitude\":null,\"target_bearing\":0.25"),
              "%s", partial.c_str());
  gst_buffer_unref(b);
}
GST_END_TEST;

GST_START_TEST(test_log_of_element_has_new_fields_null_when_unknown) {
  // No camera, no target, thresholding (no velocity): every new field null,
  // in order, after the old ones.
  gchar *dir = g_dir_make_tmp("usvpose-geometry-XXXXXX", nullptr);
  const std::string path = std::string(dir) + "/poses.jsonl";
  GstHarness *h = usvpose_harness(
      [&](GstElement *e) { g_object_set(e, "pose-log", path.c_str(), nullptr); });
  push_frame(h, boat(), 0);
  push_frame(h, cv::Mat(kHeight, kWidth, CV_8UC3, cv::Scalar(120, 90, 30)), kFrameDuration);
  gst_harness_teardown(h);
  std::ifstream in(path);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    const auto f = fields_of(line);
    fail_unless_equals_int(f.size(), G_N_ELEMENTS(kOldFields) + G_N_ELEMENTS(kNewFields));
    for (size_t i = 0; i < f.size(); ++i) {
      const char *want = i < G_N_ELEMENTS(kOldFields) ? kOldFields[i]
                                                      : kNewFields[i - G_N_ELEMENTS(kOldFields)];
      fail_unless_equals_string(f[i].first.c_str(), want);
      if (i >= G_N_ELEMENTS(kOldFields))
        fail_unless_equals_string(f[i].second.c_str(), "null");
    }
    fail_unless(n > 0 || f[2].second == "\"tracking\"", "%s", line.c_str());
    ++n;
  }
  fail_unless_equals_int(n, 2);
  g_unlink(path.c_str());
  g_rmdir(dir);
  g_free(dir);
}
GST_END_TEST;

static Suite *usvpose_geometry_suite(void) {
  Suite *s = suite_create("usvpose-geometry");
  TCase *tc = tcase_create("geometry");
  suite_add_tcase(s, tc);
  tcase_add_test(tc, test_camera_properties_default_unknown);
  tcase_add_test(tc, test_camera_properties_round_trip_and_ranges);
  tcase_add_test(tc, test_distortion_and_target_parsing);
  tcase_add_test(tc, test_effective_camera_latest_wins);
  tcase_add_test(tc, test_camera_event_forwarded_and_applied_from_next_buffer);
  tcase_add_test(tc, test_camera_event_property_later_flush_and_sticky);
  tcase_add_test(tc, test_camera_event_malformed_fields_warned_and_ignored);
  tcase_add_test(tc, test_right_click_sets_target);
  tcase_add_test(tc, test_meta_layout_keeps_old_offsets);
  tcase_add_test(tc, test_meta_transform_scales_velocity);
  tcase_add_test(tc, test_meta_structure_known_fields_only);
  tcase_add_test(tc, test_log_line_new_fields);
  tcase_add_test(tc, test_log_of_element_has_new_fields_null_when_unknown);
  return s;
}

GST_CHECK_MAIN(usvpose_geometry);
