/* usvpose-poses: reads GstUsvPoseMeta from every buffer after usvpose and
 * prints the pose as JSON Lines, the same fields as the element's pose log
 * (docs/element.md). An example of an application that links the pose meta
 * library through pkg-config:
 *
 *   cc usvpose-poses.c -o usvpose-poses \
 *       $(pkg-config --cflags --libs gstreamer-usvpose-1.0)
 *
 *   usvpose-poses INPUT [--width W] [PROPERTY=VALUE ...]
 *
 *   INPUT           a video file or a URI (rtsp://, file://, ...)
 *   --width W       scale the video to W pixels wide after usvpose
 *                   (videoscale); the meta is rescaled with it, so the
 *                   printed pose is in the scaled picture's pixels
 *   PROPERTY=VALUE  usvpose properties in gst-launch syntax, e.g.
 *                   algorithm=histogramming "roi=<88,109,17,6>"
 *                   "target=<600,200>" camera-pitch=30
 *
 * The pipeline: uridecodebin ! videoconvert ! usvpose [! videoscale
 * ! video/x-raw,width=W,pixel-aspect-ratio=1/1] ! fakesink, with a buffer
 * probe on the fakesink's pad reading the meta. The plugin is found on GST_PLUGIN_PATH (for an
 * uninstalled build: GST_PLUGIN_PATH=build/gst).
 */
#include <gst/gst.h>
#include <gst/usvpose/usvposemeta.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* A number with @format's digits, or null when not valid (or not finite),
 * as the element's pose log writes it. */
static void
print_number_as (GString * line, const gchar * key, gdouble v, gboolean valid,
    const gchar * format)
{
  gchar buf[G_ASCII_DTOSTR_BUF_SIZE];

  g_string_append_printf (line, ",\"%s\":", key);
  if (valid && isfinite (v))
    g_string_append (line, g_ascii_formatd (buf, sizeof buf, format, v));
  else
    g_string_append (line, "null");
}

static void
print_number (GString * line, const gchar * key, gdouble v, gboolean valid)
{
  print_number_as (line, key, v, valid, "%.6f");
}

/* One pose-log line for a buffer's GstUsvPoseMeta. */
static GstPadProbeReturn
on_buffer (GstPad * pad, GstPadProbeInfo * info, gpointer user_data)
{
  GstBuffer *buf = GST_PAD_PROBE_INFO_BUFFER (info);
  GstUsvPoseMeta *m = gst_buffer_get_usv_pose_meta (buf);
  guint *missing = user_data;
  GString *line;
  gboolean tracking;

  (void) pad;
  if (m == NULL) {
    (*missing)++;
    return GST_PAD_PROBE_OK;
  }
  tracking = m->state == GST_USV_POSE_STATE_TRACKING;
  line = g_string_new (NULL);
  g_string_append_printf (line, "{\"frame\":%" G_GUINT64_FORMAT ",\"pts\":", m->frame);
  if (GST_BUFFER_PTS_IS_VALID (buf))
    g_string_append_printf (line, "%" G_GUINT64_FORMAT, GST_BUFFER_PTS (buf));
  else
    g_string_append (line, "null");
  g_string_append_printf (line, ",\"state\":\"%s\"",
      gst_usv_pose_state_get_name (m->state));
  print_number (line, "x", m->x, tracking);
  print_number (line, "y", m->y, tracking);
  print_number (line, "theta", m->theta, tracking);
  print_number (line, "heading", m->heading, m->has_heading);
  print_number (line, "confidence", m->confidence, TRUE);
  print_number (line, "width", m->width, tracking);
  print_number (line, "height", m->height, tracking);
  /* Known with the hybrid algorithm (velocity), a camera (on the water,
   * geodetic, target_range) or a target (target_*); null otherwise. */
  print_number (line, "vx", m->vx, m->has_velocity);
  print_number (line, "vy", m->vy, m->has_velocity);
  print_number (line, "ground_x", m->ground_x, m->has_ground);
  print_number (line, "ground_y", m->ground_y, m->has_ground);
  print_number (line, "ground_theta", m->ground_theta, m->has_ground);
  print_number (line, "ground_heading", m->ground_heading,
      m->has_ground_heading);
  print_number (line, "ground_speed", m->ground_speed, m->has_ground_speed);
  print_number_as (line, "latitude", m->latitude, m->has_geodetic, "%.8f");
  print_number_as (line, "longitude", m->longitude, m->has_geodetic, "%.8f");
  print_number (line, "target_bearing", m->target_bearing,
      m->has_target_bearing);
  print_number (line, "target_range", m->target_range, m->has_target_range);
  print_number (line, "target_range_px", m->target_range_px,
      m->has_target_range_px);
  g_string_append (line, "}\n");
  fputs (line->str, stdout);
  fflush (stdout);
  g_string_free (line, TRUE);
  return GST_PAD_PROBE_OK;
}

static void
usage (FILE * to)
{
  fputs ("Usage: usvpose-poses INPUT [--width W] [PROPERTY=VALUE ...]\n"
      "Prints the GstUsvPoseMeta of every frame as JSON Lines.\n", to);
}

int
main (int argc, char **argv)
{
  const gchar *input = NULL;
  gint width = 0;
  GPtrArray *props = g_ptr_array_new ();
  GstElement *pipeline, *src, *pose, *sink;
  GstPad *pad;
  GstBus *bus;
  GstMessage *msg;
  GError *err = NULL;
  gchar *desc, *uri;
  guint missing = 0;
  int rc = 0;

  gst_init (&argc, &argv);
  for (int i = 1; i < argc; i++) {
    if (!strcmp (argv[i], "-h") || !strcmp (argv[i], "--help")) {
      usage (stdout);
      return 0;
    } else if (!strcmp (argv[i], "--width") && i + 1 < argc) {
      width = atoi (argv[++i]);
      if (width < 16 || width % 2) {
        fprintf (stderr, "usvpose-poses: --width must be even and >= 16\n");
        return 2;
      }
    } else if (strchr (argv[i], '=') && input) {
      g_ptr_array_add (props, argv[i]);
    } else if (!input) {
      input = argv[i];
    } else {
      usage (stderr);
      return 2;
    }
  }
  if (!input) {
    usage (stderr);
    return 2;
  }

  if (width > 0)
    desc = g_strdup_printf ("uridecodebin name=src ! videoconvert ! usvpose name=pose "
        "! videoscale ! video/x-raw,width=%d,pixel-aspect-ratio=1/1 "
        "! fakesink name=sink sync=false", width);
  else
    desc = g_strdup ("uridecodebin name=src ! videoconvert ! usvpose name=pose "
        "! fakesink name=sink sync=false");
  pipeline = gst_parse_launch (desc, &err);
  g_free (desc);
  if (!pipeline || err) {
    fprintf (stderr, "usvpose-poses: cannot build the pipeline: %s\n",
        err ? err->message : "?");
    fprintf (stderr, "  (is the usvpose plugin on GST_PLUGIN_PATH?)\n");
    return 1;
  }

  src = gst_bin_get_by_name (GST_BIN (pipeline), "src");
  uri = gst_uri_is_valid (input) ? g_strdup (input) : gst_filename_to_uri (input, &err);
  if (!uri) {
    fprintf (stderr, "usvpose-poses: %s: %s\n", input, err ? err->message : "?");
    return 1;
  }
  g_object_set (src, "uri", uri, NULL);
  g_free (uri);
  gst_object_unref (src);

  pose = gst_bin_get_by_name (GST_BIN (pipeline), "pose");
  for (guint i = 0; i < props->len; i++) {
    gchar **kv = g_strsplit (g_ptr_array_index (props, i), "=", 2);
    if (!g_object_class_find_property (G_OBJECT_GET_CLASS (pose), kv[0])) {
      fprintf (stderr, "usvpose-poses: usvpose has no property '%s'\n", kv[0]);
      return 2;
    }
    gst_util_set_object_arg (G_OBJECT (pose), kv[0], kv[1]);
    g_strfreev (kv);
  }
  gst_object_unref (pose);

  sink = gst_bin_get_by_name (GST_BIN (pipeline), "sink");
  pad = gst_element_get_static_pad (sink, "sink");
  gst_pad_add_probe (pad, GST_PAD_PROBE_TYPE_BUFFER, on_buffer, &missing, NULL);
  gst_object_unref (pad);
  gst_object_unref (sink);

  gst_element_set_state (pipeline, GST_STATE_PLAYING);
  bus = gst_element_get_bus (pipeline);
  msg = gst_bus_timed_pop_filtered (bus, GST_CLOCK_TIME_NONE,
      GST_MESSAGE_EOS | GST_MESSAGE_ERROR);
  if (GST_MESSAGE_TYPE (msg) == GST_MESSAGE_ERROR) {
    gchar *debug = NULL;
    gst_message_parse_error (msg, &err, &debug);
    fprintf (stderr, "usvpose-poses: error from %s: %s\n  %s\n",
        GST_OBJECT_NAME (GST_MESSAGE_SRC (msg)), err->message, debug ? debug : "");
    g_clear_error (&err);
    g_free (debug);
    rc = 1;
  }
  gst_message_unref (msg);
  gst_object_unref (bus);
  gst_element_set_state (pipeline, GST_STATE_NULL);
  gst_object_unref (pipeline);
  g_ptr_array_free (props, TRUE);
  if (missing) {
    fprintf (stderr, "usvpose-poses: %u buffers had no GstUsvPoseMeta\n", missing);
    rc = rc ? rc : 1;
  }
  return rc;
}
