/**
 * SECTION:element-usvpose
 * @title: usvpose
 *
 * Finds a red rescue boat (an unmanned surface vehicle, USV) in video from a
 * drone and reports its pose — image position and orientation — on every
 * frame. It builds on the hue-based method of Dufek & Murphy, "Visual Pose
 * Estimation of Rescue Unmanned Surface Vehicle From Unmanned Aerial System":
 *
 * - `algorithm=hybrid` (the default) needs no selection and no tuning. It
 *   looks for blobs of the hue range (red by default) in the whole frame
 *   (the bow and stern of a hull its deck splits apart as one blob),
 *   under the scene's own white balance and chroma statistics (the
 *   saturation, value, blur, equalize, erode, dilate and histogram-bins
 *   properties are the paper algorithms' and do not apply), follows several
 *   hypotheses for the first frames, chooses the boat by its colour, size,
 *   shape and motion — only a painted blob (saturated before the white
 *   balance as well as after it) with water, the frame's most common
 *   colour, on every side of it (on a ring of the blob's own shape, so a
 *   long roof on a far shore is seen beside its trees); a track is held
 *   while it has water on all sides but one, and one lost for having none
 *   was not the boat: its colours are forgotten —, tracks it with a
 *   constant-velocity Kalman filter over the buffer timestamps, and finds
 *   it again after a loss (at any size from the one it was lost at to its
 *   longest of late: a swell or the frame's side hides a hull bit by bit;
 *   a blob taken again while much shorter than that, which may be another
 *   red thing such as a person beside it, has its confidence lowered for
 *   up to about 3 s). A selection (the
 *   `roi` property, a drag or a click in the video window) is a hint: the
 *   blob in or nearest to it is taken. The state is `searching` until the
 *   boat is found, `tracking` while it is held (coasting on the prediction
 *   for up to 4 frames without confirmation, with a falling confidence;
 *   a hull of up to 64 px whose colour is gone, against a low sun or
 *   through the codec, is followed by its dark silhouette for up to 5 s
 *   after its colour was last seen, below confidence 0.5, but never taken
 *   by it), `lost` after that or when it leaves the picture. Its confidence reaches
 *   0.5 only when colour, size, position and motion all fit; the motion
 *   counts against the picture around the blob (followed by optical flow,
 *   farther out where calm water around it has nothing to follow), so a
 *   roof or a buoy that the drone's own flight moves across the picture
 *   stays below 0.5, as do steps that only scatter as much as a moored
 *   buoy's (what chance adds to their sum does not count), and a boat the
 *   drone follows, still in the picture
 *   with the water streaming past it, passes. The position is the whole boat's: the hull
 *   and what is darker than the water around it (the motor), its side in
 *   deep shade included; where the hull
 *   touches another red thing in the picture (a person in a vest it comes
 *   to), the hull's own pixels as last seen on their own, laid on the blob.
 * - `algorithm=thresholding` (the paper's) works from the first frame: blur,
 *   HSV, value equalization, the hue/saturation/value range, erosion,
 *   dilation, and the centroid of the largest contour.
 * - `algorithm=histogramming` (the paper's) builds a hue histogram of a
 *   selection (the `roi` property, or a mouse drag in the video window) and
 *   follows it with CamShift over the back-projection gated by saturation
 *   and value. Without a selection its state stays `idle`, and one warning
 *   says "No selection: drag a box in the video window or set roi.".
 *
 * The axis of the blob (`orientation`: ellipse fit, minimum-area rectangle,
 * line fit or PCA) gives theta. Angles are radians in image coordinates (x
 * right, y down, measured from +x toward +y); theta lies in (-pi/2, pi/2].
 *
 * Every buffer leaves with a #GstUsvPoseMeta (rescaled by videoscale with
 * pixel centres at integer coordinates, x' = (x + 0.5) * sx - 0.5); a buffer
 * with a pose (tracking) also carries a #GstVideoRegionOfInterestMeta of
 * type `usv` whose `usv-pose` param holds the fields below (a ROI is a
 * detection: frames without a pose have none). With `silent=false` each
 * frame's pose log line goes into `last-message`, which `gst-launch-1.0 -v`
 * prints. With `post-messages` an element message `usvpose` is posted
 * per frame with the fields `timestamp`, `stream-time`, `running-time`,
 * `duration` (guint64, ns), `frame` (guint64), `state` (string: idle,
 * searching, tracking, lost) and, when tracking, `x`, `y`, `theta`, `width`,
 * `height` (gdouble) plus `confidence` (gdouble) and `heading` (gdouble, only
 * when known), then those of `vx`, `vy`, `ground_x`, `ground_y`,
 * `ground_theta`, `ground_heading`, `ground_speed`, `latitude`, `longitude`,
 * `target_bearing`, `target_range`, `target_range_px` (gdouble) that are
 * known. On every change of state, whatever `post-messages` says, an
 * element message `usvpose-state` is posted with `frame` (guint64),
 * `timestamp` (guint64, the buffer's PTS in ns), `old-state`, `new-state`
 * (strings) and `reason` (string, e.g. "acquired", "selection", "lost: not
 * confirmed for 5 frames", "lost: left the frame", "re-acquired near the
 * prediction"). With `pose-log` one JSON object per frame is appended to a file:
 *
 * |[
 * {"frame":0,"pts":0,"state":"tracking","x":965.9,"y":564.3,"theta":-0.27,"heading":null,"confidence":0.93,"width":48.0,"height":21.5,"vx":null,"vy":null,"ground_x":null,"ground_y":null,"ground_theta":null,"ground_heading":null,"ground_speed":null,"latitude":null,"longitude":null,"target_bearing":null,"target_range":null,"target_range_px":null}
 * ]|
 *
 * With the camera known — `camera-pitch` (from nadir), `camera-roll`,
 * `camera-hfov` (degrees) and `camera-altitude` (m), optionally
 * `camera-distortion` — a tracked pose is also given on the water:
 * `ground_x`, `ground_y` (m; origin at the camera's nadir point on the
 * water, x forward along the horizontal look direction, y right),
 * `ground_theta`, `ground_heading` (rad from forward toward right, or from
 * north with `camera-heading`) and `ground_speed` (m/s relative to the nadir
 * point); with `camera-latitude`, `camera-longitude` and `camera-heading`,
 * `latitude` and `longitude`. With a `target` point (`<x, y>` in input
 * pixels; a right-click in the video window sets it) the pose has
 * `target_bearing` (rad relative to the bow, + to starboard),
 * `target_range_px` and, with the camera, `target_range` (m). The hybrid
 * algorithm also reports the image velocity `vx`, `vy` (px/s). Unknown
 * values are absent from the structures and null in the log; the camera
 * properties are NaN when unknown.
 *
 * The camera can also come with the video: a serialized custom downstream
 * event (GST_EVENT_CUSTOM_DOWNSTREAM or GST_EVENT_CUSTOM_DOWNSTREAM_STICKY)
 * whose structure is named `usvpose-camera` and holds any of the fields
 * camera-pitch, camera-roll, camera-hfov, camera-altitude, camera-heading,
 * camera-latitude, camera-longitude (doubles or integers; NaN: unknown) and
 * camera-distortion (an array). The fields it carries apply from the next
 * buffer on, the others stay as they were; per field the latest of event
 * and property applies. A flush-stop or a stop forgets the event's values
 * (a caps change keeps them). A malformed or unknown field is warned about
 * and ignored. The event goes on downstream.
 *
 * |[
 * GstStructure *s = gst_structure_new ("usvpose-camera",
 *     "camera-pitch", G_TYPE_DOUBLE, 30.0, "camera-altitude", G_TYPE_DOUBLE, 40.0, NULL);
 * gst_pad_send_event (usvpose_sink_pad, gst_event_new_custom (GST_EVENT_CUSTOM_DOWNSTREAM, s));
 * ]|
 *
 * The overlay (`overlay` flags) draws a crosshair, the fitted ellipse or box,
 * the axis, the heading arrow when known, the target point (and a line from
 * the boat to it while tracking) and a label, in the frame's own
 * format, with line widths and text scaled to the frame. When downstream
 * announces (in its allocation answer) that it blends
 * #GstVideoOverlayComposition metas, the overlay is attached as such a meta
 * instead and the pixels are left alone; `view=mask` or `view=backprojection` replaces the picture with the
 * algorithm's binary map or the back-projection.
 *
 * The decoders' formats go in without a videoconvert: I420, NV12, NV21,
 * Y42B, Y444 (4:4:4 H.264) and the packed RGB ones. GRAY8 is accepted but
 * has no colour to find the boat by: one warning, and the state stays idle.
 *
 * QoS is off by default (`qos=false`) so that late frames are still
 * analysed and logged; set `qos=true` to let a live sink drop them.
 *
 * Flushing, EOS and caps changes reset the per-stream state (the track,
 * whether the boat was seen, hybrid's hypotheses and learned hue model); the
 * histogramming hue model built from a selection is kept. A DISCONT buffer
 * keeps hybrid's track where it was but forgets its velocity.
 *
 * ## Example launch lines
 * |[
 * gst-launch-1.0 -v filesrc location=in.mp4 ! decodebin ! usvpose silent=false ! fakesink
 * ]| Prints every frame's pose on the terminal.
 * |[
 * gst-launch-1.0 -e filesrc location=in.mp4 ! qtdemux ! h264parse ! avdec_h264 ! \
 *     usvpose pose-log=poses.jsonl ! videoconvert ! x264enc ! mp4mux ! filesink location=out.mp4
 * ]| Annotates a recording with the default (hybrid) algorithm and writes the
 * pose log.
 * |[
 * gst-launch-1.0 rtspsrc location=rtsp://127.0.0.1:8554/drone latency=200 ! decodebin ! \
 *     usvpose post-messages=true ! videoconvert ! autovideosink
 * ]| Live view: the boat is found by itself; a click on it or a drag around it
 * in the window points it out.
 */

#include "gstusvpose.h"

#include <algorithm>
#include <array>
#include <cstring>
#include <initializer_list>
#include <atomic>
#include <cmath>
#include <exception>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <gst/video/gstvideometa.h>
#include <gst/video/navigation.h>
#include <gst/video/video.h>
#include <gst/usvpose/usvposemeta.h>

#include "estimator.h"
#include "geometry.h"
#include "overlay.h"
#include "poselog.h"
#include "surround.h"
#include "videoframe.h"

GST_DEBUG_CATEGORY_STATIC(gst_usv_pose_debug);
#define GST_CAT_DEFAULT gst_usv_pose_debug

using usvpose::Algorithm;
using usvpose::Orientation;

enum class View { Frame, Mask, Backprojection };

namespace {

const usvpose::Settings kDefaults;
constexpr unsigned DEFAULT_OVERLAY = usvpose::OVERLAY_CROSSHAIR | usvpose::OVERLAY_SHAPE |
                                     usvpose::OVERLAY_AXIS | usvpose::OVERLAY_HEADING |
                                     usvpose::OVERLAY_LABEL | usvpose::OVERLAY_TARGET;
constexpr View DEFAULT_VIEW = View::Frame;
constexpr gboolean DEFAULT_POST_MESSAGES = FALSE;
constexpr gboolean DEFAULT_SILENT = TRUE;

// Everything a user can set; copied once per frame under the object lock.
struct Config {
  usvpose::Settings settings;
  std::optional<cv::Rect> roi;  // in input pixels, as set
  guint roi_generation = 0;     // bumped on every set, even to the same value
  unsigned overlay = DEFAULT_OVERLAY;
  View view = DEFAULT_VIEW;
  bool post_messages = DEFAULT_POST_MESSAGES;
  bool silent = DEFAULT_SILENT;
  std::string pose_log;
  // The camera as the properties and as the stream's usvpose-camera events
  // give it (the latter cleared on flush-stop and stop), stamped from
  // camera_clock: per field the later one applies (geometry.h).
  usvpose::CameraValues camera_props, camera_stream;
  uint64_t camera_clock = 0;
  std::optional<cv::Point2d> target;  // in input pixels
};

}  // namespace

struct GstUsvPosePrivate {
  Config config;  // guarded by the object lock
  std::string last_message;  // guarded by the object lock; empty: none yet

  // Mouse drag from GstNavigation events (guarded by the object lock).
  bool dragging = false;
  double drag_x = 0, drag_y = 0;

  // Streaming-thread state, built in start/set_info, dropped in stop.
  usvpose::PoseEstimator estimator;
  guint roi_applied = 0;
  guint64 frame = 0;
  GstUsvPoseState last_state = GST_USV_POSE_STATE_IDLE;  // for usvpose-state messages
  usvpose::PoseLog log;
  // Whether downstream blends GstVideoOverlayComposition metas (asked on the
  // first frame after caps or a reconfigure event); then the overlay goes
  // there, not into the pixels.
  std::atomic<bool> composition_checked{false};
  bool use_composition = false;
  cv::Mat canvas;
  usvpose::SpareMemory spare;  // what frames drawn into are copied to
  View shown_view = DEFAULT_VIEW;  // the view of the previous frame
  bool warned_empty_view = false;  // warned about an empty map since it was chosen
  bool warned_no_selection = false;  // histogramming without a selection, since start
  bool warned_no_colour = false;     // a GRAY8 stream, since its caps
  // The geometry of the last frame, to log its changes.
  bool geometry_logged = false;
  usvpose::CameraInfo last_camera;
  std::optional<cv::Point2d> last_target;
};

struct _GstUsvPose {
  GstVideoFilter parent;
  GstUsvPosePrivate *priv;
};

enum {
  PROP_0,
  PROP_ALGORITHM,
  PROP_ORIENTATION,
  PROP_ROI,
  PROP_HUE_MIN,
  PROP_HUE_MAX,
  PROP_SATURATION_MIN,
  PROP_SATURATION_MAX,
  PROP_VALUE_MIN,
  PROP_VALUE_MAX,
  PROP_BLUR,
  PROP_EQUALIZE,
  PROP_ERODE_SIZE,
  PROP_ERODE_ITERATIONS,
  PROP_DILATE_SIZE,
  PROP_DILATE_ITERATIONS,
  PROP_HISTOGRAM_BINS,
  PROP_OVERLAY,
  PROP_VIEW,
  PROP_POST_MESSAGES,
  PROP_POSE_LOG,
  PROP_SILENT,
  PROP_LAST_MESSAGE,
  // PROP_CAMERA_PITCH + int(CameraField) for the scalar camera fields.
  PROP_CAMERA_PITCH,
  PROP_CAMERA_ROLL,
  PROP_CAMERA_HFOV,
  PROP_CAMERA_ALTITUDE,
  PROP_CAMERA_HEADING,
  PROP_CAMERA_LATITUDE,
  PROP_CAMERA_LONGITUDE,
  PROP_CAMERA_DISTORTION,
  PROP_TARGET,
  N_PROPS
};

static_assert(PROP_CAMERA_DISTORTION - PROP_CAMERA_PITCH == int(usvpose::CameraField::Distortion),
              "the camera properties follow the CameraField order");

static GParamSpec *properties[N_PROPS];

#define gst_usv_pose_parent_class parent_class
G_DEFINE_TYPE(GstUsvPose, gst_usv_pose, GST_TYPE_VIDEO_FILTER);
GST_ELEMENT_REGISTER_DEFINE_WITH_CODE(usvpose, "usvpose", GST_RANK_NONE, GST_TYPE_USV_POSE,
                                      GST_DEBUG_CATEGORY_INIT(gst_usv_pose_debug, "usvpose", 0,
                                                              "rescue boat pose estimation"));

static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE(
    "sink", GST_PAD_SINK, GST_PAD_ALWAYS, GST_STATIC_CAPS(GST_VIDEO_CAPS_MAKE(USVPOSE_VIDEO_FORMATS)));
static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE(
    "src", GST_PAD_SRC, GST_PAD_ALWAYS, GST_STATIC_CAPS(GST_VIDEO_CAPS_MAKE(USVPOSE_VIDEO_FORMATS)));

/* ---- enum and flags types ---- */

// Registers an enum (GEnumValue, g_enum_register_static) or flags
// (GFlagsValue, g_flags_register_static) type once, thread-safely.
template <typename Value, GType (*Register)(const gchar *, const Value *)>
static GType register_once(gsize *type, const char *name, const Value *values) {
  if (g_once_init_enter(type)) g_once_init_leave(type, Register(name, values));
  return GType(*type);
}

#define GST_TYPE_USV_POSE_ALGORITHM (gst_usv_pose_algorithm_get_type())
static GType gst_usv_pose_algorithm_get_type(void) {
  static gsize type = 0;
  static const GEnumValue values[] = {
      {int(Algorithm::Thresholding), "Hue/saturation/value range, morphology, largest contour",
       "thresholding"},
      {int(Algorithm::Histogramming), "Hue histogram of the selection, back-projection, CamShift",
       "histogramming"},
      {int(Algorithm::Hybrid),
       "Finds the boat by itself from the hue range, tracks it with a motion model, recovers it",
       "hybrid"},
      {0, nullptr, nullptr}};
  return register_once<GEnumValue, g_enum_register_static>(&type, "GstUsvPoseAlgorithm", values);
}

#define GST_TYPE_USV_POSE_ORIENTATION (gst_usv_pose_orientation_get_type())
static GType gst_usv_pose_orientation_get_type(void) {
  static gsize type = 0;
  static const GEnumValue values[] = {
      {int(Orientation::Ellipse), "Major axis of the fitted ellipse (fitEllipse)", "ellipse"},
      {int(Orientation::Rectangle), "Long side of the minimum-area rectangle (minAreaRect)", "rectangle"},
      {int(Orientation::Line), "Least-squares line through the outline (fitLine)", "line"},
      {int(Orientation::Pca), "First principal component of the blob's pixels", "pca"},
      {0, nullptr, nullptr}};
  return register_once<GEnumValue, g_enum_register_static>(&type, "GstUsvPoseOrientation", values);
}

#define GST_TYPE_USV_POSE_VIEW (gst_usv_pose_view_get_type())
static GType gst_usv_pose_view_get_type(void) {
  static gsize type = 0;
  static const GEnumValue values[] = {
      {int(View::Frame), "The input picture", "frame"},
      {int(View::Mask), "The binary map the position comes from (thresholding: after morphology; "
                        "histogramming: the saturation/value gate; hybrid: hull pixels, grey "
                        "for the weak ones)", "mask"},
      {int(View::Backprojection), "The gated hue back-projection (histogramming; black otherwise)",
       "backprojection"},
      {0, nullptr, nullptr}};
  return register_once<GEnumValue, g_enum_register_static>(&type, "GstUsvPoseView", values);
}

#define GST_TYPE_USV_POSE_OVERLAY (gst_usv_pose_overlay_get_type())
static GType gst_usv_pose_overlay_get_type(void) {
  static gsize type = 0;
  static const GFlagsValue values[] = {
      {usvpose::OVERLAY_CROSSHAIR, "Crosshair at the centroid", "crosshair"},
      {usvpose::OVERLAY_SHAPE, "Fitted ellipse (or box with orientation=rectangle)", "shape"},
      {usvpose::OVERLAY_AXIS, "Axis line through the centroid", "axis"},
      {usvpose::OVERLAY_HEADING, "Heading arrow, when the heading is known", "heading"},
      {usvpose::OVERLAY_LABEL, "Text label with state and pose", "label"},
      {usvpose::OVERLAY_TARGET, "The target point (circle) and, while tracking, a line from the "
                                "boat to it", "target"},
      {0, nullptr, nullptr}};
  return register_once<GFlagsValue, g_flags_register_static>(&type, "GstUsvPoseOverlay", values);
}

/* ---- properties ---- */

static int *int_field(usvpose::Settings &s, guint prop_id) {
  switch (prop_id) {
    case PROP_HUE_MIN: return &s.hue_min;
    case PROP_HUE_MAX: return &s.hue_max;
    case PROP_SATURATION_MIN: return &s.saturation_min;
    case PROP_SATURATION_MAX: return &s.saturation_max;
    case PROP_VALUE_MIN: return &s.value_min;
    case PROP_VALUE_MAX: return &s.value_max;
    case PROP_BLUR: return &s.blur;
    case PROP_ERODE_SIZE: return &s.erode_size;
    case PROP_ERODE_ITERATIONS: return &s.erode_iterations;
    case PROP_DILATE_SIZE: return &s.dilate_size;
    case PROP_DILATE_ITERATIONS: return &s.dilate_iterations;
    case PROP_HISTOGRAM_BINS: return &s.histogram_bins;
    default: return nullptr;
  }
}

// Parses the roi GstValueArray: empty clears, <x, y, w, h> with w, h > 0 sets.
static bool parse_roi(const GValue *value, std::optional<cv::Rect> &roi, std::string &why) {
  const guint n = gst_value_array_get_size(value);
  if (n == 0) {
    roi.reset();
    return true;
  }
  if (n != 4) {
    why = "roi needs 4 values <x, y, width, height>, got " + std::to_string(n);
    return false;
  }
  int v[4];
  for (guint i = 0; i < 4; ++i) {
    const GValue *e = gst_value_array_get_value(value, i);
    if (!G_VALUE_HOLDS_INT(e)) {
      why = "roi values must be integers";
      return false;
    }
    v[i] = g_value_get_int(e);
  }
  if (v[2] <= 0 || v[3] <= 0) {
    why = "roi width and height must be positive, got " + std::to_string(v[2]) + "x" +
          std::to_string(v[3]);
    return false;
  }
  roi = cv::Rect(v[0], v[1], v[2], v[3]);
  return true;
}

// Reads a number of a GstValueArray element or a structure field: a double,
// or any integer type.
static bool number_of(const GValue *v, double &out) {
  if (G_VALUE_HOLDS_DOUBLE(v)) out = g_value_get_double(v);
  else if (G_VALUE_HOLDS_FLOAT(v)) out = g_value_get_float(v);
  else if (G_VALUE_HOLDS_INT(v)) out = g_value_get_int(v);
  else if (G_VALUE_HOLDS_UINT(v)) out = g_value_get_uint(v);
  else if (G_VALUE_HOLDS_INT64(v)) out = double(g_value_get_int64(v));
  else if (G_VALUE_HOLDS_UINT64(v)) out = double(g_value_get_uint64(v));
  else return false;
  return true;
}

// Parses a GstValueArray of `n` finite numbers (doubles or ints) into `out`;
// an empty array gives an empty `out`. `what` names it in `why`.
static bool parse_numbers(const GValue *value, guint n, const char *what, const char *shape,
                          std::vector<double> &out, std::string &why) {
  out.clear();
  if (!GST_VALUE_HOLDS_ARRAY(value)) {
    why = std::string(what) + " needs an array " + shape;
    return false;
  }
  const guint got = gst_value_array_get_size(value);
  if (got == 0) return true;
  if (got != n) {
    why = std::string(what) + " needs " + std::to_string(n) + " values " + shape + ", got " +
          std::to_string(got);
    return false;
  }
  for (guint i = 0; i < n; ++i) {
    double d;
    if (!number_of(gst_value_array_get_value(value, i), d) || !std::isfinite(d)) {
      why = std::string(what) + " values must be finite numbers";
      return false;
    }
    out.push_back(d);
  }
  return true;
}

// camera-distortion: <k1, k2, p1, p2, k3>, or <> for none.
static bool parse_distortion(const GValue *value, std::optional<std::array<double, 5>> &d,
                             std::string &why) {
  std::vector<double> v;
  if (!parse_numbers(value, 5, "camera-distortion", "<k1, k2, p1, p2, k3>", v, why)) return false;
  if (v.empty())
    d.reset();
  else
    d = std::array<double, 5>{v[0], v[1], v[2], v[3], v[4]};
  return true;
}

// target: <x, y> in input pixels, or <> for none.
static bool parse_target(const GValue *value, std::optional<cv::Point2d> &t, std::string &why) {
  std::vector<double> v;
  if (!parse_numbers(value, 2, "target", "<x, y>", v, why)) return false;
  if (v.empty())
    t.reset();
  else
    t = cv::Point2d(v[0], v[1]);
  return true;
}

static void append_double(GValue *array, double d) {
  GValue e = G_VALUE_INIT;
  g_value_init(&e, G_TYPE_DOUBLE);
  g_value_set_double(&e, d);
  gst_value_array_append_and_take_value(array, &e);
}

static void set_roi_locked(GstUsvPose *self, const std::optional<cv::Rect> &roi) {
  Config &c = self->priv->config;
  c.roi = roi;
  c.roi_generation++;
}

static void gst_usv_pose_set_property(GObject *object, guint prop_id, const GValue *value,
                                      GParamSpec *pspec) {
  GstUsvPose *self = GST_USV_POSE(object);
  Config &c = self->priv->config;

  GST_OBJECT_LOCK(self);
  if (int *field = int_field(c.settings, prop_id)) {
    const int v = g_value_get_int(value);
    if (prop_id == PROP_BLUR && v != 0 && v % 2 == 0) {
      GST_OBJECT_UNLOCK(self);
      g_warning("usvpose: blur must be odd (or 0 for off); %d rejected", v);
      return;
    }
    GST_DEBUG_OBJECT(self, "%s: %d -> %d", pspec->name, *field, v);
    *field = v;
    GST_OBJECT_UNLOCK(self);
    return;
  }
  if (prop_id >= PROP_CAMERA_PITCH && prop_id < PROP_CAMERA_DISTORTION) {
    // GLib checked the closed range (NaN passes: it means unknown); an open
    // bound (pitch -90 or 90, hfov 0 or 180, altitude 0, heading 360) is refused
    // here, as GLib refuses the rest.
    const auto f = usvpose::CameraField(prop_id - PROP_CAMERA_PITCH);
    const double v = g_value_get_double(value);
    if (!usvpose::camera_value_ok(f, v)) {
      GST_OBJECT_UNLOCK(self);
      g_warning("usvpose: %s must be in %s (NaN: unknown); %g rejected", pspec->name,
                usvpose::camera_range_text(f).c_str(), v);
      return;
    }
    c.camera_props.set(f, v, ++c.camera_clock);
    GST_DEBUG_OBJECT(self, "%s -> %g", pspec->name, g_value_get_double(value));
    GST_OBJECT_UNLOCK(self);
    return;
  }
  switch (prop_id) {
    case PROP_CAMERA_DISTORTION: {
      std::optional<std::array<double, 5>> d;
      std::string why;
      if (!parse_distortion(value, d, why)) {
        GST_OBJECT_UNLOCK(self);
        g_warning("usvpose: %s; camera-distortion left unchanged", why.c_str());
        return;
      }
      c.camera_props.set_distortion(d, ++c.camera_clock);
      break;
    }
    case PROP_TARGET: {
      std::optional<cv::Point2d> t;
      std::string why;
      if (!parse_target(value, t, why)) {
        GST_OBJECT_UNLOCK(self);
        g_warning("usvpose: %s; target left unchanged", why.c_str());
        return;
      }
      c.target = t;
      break;
    }
    case PROP_ALGORITHM:
      c.settings.algorithm = Algorithm(g_value_get_enum(value));
      break;
    case PROP_ORIENTATION:
      c.settings.orientation = Orientation(g_value_get_enum(value));
      break;
    case PROP_ROI: {
      std::optional<cv::Rect> roi;
      std::string why;
      if (!parse_roi(value, roi, why)) {
        GST_OBJECT_UNLOCK(self);
        g_warning("usvpose: %s; roi left unchanged", why.c_str());
        return;
      }
      if (roi)
        GST_DEBUG_OBJECT(self, "roi -> <%d, %d, %d, %d>", roi->x, roi->y, roi->width, roi->height);
      else
        GST_DEBUG_OBJECT(self, "roi cleared");
      set_roi_locked(self, roi);
      break;
    }
    case PROP_EQUALIZE:
      c.settings.equalize = g_value_get_boolean(value);
      break;
    case PROP_OVERLAY:
      c.overlay = g_value_get_flags(value);
      break;
    case PROP_VIEW:
      c.view = View(g_value_get_enum(value));
      break;
    case PROP_POST_MESSAGES:
      c.post_messages = g_value_get_boolean(value);
      break;
    case PROP_SILENT:
      c.silent = g_value_get_boolean(value);
      break;
    case PROP_POSE_LOG: {
      // The log is opened at start: a new name can't apply to the running
      // stream, and its write errors would name the wrong file.
      if (GST_STATE(self) > GST_STATE_READY) {
        GST_OBJECT_UNLOCK(self);
        g_warning("usvpose: pose-log can only be set in the NULL or READY state; left unchanged");
        return;
      }
      const gchar *s = g_value_get_string(value);
      c.pose_log = s ? s : "";
      break;
    }
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID(object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK(self);
}

static void gst_usv_pose_get_property(GObject *object, guint prop_id, GValue *value,
                                      GParamSpec *pspec) {
  GstUsvPose *self = GST_USV_POSE(object);
  Config &c = self->priv->config;

  GST_OBJECT_LOCK(self);
  if (int *field = int_field(c.settings, prop_id)) {
    g_value_set_int(value, *field);
    GST_OBJECT_UNLOCK(self);
    return;
  }
  if (prop_id >= PROP_CAMERA_PITCH && prop_id < PROP_CAMERA_DISTORTION) {
    // The property's own value (not what a usvpose-camera event gave).
    const auto f = usvpose::CameraField(prop_id - PROP_CAMERA_PITCH);
    const std::optional<double> &v = *usvpose::camera_slot(c.camera_props.info, f);
    g_value_set_double(value, v ? *v : NAN);
    GST_OBJECT_UNLOCK(self);
    return;
  }
  switch (prop_id) {
    case PROP_CAMERA_DISTORTION:
      if (c.camera_props.info.distortion)
        for (double d : *c.camera_props.info.distortion) append_double(value, d);
      break;
    case PROP_TARGET:
      if (c.target) {
        append_double(value, c.target->x);
        append_double(value, c.target->y);
      }
      break;
    case PROP_ALGORITHM: g_value_set_enum(value, int(c.settings.algorithm)); break;
    case PROP_ORIENTATION: g_value_set_enum(value, int(c.settings.orientation)); break;
    case PROP_ROI:
      if (c.roi) {
        const int v[4] = {c.roi->x, c.roi->y, c.roi->width, c.roi->height};
        for (int i : v) {
          GValue e = G_VALUE_INIT;
          g_value_init(&e, G_TYPE_INT);
          g_value_set_int(&e, i);
          gst_value_array_append_and_take_value(value, &e);
        }
      }
      break;
    case PROP_EQUALIZE: g_value_set_boolean(value, c.settings.equalize); break;
    case PROP_OVERLAY: g_value_set_flags(value, c.overlay); break;
    case PROP_VIEW: g_value_set_enum(value, int(c.view)); break;
    case PROP_POST_MESSAGES: g_value_set_boolean(value, c.post_messages); break;
    case PROP_SILENT: g_value_set_boolean(value, c.silent); break;
    case PROP_LAST_MESSAGE:
      g_value_set_string(value, self->priv->last_message.empty() ? nullptr
                                                                 : self->priv->last_message.c_str());
      break;
    case PROP_POSE_LOG: g_value_set_string(value, c.pose_log.empty() ? nullptr : c.pose_log.c_str()); break;
    default: G_OBJECT_WARN_INVALID_PROPERTY_ID(object, prop_id, pspec); break;
  }
  GST_OBJECT_UNLOCK(self);
}

/* ---- streaming ---- */

static Config snapshot(GstUsvPose *self) {
  GST_OBJECT_LOCK(self);
  Config c = self->priv->config;
  GST_OBJECT_UNLOCK(self);
  return c;
}

// The stream's usvpose-camera values go (flush-stop, stop): the properties'
// values apply again from the next frame.
static void forget_stream_camera(GstUsvPose *self) {
  GST_OBJECT_LOCK(self);
  self->priv->config.camera_stream.clear();
  GST_OBJECT_UNLOCK(self);
}

// A usvpose-camera event: each field present overrides the property's
// value from the next buffer on; a malformed one is warned about and
// ignored, the others still apply.
static void apply_camera_event(GstUsvPose *self, const GstStructure *s) {
  struct Change {
    usvpose::CameraField field;
    double value;
    std::optional<std::array<double, 5>> distortion;
  };
  std::vector<Change> changes;
  const int n = gst_structure_n_fields(s);
  for (int i = 0; i < n; ++i) {
    const char *name = gst_structure_nth_field_name(s, guint(i));
    const GValue *v = gst_structure_get_value(s, name);
    int f = 0;
    while (f < usvpose::kCameraFields &&
           std::strcmp(usvpose::camera_field_spec(usvpose::CameraField(f)).name, name) != 0)
      ++f;
    if (f == usvpose::kCameraFields) {
      GST_ELEMENT_WARNING(self, STREAM, FORMAT,
                          ("usvpose-camera event: unknown field \"%s\"; ignored.", name),
                          ("the fields are camera-pitch, camera-roll, camera-hfov, "
                           "camera-altitude, camera-heading, camera-latitude, "
                           "camera-longitude and camera-distortion"));
      continue;
    }
    const auto field = usvpose::CameraField(f);
    if (field == usvpose::CameraField::Distortion) {
      std::optional<std::array<double, 5>> d;
      std::string why;
      if (!parse_distortion(v, d, why)) {
        GST_ELEMENT_WARNING(self, STREAM, FORMAT,
                            ("usvpose-camera event: field \"%s\" is malformed; ignored.", name),
                            ("%s (a %s)", why.c_str(), G_VALUE_TYPE_NAME(v)));
        continue;
      }
      changes.push_back({field, 0.0, d});
      continue;
    }
    double d;
    if (!number_of(v, d)) {
      GST_ELEMENT_WARNING(self, STREAM, FORMAT,
                          ("usvpose-camera event: field \"%s\" is not a number; ignored.", name),
                          ("%s is a %s; give a double (or an integer)", name,
                           G_VALUE_TYPE_NAME(v)));
      continue;
    }
    if (!usvpose::camera_value_ok(field, d)) {
      GST_ELEMENT_WARNING(self, STREAM, FORMAT,
                          ("usvpose-camera event: field \"%s\" is out of range; ignored.", name),
                          ("%s=%g, the range is %s %s (NaN: unknown)", name, d,
                           usvpose::camera_range_text(field).c_str(),
                           usvpose::camera_field_spec(field).unit));
      continue;
    }
    changes.push_back({field, d, std::nullopt});
  }
  GST_OBJECT_LOCK(self);
  Config &c = self->priv->config;
  for (const Change &ch : changes) {
    if (ch.field == usvpose::CameraField::Distortion)
      c.camera_stream.set_distortion(ch.distortion, ++c.camera_clock);
    else
      c.camera_stream.set(ch.field, ch.value, ++c.camera_clock);
  }
  GST_OBJECT_UNLOCK(self);
  GST_DEBUG_OBJECT(self, "usvpose-camera: %zu of %d fields applied", changes.size(), n);
}

static gboolean gst_usv_pose_start(GstBaseTransform *trans) {
  GstUsvPose *self = GST_USV_POSE(trans);
  GstUsvPosePrivate *p = self->priv;
  const Config c = snapshot(self);

  p->estimator = usvpose::PoseEstimator();
  // OpenCV's one-time colour tables now, not in the frame a boat is taken.
  usvpose::prepare_colour_tables();
  p->roi_applied = 0;  // the roi, if any, is (re)applied to the first frame
  p->frame = 0;
  p->last_state = GST_USV_POSE_STATE_IDLE;
  p->shown_view = DEFAULT_VIEW;
  p->warned_empty_view = false;
  p->warned_no_selection = false;
  p->warned_no_colour = false;
  p->composition_checked = false;
  p->geometry_logged = false;
  GST_OBJECT_LOCK(self);
  p->last_message.clear();
  GST_OBJECT_UNLOCK(self);
  if (!c.pose_log.empty()) {
    std::string error;
    if (!p->log.open(c.pose_log, error)) {
      GST_ELEMENT_ERROR(self, RESOURCE, OPEN_WRITE,
                        ("Could not open the pose log \"%s\" for writing.", c.pose_log.c_str()),
                        ("%s", error.c_str()));
      return FALSE;
    }
  }
  return TRUE;
}

static gboolean gst_usv_pose_stop(GstBaseTransform *trans) {
  GstUsvPose *self = GST_USV_POSE(trans);
  std::string error;
  const bool ok = self->priv->log.close(&error);
  self->priv->estimator = usvpose::PoseEstimator();
  self->priv->spare.clear();
  forget_stream_camera(self);
  if (!ok) {
    GST_ELEMENT_ERROR(self, RESOURCE, WRITE, ("Could not finish writing the pose log."),
                      ("%s", error.c_str()));
    return FALSE;
  }
  return TRUE;
}

static gboolean gst_usv_pose_set_info(GstVideoFilter *filter, GstCaps *, GstVideoInfo *in_info,
                                      GstCaps *, GstVideoInfo *) {
  GstUsvPose *self = GST_USV_POSE(filter);
  GST_DEBUG_OBJECT(self, "caps: %dx%d %s", GST_VIDEO_INFO_WIDTH(in_info),
                   GST_VIDEO_INFO_HEIGHT(in_info),
                   gst_video_format_to_string(GST_VIDEO_INFO_FORMAT(in_info)));
  self->priv->estimator.reset();
  self->priv->last_state = GST_USV_POSE_STATE_IDLE;
  self->priv->composition_checked = false;
  self->priv->warned_no_colour = false;
  return TRUE;
}

// Asks downstream, with an allocation query for the current caps, whether it
// takes GstVideoOverlayComposition metas.
static bool downstream_blends_compositions(GstUsvPose *self) {
  GstPad *src = GST_BASE_TRANSFORM_SRC_PAD(self);
  GstCaps *caps = gst_pad_get_current_caps(src);
  if (!caps) return false;
  GstQuery *query = gst_query_new_allocation(caps, FALSE);
  const bool yes = gst_pad_peer_query(src, query) &&
                   gst_query_find_allocation_meta(query, GST_VIDEO_OVERLAY_COMPOSITION_META_API_TYPE,
                                                  nullptr);
  gst_query_unref(query);
  gst_caps_unref(caps);
  GST_DEBUG_OBJECT(self, "downstream %s overlay compositions", yes ? "blends" : "does not blend");
  return yes;
}

static gboolean gst_usv_pose_sink_event(GstBaseTransform *trans, GstEvent *event) {
  GstUsvPose *self = GST_USV_POSE(trans);
  switch (GST_EVENT_TYPE(event)) {
    case GST_EVENT_FLUSH_STOP:
      forget_stream_camera(self);
      [[fallthrough]];
    case GST_EVENT_EOS:
      GST_DEBUG_OBJECT(self, "%s: resetting the track", GST_EVENT_TYPE_NAME(event));
      self->priv->estimator.reset();
      self->priv->last_state = GST_USV_POSE_STATE_IDLE;
      break;
    case GST_EVENT_CUSTOM_DOWNSTREAM:
    case GST_EVENT_CUSTOM_DOWNSTREAM_STICKY:
      // Serialized: it comes between buffers, in order. Forwarded as any
      // other event.
      if (const GstStructure *s = gst_event_get_structure(event))
        if (gst_structure_has_name(s, "usvpose-camera")) apply_camera_event(self, s);
      break;
    default:
      break;
  }
  return GST_BASE_TRANSFORM_CLASS(parent_class)->sink_event(trans, event);
}

// A drag with mouse button 1 in a video window selects the object; a press
// of button 3 (right-click) sets the target point.
static gboolean gst_usv_pose_src_event(GstBaseTransform *trans, GstEvent *event) {
  GstUsvPose *self = GST_USV_POSE(trans);
  GstUsvPosePrivate *p = self->priv;
  gint button;
  gdouble x, y;

  if (GST_EVENT_TYPE(event) == GST_EVENT_RECONFIGURE) p->composition_checked = false;
  if (GST_EVENT_TYPE(event) == GST_EVENT_NAVIGATION) {
    const GstNavigationEventType type = gst_navigation_event_get_type(event);
    if (type == GST_NAVIGATION_EVENT_MOUSE_BUTTON_PRESS &&
        gst_navigation_event_parse_mouse_button_event(event, &button, &x, &y) && button == 3) {
      if (std::isfinite(x) && std::isfinite(y)) {
        GST_OBJECT_LOCK(self);
        p->config.target = cv::Point2d(x, y);
        GST_OBJECT_UNLOCK(self);
        GST_INFO_OBJECT(self, "target by right-click: (%g, %g)", x, y);
        g_object_notify_by_pspec(G_OBJECT(self), properties[PROP_TARGET]);
      }
    } else if (type == GST_NAVIGATION_EVENT_MOUSE_BUTTON_PRESS &&
        gst_navigation_event_parse_mouse_button_event(event, &button, &x, &y) && button == 1) {
      GST_OBJECT_LOCK(self);
      p->dragging = true;
      p->drag_x = x;
      p->drag_y = y;
      GST_OBJECT_UNLOCK(self);
    } else if (type == GST_NAVIGATION_EVENT_MOUSE_BUTTON_RELEASE &&
               gst_navigation_event_parse_mouse_button_event(event, &button, &x, &y) &&
               button == 1) {
      bool selected = false;
      GST_OBJECT_LOCK(self);
      if (p->dragging) {
        p->dragging = false;
        // Coordinates can be anything an application sends: a non-finite
        // point selects nothing, far-off ones are kept in int range (the
        // selection is clipped to the frame later).
        const bool finite = std::isfinite(x) && std::isfinite(y) && std::isfinite(p->drag_x) &&
                            std::isfinite(p->drag_y);
        const auto c = [finite](double v) { return finite ? std::clamp(v, -1e9, 1e9) : 0.0; };
        const int x0 = int(std::floor(c(std::min(p->drag_x, x))));
        const int y0 = int(std::floor(c(std::min(p->drag_y, y))));
        const int x1 = int(std::ceil(c(std::max(p->drag_x, x))));
        const int y1 = int(std::ceil(c(std::max(p->drag_y, y))));
        if (x1 - x0 >= 2 && y1 - y0 >= 2) {
          set_roi_locked(self, cv::Rect(x0, y0, x1 - x0, y1 - y0));
          selected = true;
          GST_INFO_OBJECT(self, "selection by drag: <%d, %d, %d, %d>", x0, y0, x1 - x0, y1 - y0);
        } else if (finite && p->config.settings.algorithm == Algorithm::Hybrid) {
          // hybrid takes a click as a hint (the blob under it or nearest);
          // the paper's algorithms need a box, and a click selects nothing.
          const int cx = int(std::floor(c(x))), cy = int(std::floor(c(y)));
          set_roi_locked(self, cv::Rect(cx, cy, 1, 1));
          selected = true;
          GST_INFO_OBJECT(self, "selection by click: (%d, %d)", cx, cy);
        }
      }
      GST_OBJECT_UNLOCK(self);
      if (selected) g_object_notify_by_pspec(G_OBJECT(self), properties[PROP_ROI]);
    }
  }
  return GST_BASE_TRANSFORM_CLASS(parent_class)->src_event(trans, event);
}

static GstUsvPoseState meta_state(usvpose::State s) {
  switch (s) {
    case usvpose::State::Idle: return GST_USV_POSE_STATE_IDLE;
    case usvpose::State::Searching: return GST_USV_POSE_STATE_SEARCHING;
    case usvpose::State::Tracking: return GST_USV_POSE_STATE_TRACKING;
    case usvpose::State::Lost: return GST_USV_POSE_STATE_LOST;
  }
  return GST_USV_POSE_STATE_IDLE;
}

// Hands a changed roi to the estimator, clipped to the frame (with a warning
// when clipping changed it). Returns whether a selection was handed over.
static bool apply_roi(GstUsvPose *self, const Config &c, int width, int height) {
  GstUsvPosePrivate *p = self->priv;
  if (p->roi_applied == c.roi_generation) return false;
  p->roi_applied = c.roi_generation;
  if (!c.roi) {
    p->estimator.clear_selection();
    return false;
  }
  const cv::Rect &r = *c.roi;
  const std::optional<cv::Rect> clipped = usvpose::clip_selection(r, cv::Size(width, height));
  if (!clipped) {
    GST_ELEMENT_WARNING(self, LIBRARY, SETTINGS, ("The roi lies outside the frame; ignored."),
                        ("roi <%d, %d, %d, %d> does not overlap the %dx%d frame", r.x, r.y,
                         r.width, r.height, width, height));
    p->estimator.clear_selection();
    return false;
  }
  if (*clipped != r)
    GST_ELEMENT_WARNING(self, LIBRARY, SETTINGS, ("The roi extends outside the frame; clamped."),
                        ("roi <%d, %d, %d, %d> clamped to <%d, %d, %d, %d> in the %dx%d frame",
                         r.x, r.y, r.width, r.height, clipped->x, clipped->y, clipped->width,
                         clipped->height, width, height));
  p->estimator.select(*clipped);
  return true;
}

// The ROI meta is a detection (DL Streamer's convention): only frames with a
// pose get one, so an element that draws ROI metas draws no empty box.
static void add_roi_meta(GstBuffer *buf, const GstUsvPoseMeta &m, int width, int height) {
  if (m.state != GST_USV_POSE_STATE_TRACKING) return;
  const cv::Rect box = cv::RotatedRect(cv::Point2f(float(m.x), float(m.y)),
                                       cv::Size2f(float(m.width), float(m.height)),
                                       float(m.theta * 180.0 / M_PI))
                           .boundingRect() &
                       cv::Rect(0, 0, width, height);
  GstVideoRegionOfInterestMeta *roi = gst_buffer_add_video_region_of_interest_meta(
      buf, "usv", guint(box.x), guint(box.y), guint(box.width), guint(box.height));
  gst_video_region_of_interest_meta_add_param(roi, gst_usv_pose_meta_to_structure(&m, "usv-pose"));
}

static void post_pose_message(GstUsvPose *self, GstBuffer *buf, const GstUsvPoseMeta &m) {
  GstBaseTransform *trans = GST_BASE_TRANSFORM(self);
  const GstClockTime ts = GST_BUFFER_PTS(buf);
  GstClockTime stream_time = GST_CLOCK_TIME_NONE, running_time = GST_CLOCK_TIME_NONE;
  if (GST_CLOCK_TIME_IS_VALID(ts)) {
    stream_time = gst_segment_to_stream_time(&trans->segment, GST_FORMAT_TIME, ts);
    running_time = gst_segment_to_running_time(&trans->segment, GST_FORMAT_TIME, ts);
  }
  GstStructure *s = gst_usv_pose_meta_to_structure(&m, "usvpose");
  gst_structure_set(s, "timestamp", G_TYPE_UINT64, ts, "stream-time", G_TYPE_UINT64, stream_time,
                    "running-time", G_TYPE_UINT64, running_time, "duration", G_TYPE_UINT64,
                    GST_BUFFER_DURATION(buf), nullptr);
  gst_element_post_message(GST_ELEMENT(self), gst_message_new_element(GST_OBJECT(self), s));
}

// usvpose-state: posted on every change of state, whatever post-messages
// says: it is rare, and a controller needs it.
static void post_state_message(GstUsvPose *self, GstBuffer *buf, guint64 frame,
                               GstUsvPoseState from, GstUsvPoseState to, const std::string &why) {
  GST_INFO_OBJECT(self, "frame %" G_GUINT64_FORMAT ": %s -> %s (%s)", frame,
                  gst_usv_pose_state_get_name(from), gst_usv_pose_state_get_name(to), why.c_str());
  GstStructure *s = gst_structure_new(
      "usvpose-state", "frame", G_TYPE_UINT64, frame, "timestamp", G_TYPE_UINT64,
      GST_BUFFER_PTS(buf), "old-state", G_TYPE_STRING, gst_usv_pose_state_get_name(from),
      "new-state", G_TYPE_STRING, gst_usv_pose_state_get_name(to), "reason", G_TYPE_STRING,
      why.c_str(), nullptr);
  gst_element_post_message(GST_ELEMENT(self), gst_message_new_element(GST_OBJECT(self), s));
}

// One frame, mapped by gst_usv_pose_transform_ip() for writing only when
// `c` draws into it (draws_into_frame()).
static GstFlowReturn gst_usv_pose_transform_frame(GstUsvPose *self, GstVideoFrame *frame,
                                                  const Config &c) {
  GstUsvPosePrivate *p = self->priv;
  const int width = GST_VIDEO_FRAME_WIDTH(frame), height = GST_VIDEO_FRAME_HEIGHT(frame);

  usvpose::Pose pose;
  usvpose::FrameView view;
  GstBuffer *buf = frame->buffer;
  try {
    const bool selecting = apply_roi(self, c, width, height);
    view = usvpose::frame_view(frame);
    if (GST_BUFFER_IS_DISCONT(buf) && p->frame > 0) p->estimator.discontinuity();
    usvpose::Geometry geometry;
    geometry.camera = usvpose::effective_camera(c.camera_props, c.camera_stream);
    geometry.target = c.target;
    if (!p->geometry_logged || geometry.camera != p->last_camera ||
        geometry.target != p->last_target) {
      // The tests follow this line to see which frame a change applies to.
      GST_INFO_OBJECT(self, "geometry from frame %" G_GUINT64_FORMAT ": %s", p->frame,
                      usvpose::describe_geometry(geometry.camera, geometry.target).c_str());
      p->geometry_logged = true;
      p->last_camera = geometry.camera;
      p->last_target = geometry.target;
    }
    std::optional<int64_t> t;
    if (GST_BUFFER_PTS_IS_VALID(buf)) t = int64_t(GST_BUFFER_PTS(buf));
    if (view.format == usvpose::PixelFormat::GRAY8) {
      // Every algorithm starts from hue: a grey picture has none, and a pose
      // found in it would be noise. The state stays idle.
      if (!p->warned_no_colour) {
        p->warned_no_colour = true;
        GST_ELEMENT_WARNING(self, STREAM, FORMAT,
                            ("The video has no colour (GRAY8); the boat can't be found by its "
                             "colour, so the state stays idle."),
                            ("usvpose finds the boat by its hue; feed it a colour format"));
      }
    } else {
      pose = p->estimator.process(view, c.settings, t, geometry);
    }
    if (c.settings.algorithm == Algorithm::Histogramming && !c.roi &&
        !p->estimator.has_model()) {
      if (!p->warned_no_selection) {
        p->warned_no_selection = true;
        GST_ELEMENT_WARNING(self, LIBRARY, SETTINGS,
                            ("No selection: drag a box in the video window or set roi."),
                            ("algorithm=histogramming learns the boat's colours from a "
                             "selection; until then the state stays idle"));
      }
    } else {
      p->warned_no_selection = false;  // warn again if the selection goes away
    }
    if (selecting && c.settings.algorithm == Algorithm::Histogramming && !p->estimator.has_model())
      GST_ELEMENT_WARNING(self, LIBRARY, SETTINGS,
                          ("No pixel of the selection passes the saturation/value gate; there is "
                           "no hue model."),
                          ("lower saturation-min/value-min or select the boat again"));
    if (p->estimator.selection_result() == usvpose::SelectionResult::NothingThere) {
      const cv::Rect &r = *c.roi;
      GST_ELEMENT_WARNING(self, LIBRARY, SETTINGS,
                          ("Nothing boat-like in the selection; still searching."),
                          ("no blob of the hue range in or near <%d, %d, %d, %d>", r.x, r.y,
                           r.width, r.height));
    }
  } catch (const std::exception &e) {
    GST_ELEMENT_ERROR(self, STREAM, FAILED, ("Pose estimation failed on frame %" G_GUINT64_FORMAT ".", p->frame),
                      ("%s", e.what()));
    return GST_FLOW_ERROR;
  }

  GstUsvPoseMeta *m = gst_buffer_add_usv_pose_meta(buf);
  m->frame = p->frame++;
  m->state = meta_state(pose.state);
  if (m->state != p->last_state) {
    post_state_message(self, buf, m->frame, p->last_state, m->state, p->estimator.reason());
    p->last_state = m->state;
  }
  if (pose.tracking()) {
    m->x = pose.x;
    m->y = pose.y;
    m->theta = pose.theta;
    m->width = pose.width;
    m->height = pose.height;
    // The optional fields, each group known only when all of it is (and
    // finite): lost and searching frames carry none.
    auto known = [](std::initializer_list<const std::optional<double> *> vs) {
      for (const std::optional<double> *v : vs)
        if (!*v || !std::isfinite(**v)) return false;
      return true;
    };
    if ((m->has_velocity = known({&pose.vx, &pose.vy}))) {
      m->vx = *pose.vx;
      m->vy = *pose.vy;
    }
    if ((m->has_ground = known({&pose.ground_x, &pose.ground_y, &pose.ground_theta}))) {
      m->ground_x = *pose.ground_x;
      m->ground_y = *pose.ground_y;
      m->ground_theta = *pose.ground_theta;
    }
    if ((m->has_ground_heading = known({&pose.ground_heading})))
      m->ground_heading = *pose.ground_heading;
    if ((m->has_ground_speed = known({&pose.ground_speed}))) m->ground_speed = *pose.ground_speed;
    if ((m->has_geodetic = known({&pose.latitude, &pose.longitude}))) {
      m->latitude = *pose.latitude;
      m->longitude = *pose.longitude;
    }
    if ((m->has_target_bearing = known({&pose.target_bearing})))
      m->target_bearing = *pose.target_bearing;
    if ((m->has_target_range = known({&pose.target_range}))) m->target_range = *pose.target_range;
    if ((m->has_target_range_px = known({&pose.target_range_px})))
      m->target_range_px = *pose.target_range_px;
  }
  m->has_heading = pose.tracking() && pose.heading.has_value();
  m->heading = m->has_heading ? *pose.heading : 0.0;
  m->confidence = pose.confidence;

  add_roi_meta(buf, *m, width, height);
  if (c.post_messages) post_pose_message(self, buf, *m);
  if (!c.silent) {
    // fakesink's and identity's convention: gst-launch-1.0 -v prints it.
    std::string line = usvpose::pose_log_line(*m, GST_BUFFER_PTS(buf));
    GST_OBJECT_LOCK(self);
    p->last_message = std::move(line);
    GST_OBJECT_UNLOCK(self);
    g_object_notify_by_pspec(G_OBJECT(self), properties[PROP_LAST_MESSAGE]);
  }
  if (p->log.is_open()) {
    std::string error;
    if (!p->log.write(usvpose::pose_log_line(*m, GST_BUFFER_PTS(buf)), error)) {
      GST_ELEMENT_ERROR(self, RESOURCE, WRITE,
                        ("Could not write to the pose log \"%s\".", c.pose_log.c_str()),
                        ("%s", error.c_str()));
      return GST_FLOW_ERROR;
    }
  }

  if (c.view != p->shown_view) {
    p->shown_view = c.view;
    p->warned_empty_view = false;
  }
  if (c.view != View::Frame) {
    const cv::Mat &map =
        c.view == View::Mask ? p->estimator.mask() : p->estimator.backprojection();
    if (map.empty() && !p->warned_empty_view) {
      p->warned_empty_view = true;
      GST_ELEMENT_WARNING(self, LIBRARY, SETTINGS,
                          ("view=%s has nothing to show now; showing black.",
                           c.view == View::Mask ? "mask" : "backprojection"),
                          ("the back-projection exists only with algorithm=histogramming and a "
                           "hue model"));
    }
    usvpose::show_map(view, map);
  }
  const bool box = c.settings.orientation == Orientation::Rectangle;
  if (p->use_composition) {
    if (GstVideoOverlayComposition *comp =
            usvpose::overlay_composition(*m, c.overlay, box, width, height, p->canvas,
                                         c.target)) {
      gst_buffer_add_video_overlay_composition_meta(buf, comp);
      gst_video_overlay_composition_unref(comp);
    }
  } else {
    usvpose::draw_overlay(view, *m, c.overlay, box, c.target);
  }
  return GST_FLOW_OK;
}

// Whether a frame with the settings `c` is written into: a debug view
// replaces the picture; the overlay draws into it unless it goes downstream
// as a composition meta. The pose meta needs only a writable buffer, not
// writable memory.
static bool draws_into_frame(const Config &c, bool use_composition) {
  return c.view != View::Frame || (c.overlay != 0 && !use_composition);
}

// GstVideoFilter's transform_ip maps every frame for reading and writing
// unless the element is in passthrough, and writing memory that another
// buffer shares (behind a tee) makes GStreamer copy it first. This maps the
// frame for writing only when this frame's settings draw into it; the
// settings are read once, here, so a property changed while playing can't
// make the frame drawn into after a read-only map. The buffer itself is
// writable either way: GstBaseTransform's in-place prepare_output_buffer
// hands over the input buffer when it is writable and otherwise a copy of
// the buffer that shares its memory (gst_buffer_copy), so the metas have a
// buffer of their own. Errors as GstVideoFilter's own.
static GstFlowReturn gst_usv_pose_transform_ip(GstBaseTransform *trans, GstBuffer *buf) {
  GstUsvPose *self = GST_USV_POSE(trans);
  GstVideoFilter *filter = GST_VIDEO_FILTER(trans);
  GstUsvPosePrivate *p = self->priv;
  if (G_UNLIKELY(!filter->negotiated)) {
    GST_ELEMENT_ERROR(self, CORE, NOT_IMPLEMENTED, (nullptr), ("unknown format"));
    return GST_FLOW_NOT_NEGOTIATED;
  }
  const Config c = snapshot(self);
  if (!p->composition_checked) {
    p->composition_checked = true;
    p->use_composition = downstream_blends_compositions(self);
  }
  const bool write = draws_into_frame(c, p->use_composition);
  // Shared memory is copied into kept memory, not into new memory by the
  // map (SpareMemory); where it is not, the map copies it as it would.
  if (write && !p->spare.make_own(buf))
    GST_LOG_OBJECT(self, "shared frame left to the map to copy");
  GstVideoFrame frame;
  if (!gst_video_frame_map(&frame, &filter->in_info, buf,
                           GstMapFlags(GST_MAP_READ | GST_VIDEO_FRAME_MAP_FLAG_NO_REF |
                                       (write ? GST_MAP_WRITE : 0)))) {
    GST_ELEMENT_WARNING(self, CORE, NOT_IMPLEMENTED, (nullptr), ("invalid video buffer received"));
    return GST_FLOW_OK;
  }
  const GstFlowReturn ret = gst_usv_pose_transform_frame(self, &frame, c);
  gst_video_frame_unmap(&frame);
  return ret;
}

/* ---- GObject ---- */

static void gst_usv_pose_finalize(GObject *object) {
  delete GST_USV_POSE(object)->priv;
  G_OBJECT_CLASS(parent_class)->finalize(object);
}

static void gst_usv_pose_init(GstUsvPose *self) {
  self->priv = new GstUsvPosePrivate();
  gst_base_transform_set_in_place(GST_BASE_TRANSFORM(self), TRUE);
  // Every frame gets a pose and a log line: don't let QoS drop late frames
  // unless the user asks for it with qos=true.
  gst_base_transform_set_qos_enabled(GST_BASE_TRANSFORM(self), FALSE);
}

/* ---- the camera's double properties: NaN means unknown ---- */

// GLib's double spec can't hold them: g_param_spec_double() refuses a NaN
// default, and its validation (CLAMP, then "changed?") takes NaN for an
// out-of-range value and g_object_set() rejects it. This subtype of
// GParamSpecDouble (so gst-inspect, bindings and gst-launch see an ordinary
// double with its range) lets NaN through and clamps (rejects) the rest as
// GLib does.
static gboolean nan_double_validate(GParamSpec *pspec, GValue *value) {
  const GParamSpecDouble *d = G_PARAM_SPEC_DOUBLE(pspec);
  const double v = value->data[0].v_double;
  if (std::isnan(v)) return FALSE;
  value->data[0].v_double = std::clamp(v, d->minimum, d->maximum);
  return value->data[0].v_double != v;
}

static gint nan_double_values_cmp(GParamSpec *pspec, const GValue *a, const GValue *b) {
  const double x = a->data[0].v_double, y = b->data[0].v_double;
  if (std::isnan(x) || std::isnan(y)) return std::isnan(x) == std::isnan(y) ? 0 : std::isnan(x) ? -1 : 1;
  const double eps = G_PARAM_SPEC_DOUBLE(pspec)->epsilon;
  if (x < y) return -(y - x > eps);
  return x - y > eps;
}

static void nan_double_class_init(gpointer klass, gpointer) {
  GParamSpecClass *c = static_cast<GParamSpecClass *>(klass);
  c->value_validate = nan_double_validate;
  c->values_cmp = nan_double_values_cmp;
}

static GType nan_double_get_type() {
  static gsize type = 0;
  if (g_once_init_enter(&type)) {
    GTypeQuery q;
    g_type_query(G_TYPE_PARAM_DOUBLE, &q);
    GTypeInfo info{};
    info.class_size = guint16(q.class_size);
    info.class_init = nan_double_class_init;
    info.instance_size = guint16(q.instance_size);
    g_once_init_leave(&type, g_type_register_static(G_TYPE_PARAM_DOUBLE, "GstUsvPoseParamNanDouble",
                                                    &info, GTypeFlags(0)));
  }
  return GType(type);
}

// A double property in [min, max] (or the open bounds of `open`), NaN by
// default, NaN accepted (unknown).
static GParamSpec *nan_double(const char *name, const char *nick, const char *blurb, double min,
                              double max, GParamFlags flags) {
  auto *spec = static_cast<GParamSpecDouble *>(
      g_param_spec_internal(nan_double_get_type(), name, nick, blurb, flags));
  G_PARAM_SPEC(spec)->value_type = G_TYPE_DOUBLE;
  spec->minimum = min;
  spec->maximum = max;
  spec->default_value = NAN;
  return G_PARAM_SPEC(spec);
}

static void install_int(guint id, const char *name, const char *nick,
                        const char *blurb, int min, int max, int def) {
  properties[id] = g_param_spec_int(
      name, nick, blurb, min, max, def,
      GParamFlags(G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_PLAYING));
}

static void gst_usv_pose_class_init(GstUsvPoseClass *klass) {
  GObjectClass *gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS(klass);
  GstBaseTransformClass *trans_class = GST_BASE_TRANSFORM_CLASS(klass);
  GstVideoFilterClass *filter_class = GST_VIDEO_FILTER_CLASS(klass);
  const auto mutable_playing =
      GParamFlags(G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_PLAYING);
  const usvpose::Settings &d = kDefaults;

  gobject_class->set_property = gst_usv_pose_set_property;
  gobject_class->get_property = gst_usv_pose_get_property;
  gobject_class->finalize = gst_usv_pose_finalize;

  /**
   * GstUsvPose:algorithm:
   *
   * The position algorithm: hybrid (the default: finds the boat by itself,
   * tracks it with a motion model, recovers it), or the paper's
   * thresholding (works from the first frame) or histogramming (needs a
   * selection, then follows the hue model).
   */
  properties[PROP_ALGORITHM] = g_param_spec_enum(
      "algorithm", "Algorithm",
      "Position algorithm: hybrid (finds the boat by itself from the hue range, tracks it with a "
      "Kalman filter, recovers it; no tuning), or the paper's thresholding (hue/saturation/value "
      "range, works from the first frame) or histogramming (hue model of the selection + "
      "CamShift; idle until a selection)",
      GST_TYPE_USV_POSE_ALGORITHM, int(d.algorithm), mutable_playing);
  /**
   * GstUsvPose:orientation:
   *
   * How the blob's axis is found.
   */
  properties[PROP_ORIENTATION] = g_param_spec_enum(
      "orientation", "Orientation", "Blob axis technique for theta",
      GST_TYPE_USV_POSE_ORIENTATION, int(d.orientation), mutable_playing);
  /**
   * GstUsvPose:roi:
   *
   * The boat's selection `<x, y, width, height>` in input pixels, e.g.
   * `roi="<600, 340, 40, 20>"`; `<>` clears it. Histogramming rebuilds its
   * hue model from it on the next frame each time it is set; hybrid takes it
   * as a hint, the blob of the hue range in it or nearest to it, and warns
   * when there is none. Parts outside the frame are clamped with a warning.
   */
  properties[PROP_ROI] = gst_param_spec_array(
      "roi", "Selection",
      "The boat's selection <x, y, width, height> in input pixels (<> clears); histogramming "
      "rebuilds its hue model from it on the next frame, hybrid takes the blob in or nearest to "
      "it; clamped to the frame with a warning",
      // No element spec: with one, GStreamer 1.22's deserializer crashes on
      // a nested array or list in the string (roi="<<1>>"). parse_roi checks
      // that there are four ints.
      nullptr, mutable_playing);
  install_int(PROP_HUE_MIN, "hue-min", "Hue minimum",
              "Lowest hue (OpenCV units 0-179); hue-min > hue-max wraps through 0 (red: 160..10); "
              "hybrid's colour prior too",
              0, 179, d.hue_min);
  install_int(PROP_HUE_MAX, "hue-max", "Hue maximum",
              "Highest hue (OpenCV units 0-179); see hue-min", 0, 179, d.hue_max);
  install_int(PROP_SATURATION_MIN, "saturation-min", "Saturation minimum",
              "Lowest saturation that counts (thresholding, histogramming)", 0, 255, d.saturation_min);
  install_int(PROP_SATURATION_MAX, "saturation-max", "Saturation maximum",
              "Highest saturation that counts (thresholding, histogramming)", 0, 255, d.saturation_max);
  install_int(PROP_VALUE_MIN, "value-min", "Value minimum",
              "Lowest value (brightness, after equalization) that counts (thresholding, histogramming)", 0, 255, d.value_min);
  install_int(PROP_VALUE_MAX, "value-max", "Value maximum",
              "Highest value (brightness, after equalization) that counts (thresholding, histogramming)", 0, 255, d.value_max);
  install_int(PROP_BLUR, "blur", "Blur",
              "Gaussian blur kernel size in pixels, odd; 0 turns blurring off (thresholding, histogramming)", 0, 255, d.blur);
  properties[PROP_EQUALIZE] = g_param_spec_boolean(
      "equalize", "Equalize", "Equalize the histogram of the HSV value channel (thresholding, histogramming)", d.equalize,
      mutable_playing);
  install_int(PROP_ERODE_SIZE, "erode-size", "Erode size",
              "Erosion box size in pixels (thresholding)", 1, 255, d.erode_size);
  install_int(PROP_ERODE_ITERATIONS, "erode-iterations", "Erode iterations",
              "Erosion rounds, 0 = none (thresholding)", 0, 100, d.erode_iterations);
  install_int(PROP_DILATE_SIZE, "dilate-size", "Dilate size",
              "Dilation box size in pixels (thresholding)", 1, 255, d.dilate_size);
  install_int(PROP_DILATE_ITERATIONS, "dilate-iterations", "Dilate iterations",
              "Dilation rounds, 0 = none (thresholding)", 0, 100, d.dilate_iterations);
  install_int(PROP_HISTOGRAM_BINS, "histogram-bins", "Histogram bins",
              "Hue histogram size (histogramming); changing it rebuilds the model", 2, 180,
              d.histogram_bins);
  /**
   * GstUsvPose:overlay:
   *
   * What to draw into the frame; `0` (or "") draws nothing.
   */
  properties[PROP_OVERLAY] = g_param_spec_flags(
      "overlay", "Overlay", "What to draw into the frame; 0 draws nothing",
      GST_TYPE_USV_POSE_OVERLAY, DEFAULT_OVERLAY, mutable_playing);
  /**
   * GstUsvPose:view:
   *
   * A debug view that replaces the output picture.
   */
  properties[PROP_VIEW] = g_param_spec_enum("view", "View",
                                            "Debug view replacing the output picture",
                                            GST_TYPE_USV_POSE_VIEW, int(DEFAULT_VIEW), mutable_playing);
  /**
   * GstUsvPose:post-messages:
   *
   * Post an element message `usvpose` with the pose on every frame.
   */
  properties[PROP_POST_MESSAGES] = g_param_spec_boolean(
      "post-messages", "Post messages", "Post an element message \"usvpose\" per frame",
      DEFAULT_POST_MESSAGES, mutable_playing);
  /**
   * GstUsvPose:pose-log:
   *
   * Write one JSON object per frame to this file (truncated at start). Set it
   * in the NULL or READY state.
   */
  properties[PROP_POSE_LOG] = g_param_spec_string(
      "pose-log", "Pose log",
      "File to write one JSON object per frame to (JSON Lines, truncated at start); none if unset",
      nullptr,
      GParamFlags(G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY));
  /**
   * GstUsvPose:camera-pitch:
   *
   * The camera's tilt from nadir, degrees in (-90, 90): 0 looks straight
   * down, 90 would be the horizon, a negative pitch tilts back past nadir
   * (a gimbal shaking about nadir does). NaN (the default) is unknown. With
   * pitch, roll, hfov and altitude known, the pose is also given on the
   * water (ground_x, ground_y, ...). A `usvpose-camera` event overrides it
   * (the later of the two applies).
   */
  properties[PROP_CAMERA_PITCH] = nan_double(
      "camera-pitch", "Camera pitch",
      "Camera tilt from nadir, degrees in (-90, 90): 0 looks straight down, negative tilts back; "
      "NaN (default) unknown. "
      "With pitch, roll, hfov and altitude the pose is also given on the water",
      -90, 90, mutable_playing);
  /**
   * GstUsvPose:camera-roll:
   *
   * The camera's roll about its optical axis, degrees in [-180, 180],
   * positive turning image x toward image y. NaN (the default) is unknown.
   */
  properties[PROP_CAMERA_ROLL] = nan_double(
      "camera-roll", "Camera roll",
      "Camera roll about the optical axis, degrees in [-180, 180] (image x toward image y); NaN "
      "(default) unknown",
      -180, 180, mutable_playing);
  /**
   * GstUsvPose:camera-hfov:
   *
   * The camera's horizontal field of view, degrees in (0, 180). NaN (the
   * default) is unknown.
   */
  properties[PROP_CAMERA_HFOV] = nan_double(
      "camera-hfov", "Camera horizontal field of view",
      "Horizontal field of view, degrees in (0, 180); NaN (default) unknown", 0, 180,
      mutable_playing);
  /**
   * GstUsvPose:camera-altitude:
   *
   * The camera's height above the water, metres in (0, 100000]. NaN (the
   * default) is unknown.
   */
  properties[PROP_CAMERA_ALTITUDE] = nan_double(
      "camera-altitude", "Camera altitude",
      "Camera height above the water, m in (0, 100000]; NaN (default) unknown", 0, 100000,
      mutable_playing);
  /**
   * GstUsvPose:camera-heading:
   *
   * The compass heading of the camera's horizontal look direction, degrees
   * from north, clockwise, in [0, 360). With it, angles on the water are
   * from north; with latitude and longitude too, the boat's position is
   * given as latitude and longitude. NaN (the default) is unknown.
   */
  properties[PROP_CAMERA_HEADING] = nan_double(
      "camera-heading", "Camera heading",
      "Compass heading of the look direction, degrees from north in [0, 360); with it angles on "
      "the water are from north; NaN (default) unknown",
      0, 360, mutable_playing);
  /**
   * GstUsvPose:camera-latitude:
   *
   * The drone's latitude, degrees in [-90, 90]. NaN (the default) is
   * unknown.
   */
  properties[PROP_CAMERA_LATITUDE] = nan_double(
      "camera-latitude", "Camera latitude",
      "The drone's latitude, degrees in [-90, 90]; with longitude and heading the boat's "
      "latitude and longitude are given; NaN (default) unknown",
      -90, 90, mutable_playing);
  /**
   * GstUsvPose:camera-longitude:
   *
   * The drone's longitude, degrees in [-180, 180]. NaN (the default) is
   * unknown.
   */
  properties[PROP_CAMERA_LONGITUDE] = nan_double(
      "camera-longitude", "Camera longitude",
      "The drone's longitude, degrees in [-180, 180]; NaN (default) unknown", -180, 180,
      mutable_playing);
  /**
   * GstUsvPose:camera-distortion:
   *
   * The lens distortion `<k1, k2, p1, p2, k3>` (OpenCV's model, doubles or
   * integers), e.g. `camera-distortion="<-0.12, 0.03, 0, 0, 0>"`; `<>` (the
   * default) is none known. Another count or a non-number is refused with a
   * warning and the old value kept.
   */
  properties[PROP_CAMERA_DISTORTION] = gst_param_spec_array(
      "camera-distortion", "Camera distortion",
      "Lens distortion <k1, k2, p1, p2, k3> (OpenCV's model; <> clears: none)", nullptr,
      mutable_playing);
  /**
   * GstUsvPose:target:
   *
   * The point the boat should reach, `<x, y>` in input pixels (doubles or
   * integers), e.g. `target="<900, 300>"`; `<>` (the default) is none. A
   * right-click in the video window sets it (and notifies). With it the
   * pose has the bearing and range to it (target_bearing, target_range_px;
   * target_range with a camera), and the overlay marks it.
   */
  properties[PROP_TARGET] = gst_param_spec_array(
      "target", "Target point",
      "The point the boat should reach, <x, y> in input pixels (<> clears); a right-click in the "
      "video window sets it; gives the bearing and range to it",
      nullptr, mutable_playing);
  /**
   * GstUsvPose:silent:
   *
   * When false, every frame's pose goes into #GstUsvPose:last-message (and
   * its notify signal), which `gst-launch-1.0 -v` prints; fakesink's and
   * identity's convention.
   */
  properties[PROP_SILENT] = g_param_spec_boolean(
      "silent", "Silent",
      "Don't put each frame's pose into last-message (with silent=false, gst-launch-1.0 -v "
      "prints every pose)",
      DEFAULT_SILENT, mutable_playing);
  /**
   * GstUsvPose:last-message:
   *
   * The last frame's pose as its pose log line (a JSON object), updated and
   * notified on every frame while #GstUsvPose:silent is false.
   */
  properties[PROP_LAST_MESSAGE] = g_param_spec_string(
      "last-message", "Last message",
      "The last frame's pose as a JSON object, as in the pose log (updated per frame while "
      "silent=false)",
      nullptr, GParamFlags(G_PARAM_READABLE | G_PARAM_STATIC_STRINGS));
  g_object_class_install_properties(gobject_class, N_PROPS, properties);

  gst_element_class_set_static_metadata(
      element_class, "Rescue boat pose", "Filter/Analyzer/Video",
      "Finds a red rescue boat in drone video and reports its position and orientation per frame",
      "The usvpose authors");
  gst_element_class_add_static_pad_template(element_class, &sink_template);
  gst_element_class_add_static_pad_template(element_class, &src_template);

  trans_class->start = GST_DEBUG_FUNCPTR(gst_usv_pose_start);
  trans_class->stop = GST_DEBUG_FUNCPTR(gst_usv_pose_stop);
  trans_class->sink_event = GST_DEBUG_FUNCPTR(gst_usv_pose_sink_event);
  trans_class->src_event = GST_DEBUG_FUNCPTR(gst_usv_pose_src_event);
  filter_class->set_info = GST_DEBUG_FUNCPTR(gst_usv_pose_set_info);
  // Not transform_frame_ip: gst_usv_pose_transform_ip maps the frame itself.
  trans_class->transform_ip = GST_DEBUG_FUNCPTR(gst_usv_pose_transform_ip);

  gst_type_mark_as_plugin_api(GST_TYPE_USV_POSE_ALGORITHM, GstPluginAPIFlags(0));
  gst_type_mark_as_plugin_api(GST_TYPE_USV_POSE_ORIENTATION, GstPluginAPIFlags(0));
  gst_type_mark_as_plugin_api(GST_TYPE_USV_POSE_VIEW, GstPluginAPIFlags(0));
  gst_type_mark_as_plugin_api(GST_TYPE_USV_POSE_OVERLAY, GstPluginAPIFlags(0));
}
