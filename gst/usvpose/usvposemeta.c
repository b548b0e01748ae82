#include "usvposemeta.h"

#include <math.h>
#include <string.h>

#include <gst/video/video.h>

static const gchar *const state_names[] = { "idle", "searching", "tracking", "lost" };

const gchar *
gst_usv_pose_state_get_name (GstUsvPoseState state)
{
  if ((guint) state >= G_N_ELEMENTS (state_names))
    return "idle";
  return state_names[state];
}

GType
gst_usv_pose_meta_api_get_type (void)
{
  static GType type = 0;
  static const gchar *tags[] = { GST_META_TAG_VIDEO_STR,
    GST_META_TAG_VIDEO_SIZE_STR, GST_META_TAG_VIDEO_ORIENTATION_STR, NULL
  };

  if (g_once_init_enter (&type)) {
    GType t = gst_meta_api_type_register ("GstUsvPoseMetaAPI", tags);
    g_once_init_leave (&type, t);
  }
  return type;
}

static gboolean
usv_pose_meta_init (GstMeta * meta, gpointer params, GstBuffer * buffer)
{
  GstUsvPoseMeta *m = (GstUsvPoseMeta *) meta;

  (void) params;
  (void) buffer;
  /* Every field after the GstMeta header zero (no has_ flag set, the
   * padding too), the state idle. */
  memset ((guint8 *) m + sizeof (GstMeta), 0, sizeof (*m) - sizeof (GstMeta));
  m->state = GST_USV_POSE_STATE_IDLE;
  return TRUE;
}

static gdouble
fold (gdouble a, gdouble period)
{
  a = fmod (a, period);
  if (a > period / 2)
    a -= period;
  if (a <= -period / 2)
    a += period;
  return a;
}

static gboolean
usv_pose_meta_transform (GstBuffer * dest, GstMeta * meta, GstBuffer * buffer,
    GQuark type, gpointer data)
{
  const GstUsvPoseMeta *src = (const GstUsvPoseMeta *) meta;
  GstUsvPoseMeta *out;
  gdouble sx = 1.0, sy = 1.0;

  (void) buffer;
  if (GST_META_TRANSFORM_IS_COPY (type)) {
    /* plain copy */
  } else if (GST_VIDEO_META_TRANSFORM_IS_SCALE (type)) {
    const GstVideoMetaTransform *t = (const GstVideoMetaTransform *) data;
    if (GST_VIDEO_INFO_WIDTH (t->in_info) <= 0
        || GST_VIDEO_INFO_HEIGHT (t->in_info) <= 0)
      return FALSE;
    sx = (gdouble) GST_VIDEO_INFO_WIDTH (t->out_info) /
        GST_VIDEO_INFO_WIDTH (t->in_info);
    sy = (gdouble) GST_VIDEO_INFO_HEIGHT (t->out_info) /
        GST_VIDEO_INFO_HEIGHT (t->in_info);
  } else {
    return FALSE;
  }

  out = gst_buffer_add_usv_pose_meta (dest);
  if (!out)
    return FALSE;
  out->frame = src->frame;
  out->state = src->state;
  out->confidence = src->confidence;
  out->has_heading = src->has_heading;
  /* Pixel centres sit at integer coordinates: pixel i covers [i - 0.5,
   * i + 0.5), so the scaled picture's edge (-0.5) matches the original's. */
  if (src->state == GST_USV_POSE_STATE_TRACKING) {
    out->x = (src->x + 0.5) * sx - 0.5;
    out->y = (src->y + 0.5) * sy - 0.5;
  } else {
    out->x = src->x;            /* 0: there is no position to move */
    out->y = src->y;
  }
  /* Angles and extents follow the axis through the (possibly anisotropic)
   * scale: direction (cos, sin) becomes (sx cos, sy sin). */
  out->theta = fold (atan2 (sy * sin (src->theta), sx * cos (src->theta)), G_PI);
  out->heading = src->has_heading ?
      fold (atan2 (sy * sin (src->heading), sx * cos (src->heading)), 2 * G_PI) : 0.0;
  out->width = src->width * hypot (sx * cos (src->theta), sy * sin (src->theta));
  out->height = src->height * hypot (sx * sin (src->theta), sy * cos (src->theta));

  /* The image velocity scales with the picture; the distance to the target
   * point by the geometric mean of the factors (exact for uniform scaling:
   * the direction to the point is not carried). */
  out->has_velocity = src->has_velocity;
  out->vx = src->vx * sx;
  out->vy = src->vy * sy;
  out->has_target_range_px = src->has_target_range_px;
  out->target_range_px = src->target_range_px * sqrt (sx * sy);
  /* On the water, geodetic, and the bearing relative to the bow: not in
   * pixels, copied as they are. */
  out->has_ground = src->has_ground;
  out->ground_x = src->ground_x;
  out->ground_y = src->ground_y;
  out->ground_theta = src->ground_theta;
  out->has_ground_heading = src->has_ground_heading;
  out->ground_heading = src->ground_heading;
  out->has_ground_speed = src->has_ground_speed;
  out->ground_speed = src->ground_speed;
  out->has_geodetic = src->has_geodetic;
  out->latitude = src->latitude;
  out->longitude = src->longitude;
  out->has_target_bearing = src->has_target_bearing;
  out->target_bearing = src->target_bearing;
  out->has_target_range = src->has_target_range;
  out->target_range = src->target_range;
  return TRUE;
}

const GstMetaInfo *
gst_usv_pose_meta_get_info (void)
{
  static const GstMetaInfo *info = NULL;

  if (g_once_init_enter ((GstMetaInfo **) & info)) {
    const GstMetaInfo *mi = gst_meta_register (GST_USV_POSE_META_API_TYPE,
        "GstUsvPoseMeta", sizeof (GstUsvPoseMeta), usv_pose_meta_init,
        NULL, usv_pose_meta_transform);
    g_once_init_leave ((GstMetaInfo **) & info, (GstMetaInfo *) mi);
  }
  return info;
}

GstUsvPoseMeta *
gst_buffer_get_usv_pose_meta (GstBuffer * buffer)
{
  g_return_val_if_fail (GST_IS_BUFFER (buffer), NULL);
  return (GstUsvPoseMeta *) gst_buffer_get_meta (buffer,
      GST_USV_POSE_META_API_TYPE);
}

GstUsvPoseMeta *
gst_buffer_add_usv_pose_meta (GstBuffer * buffer)
{
  g_return_val_if_fail (GST_IS_BUFFER (buffer), NULL);
  return (GstUsvPoseMeta *) gst_buffer_add_meta (buffer,
      GST_USV_POSE_META_INFO, NULL);
}

GstStructure *
gst_usv_pose_meta_to_structure (const GstUsvPoseMeta * meta, const gchar * name)
{
  GstStructure *s;

  g_return_val_if_fail (meta != NULL && name != NULL, NULL);
  s = gst_structure_new (name, "frame", G_TYPE_UINT64, meta->frame,
      "state", G_TYPE_STRING, gst_usv_pose_state_get_name (meta->state), NULL);
  if (meta->state == GST_USV_POSE_STATE_TRACKING)
    gst_structure_set (s, "x", G_TYPE_DOUBLE, meta->x, "y", G_TYPE_DOUBLE,
        meta->y, "theta", G_TYPE_DOUBLE, meta->theta, NULL);
  if (meta->has_heading)
    gst_structure_set (s, "heading", G_TYPE_DOUBLE, meta->heading, NULL);
  gst_structure_set (s, "confidence", G_TYPE_DOUBLE, meta->confidence, NULL);
  if (meta->state == GST_USV_POSE_STATE_TRACKING)
    gst_structure_set (s, "width", G_TYPE_DOUBLE, meta->width, "height",
        G_TYPE_DOUBLE, meta->height, NULL);
  /* The pose log's names, so that structure, message and log agree. */
  if (meta->has_velocity)
    gst_structure_set (s, "vx", G_TYPE_DOUBLE, meta->vx, "vy", G_TYPE_DOUBLE,
        meta->vy, NULL);
  if (meta->has_ground)
    gst_structure_set (s, "ground_x", G_TYPE_DOUBLE, meta->ground_x,
        "ground_y", G_TYPE_DOUBLE, meta->ground_y, "ground_theta",
        G_TYPE_DOUBLE, meta->ground_theta, NULL);
  if (meta->has_ground_heading)
    gst_structure_set (s, "ground_heading", G_TYPE_DOUBLE,
        meta->ground_heading, NULL);
  if (meta->has_ground_speed)
    gst_structure_set (s, "ground_speed", G_TYPE_DOUBLE, meta->ground_speed,
        NULL);
  if (meta->has_geodetic)
    gst_structure_set (s, "latitude", G_TYPE_DOUBLE, meta->latitude,
        "longitude", G_TYPE_DOUBLE, meta->longitude, NULL);
  if (meta->has_target_bearing)
    gst_structure_set (s, "target_bearing", G_TYPE_DOUBLE,
        meta->target_bearing, NULL);
  if (meta->has_target_range)
    gst_structure_set (s, "target_range", G_TYPE_DOUBLE, meta->target_range,
        NULL);
  if (meta->has_target_range_px)
    gst_structure_set (s, "target_range_px", G_TYPE_DOUBLE,
        meta->target_range_px, NULL);
  return s;
}
