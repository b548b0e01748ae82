/* GstUsvPoseMeta: the pose of the rescue boat (USV) found in a video frame.
 *
 * Attached by the usvpose element to every buffer it processes. Link to
 * gstreamer-usvpose-1.0 (pkg-config) and include <gst/usvpose/usvposemeta.h>.
 */
#ifndef __GST_USV_POSE_META_H__
#define __GST_USV_POSE_META_H__

#include <gst/gst.h>

G_BEGIN_DECLS

/**
 * GstUsvPoseState:
 * @GST_USV_POSE_STATE_IDLE: no object model yet (histogramming without a selection)
 * @GST_USV_POSE_STATE_SEARCHING: a model exists; the object has not been found in this stream yet
 * @GST_USV_POSE_STATE_TRACKING: the pose fields are valid for this frame
 * @GST_USV_POSE_STATE_LOST: the object was found earlier in this stream but not in this frame
 */
typedef enum {
  GST_USV_POSE_STATE_IDLE,
  GST_USV_POSE_STATE_SEARCHING,
  GST_USV_POSE_STATE_TRACKING,
  GST_USV_POSE_STATE_LOST,
} GstUsvPoseState;

typedef struct _GstUsvPoseMeta GstUsvPoseMeta;

/**
 * GstUsvPoseMeta:
 * @meta: parent #GstMeta
 * @frame: index of the buffer since the element started, from 0
 * @state: the #GstUsvPoseState
 * @x: blob centroid, pixels (valid when tracking)
 * @y: blob centroid, pixels (valid when tracking)
 * @theta: blob axis, radians in (-pi/2, pi/2], image coordinates (x right,
 *   y down, measured from +x toward +y) (valid when tracking)
 * @has_heading: whether @heading is known
 * @heading: bow direction, radians in (-pi, pi] (valid when @has_heading)
 * @confidence: 0..1, how strongly the blob matches the colour model
 * @width: fitted box extent along @theta, pixels (valid when tracking)
 * @height: fitted box extent across @theta, pixels (valid when tracking)
 * @has_velocity: whether @vx and @vy are known (tracking with the hybrid
 *   algorithm, once its motion model has measured the velocity)
 * @vx: image velocity along x, pixels per second (valid when @has_velocity)
 * @vy: image velocity along y, pixels per second (valid when @has_velocity)
 * @has_ground: whether @ground_x, @ground_y and @ground_theta are known
 *   (tracking, with a complete camera: pitch, roll, hfov and altitude)
 * @ground_x: the hull's centre on the water, metres forward of the camera's
 *   nadir point along its horizontal look direction (valid when @has_ground)
 * @ground_y: the hull's centre on the water, metres to the right of the
 *   look direction, seen from above (valid when @has_ground)
 * @ground_theta: the hull's axis on the water, radians in (-pi/2, pi/2],
 *   from forward toward right, or from north (clockwise) when the camera's
 *   heading is known (valid when @has_ground)
 * @has_ground_heading: whether @ground_heading is known
 * @ground_heading: the bow direction on the water, radians in (-pi, pi],
 *   measured as @ground_theta (valid when @has_ground_heading)
 * @has_ground_speed: whether @ground_speed is known
 * @ground_speed: the hull's speed over the water relative to the camera's
 *   nadir point, metres per second (valid when @has_ground_speed)
 * @has_geodetic: whether @latitude and @longitude are known (a complete
 *   camera with the drone's latitude, longitude and heading)
 * @latitude: the hull's latitude, degrees (valid when @has_geodetic)
 * @longitude: the hull's longitude, degrees (valid when @has_geodetic)
 * @has_target_bearing: whether @target_bearing is known
 * @target_bearing: direction of the target point relative to the bow,
 *   radians in (-pi, pi], positive to starboard (clockwise seen from
 *   above); measured on the water with a complete camera, otherwise in the
 *   image (an image angle, from the image heading toward +y) (valid when
 *   @has_target_bearing)
 * @has_target_range: whether @target_range is known
 * @target_range: distance from the hull's centre to the target point on
 *   the water, metres (needs a complete camera) (valid when
 *   @has_target_range)
 * @has_target_range_px: whether @target_range_px is known
 * @target_range_px: distance from the blob centroid to the target point in
 *   the image, pixels (valid when @has_target_range_px)
 *
 * Coordinates are in the pixels of the buffer the meta is attached to: the
 * meta's transform rescales them when videoscale/videoconvertscale resizes,
 * with pixel centres at integer coordinates (x' = (x + 0.5) * sx - 0.5, as
 * the scalers themselves sample); @width and @height scale by the factors,
 * @vx by sx and @vy by sy, and @target_range_px by sqrt (sx * sy) (exact
 * for uniform scaling only: the meta does not carry the target point, so
 * the direction to it is not known). The fields on the water, the
 * geodetic ones and @target_bearing are copied unchanged: they do not
 * depend on the picture's size (an image-space @target_bearing is relative
 * to the bow, which uniform scaling keeps exactly).
 *
 * Fields are only ever added at the end, each valid when its has_ flag is
 * set; the reserved padding keeps the struct's size for a few additions, so
 * that code built against an older header keeps working.
 */
struct _GstUsvPoseMeta {
  GstMeta meta;

  guint64 frame;
  GstUsvPoseState state;
  gdouble x, y;
  gdouble theta;
  gboolean has_heading;
  gdouble heading;
  gdouble confidence;
  gdouble width, height;

  gboolean has_velocity;
  gdouble vx, vy;
  gboolean has_ground;
  gdouble ground_x, ground_y, ground_theta;
  gboolean has_ground_heading;
  gdouble ground_heading;
  gboolean has_ground_speed;
  gdouble ground_speed;
  gboolean has_geodetic;
  gdouble latitude, longitude;
  gboolean has_target_bearing;
  gdouble target_bearing;
  gboolean has_target_range;
  gdouble target_range;
  gboolean has_target_range_px;
  gdouble target_range_px;

  /*< private >*/
  gpointer _gst_reserved[GST_PADDING];
};

GType gst_usv_pose_meta_api_get_type (void);
#define GST_USV_POSE_META_API_TYPE (gst_usv_pose_meta_api_get_type ())

const GstMetaInfo *gst_usv_pose_meta_get_info (void);
#define GST_USV_POSE_META_INFO (gst_usv_pose_meta_get_info ())

/**
 * gst_buffer_get_usv_pose_meta:
 * @buffer: a #GstBuffer
 *
 * A function rather than the usual macro, so that bindings (PyGObject
 * through the GstUsvPose-1.0 typelib) get the meta with its fields.
 *
 * Returns: (transfer none) (nullable): the #GstUsvPoseMeta of @buffer, or %NULL.
 */
GstUsvPoseMeta *gst_buffer_get_usv_pose_meta (GstBuffer * buffer);

/**
 * gst_buffer_add_usv_pose_meta: (skip)
 * @buffer: a writable #GstBuffer
 *
 * Returns: (transfer none): a new #GstUsvPoseMeta on @buffer, all fields zero
 *   and the state idle.
 */
GstUsvPoseMeta *gst_buffer_add_usv_pose_meta (GstBuffer * buffer);

/* "idle", "searching", "tracking" or "lost". */
const gchar *gst_usv_pose_state_get_name (GstUsvPoseState state);

/* A new GstStructure called @name with the fields frame (guint64), state
 * (string) and, when tracking, x, y, theta, confidence, width, height
 * (gdouble), and heading (gdouble) when known; then each of vx, vy,
 * ground_x, ground_y, ground_theta, ground_heading, ground_speed, latitude,
 * longitude, target_bearing, target_range, target_range_px (gdouble) when
 * its has_ flag is set, named as in the pose log. Absent fields are null in
 * the pose log. The usvpose element uses it for the ROI meta's "usv-pose" param
 * and its bus message, so both carry exactly the meta's values. */
GstStructure *gst_usv_pose_meta_to_structure (const GstUsvPoseMeta * meta,
    const gchar * name);

G_END_DECLS

#endif /* __GST_USV_POSE_META_H__ */
