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
 *
 * Coordinates are in the pixels of the buffer the meta is attached to: the
 * meta's transform rescales them when videoscale/videoconvertscale resizes,
 * with pixel centres at integer coordinates (x' = (x + 0.5) * sx - 0.5, as
 * the scalers themselves sample); @width and @height scale by the factors.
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
 * (gdouble), and heading (gdouble) when known. Absent fields are null in the
 * pose log. The usvpose element uses it for the ROI meta's "usv-pose" param
 * and its bus message, so both carry exactly the meta's values. */
GstStructure *gst_usv_pose_meta_to_structure (const GstUsvPoseMeta * meta,
    const gchar * name);

G_END_DECLS

#endif /* __GST_USV_POSE_META_H__ */
