/* usvpose-harness.c: a complete GstHarness test of usvpose, the way an
 * application's test suite checks what the element attaches to buffers.
 *
 *   cc usvpose-harness.c -o usvpose-harness \
 *       $(pkg-config --cflags --libs gstreamer-check-1.0 gstreamer-usvpose-1.0)
 *   GST_PLUGIN_PATH=build/gst ./usvpose-harness
 */
#include <gst/check/gstcheck.h>
#include <gst/check/gstharness.h>
#include <gst/usvpose/usvposemeta.h>

GST_START_TEST (test_pose_on_every_buffer)
{
  GstHarness *h = gst_harness_new_parse ("videotestsrc num-buffers=3 ! "
      "video/x-raw,format=I420,width=320,height=240 ! usvpose");
  guint64 i;

  gst_harness_play (h);
  for (i = 0; i < 3; i++) {
    GstBuffer *buf = gst_harness_pull (h);
    GstUsvPoseMeta *m = gst_buffer_get_usv_pose_meta (buf);

    fail_unless (m != NULL);
    fail_unless_equals_uint64 (m->frame, i);
    fail_unless (m->state <= GST_USV_POSE_STATE_LOST);
    gst_buffer_unref (buf);
  }
  gst_harness_teardown (h);
}
GST_END_TEST;

static Suite *
usvpose_example_suite (void)
{
  Suite *s = suite_create ("usvpose-example");
  TCase *tc = tcase_create ("general");

  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_pose_on_every_buffer);
  return s;
}

GST_CHECK_MAIN (usvpose_example);
