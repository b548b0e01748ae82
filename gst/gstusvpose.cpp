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
 *   looks for blobs of the hue range (red by default) in the whole frame,
 *   under the scene's own white balance and chroma statistics (the
 *   saturation, value, blur, equalize, erode, dilate and histogram-bins
 *   properties are the paper algorithms' and do not apply), follows several
 *   hypotheses for the first frames, chooses the boat by its colour, size,
 *   shape and motion, tracks it with a constant-velocity Kalman filter over
 *   the buffer timestamps, and finds it again after a loss. A selection (the
 *   `roi` property, a drag or a click in the video window) is a hint: the
 *   blob in or nearest to it is taken. The state is `searching` until the
 *   boat is found, `tracking` while it is held (coasting on the prediction
 *   for up to 5 frames without confirmation, with a falling confidence),
 *   `lost` after that or when it leaves the picture. Its confidence reaches
 *   0.5 only when colour, size, position and motion all fit.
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
 * when known). On every change of state, whatever `post-messages` says, an
 * element message `usvpose-state` is posted with `frame` (guint64),
 * `timestamp` (guint64, the buffer's PTS in ns), `old-state`, `new-state`
 * (strings) and `reason` (string, e.g. "acquired", "selection", "lost: not
 * confirmed for 5 frames", "lost: left the frame", "re-acquired near the
 * prediction"). With `pose-log` one JSON object per frame is appended to a file:
 *
 * |[
 * {"frame":0,"pts":0,"state":"tracking","x":965.9,"y":564.3,"theta":-0.27,"heading":null,"confidence":0.93,"width":48.0,"height":21.5}
 * ]|
 *
 * The overlay (`overlay` flags) draws a crosshair, the fitted ellipse or box,
 * the axis, the heading arrow when known and a label, in the frame's own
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
#include <atomic>
#include <cmath>
#include <exception>
#include <memory>
#include <optional>
#include <string>

#include <gst/video/gstvideometa.h>
#include <gst/video/navigation.h>
#include <gst/video/video.h>
#include <gst/usvpose/usvposemeta.h>

#include "estimator.h"
#include "overlay.h"
#include "poselog.h"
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
                                     usvpose::OVERLAY_LABEL;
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
  View shown_view = DEFAULT_VIEW;  // the view of the previous frame
  bool warned_empty_view = false;  // warned about an empty map since it was chosen
  bool warned_no_selection = false;  // histogramming without a selection, since start
  bool warned_no_colour = false;     // a GRAY8 stream, since its caps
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
  N_PROPS
};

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
  switch (prop_id) {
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
  switch (prop_id) {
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

static gboolean gst_usv_pose_start(GstBaseTransform *trans) {
  GstUsvPose *self = GST_USV_POSE(trans);
  GstUsvPosePrivate *p = self->priv;
  const Config c = snapshot(self);

  p->estimator = usvpose::PoseEstimator();
  p->roi_applied = 0;  // the roi, if any, is (re)applied to the first frame
  p->frame = 0;
  p->last_state = GST_USV_POSE_STATE_IDLE;
  p->shown_view = DEFAULT_VIEW;
  p->warned_empty_view = false;
  p->warned_no_selection = false;
  p->warned_no_colour = false;
  p->composition_checked = false;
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
    case GST_EVENT_EOS:
      GST_DEBUG_OBJECT(self, "%s: resetting the track", GST_EVENT_TYPE_NAME(event));
      self->priv->estimator.reset();
      self->priv->last_state = GST_USV_POSE_STATE_IDLE;
      break;
    default:
      break;
  }
  return GST_BASE_TRANSFORM_CLASS(parent_class)->sink_event(trans, event);
}

// A drag with mouse button 1 in a video window selects the object.
static gboolean gst_usv_pose_src_event(GstBaseTransform *trans, GstEvent *event) {
  GstUsvPose *self = GST_USV_POSE(trans);
  GstUsvPosePrivate *p = self->priv;
  gint button;
  gdouble x, y;

  if (GST_EVENT_TYPE(event) == GST_EVENT_RECONFIGURE) p->composition_checked = false;
  if (GST_EVENT_TYPE(event) == GST_EVENT_NAVIGATION) {
    const GstNavigationEventType type = gst_navigation_event_get_type(event);
    if (type == GST_NAVIGATION_EVENT_MOUSE_BUTTON_PRESS &&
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

static GstFlowReturn gst_usv_pose_transform_frame_ip(GstVideoFilter *filter, GstVideoFrame *frame) {
  GstUsvPose *self = GST_USV_POSE(filter);
  GstUsvPosePrivate *p = self->priv;
  const Config c = snapshot(self);
  const int width = GST_VIDEO_FRAME_WIDTH(frame), height = GST_VIDEO_FRAME_HEIGHT(frame);

  usvpose::Pose pose;
  usvpose::FrameView view;
  GstBuffer *buf = frame->buffer;
  try {
    const bool selecting = apply_roi(self, c, width, height);
    view = usvpose::frame_view(frame);
    if (GST_BUFFER_IS_DISCONT(buf) && p->frame > 0) p->estimator.discontinuity();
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
      pose = p->estimator.process(view, c.settings, t);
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
  if (!p->composition_checked) {
    p->composition_checked = true;
    p->use_composition = downstream_blends_compositions(self);
  }
  if (p->use_composition) {
    if (GstVideoOverlayComposition *comp =
            usvpose::overlay_composition(*m, c.overlay, box, width, height, p->canvas)) {
      gst_buffer_add_video_overlay_composition_meta(buf, comp);
      gst_video_overlay_composition_unref(comp);
    }
  } else {
    usvpose::draw_overlay(view, *m, c.overlay, box);
  }
  return GST_FLOW_OK;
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
  filter_class->transform_frame_ip = GST_DEBUG_FUNCPTR(gst_usv_pose_transform_frame_ip);

  gst_type_mark_as_plugin_api(GST_TYPE_USV_POSE_ALGORITHM, GstPluginAPIFlags(0));
  gst_type_mark_as_plugin_api(GST_TYPE_USV_POSE_ORIENTATION, GstPluginAPIFlags(0));
  gst_type_mark_as_plugin_api(GST_TYPE_USV_POSE_VIEW, GstPluginAPIFlags(0));
  gst_type_mark_as_plugin_api(GST_TYPE_USV_POSE_OVERLAY, GstPluginAPIFlags(0));
}
