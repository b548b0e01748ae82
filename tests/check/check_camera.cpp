// End to end, the pose on the water: a usvpose-camera event sent between the
// second and the third buffer gives ground_x and ground_y in the pose log
// from the third buffer on, where the camera model puts the boat; and a
// target gives target_range_px from the first frame.
//
// This needs the vision core's camera model (src/camera.cpp, the estimator
// filling the Pose's ground and target fields): without it these fields
// stay null and this test fails. It is meant to fail until the core lands.
#include "check_common.h"

#include <glib/gstdio.h>

using namespace check;

namespace {

// A value of a flat JSON object line: the raw text after "key":.
std::string raw(const std::string &line, const char *key) {
  const std::string k = std::string("\"") + key + "\":";
  const size_t at = line.find(k);
  if (at == std::string::npos) return "";
  const size_t v = at + k.size();
  return line.substr(v, line.find_first_of(",}", v) - v);
}

}  // namespace

GST_START_TEST(test_camera_event_gives_ground_position_from_next_buffer) {
  gchar *dir = g_dir_make_tmp("usvpose-camera-XXXXXX", nullptr);
  const std::string path = std::string(dir) + "/poses.jsonl";
  // The boat at the principal point ((W - 1) / 2, (H - 1) / 2): it lies on
  // the look direction, altitude * tan(pitch) ahead of the nadir point.
  const cv::Mat frame =
      synth::scene(cv::Size(kWidth, kHeight), ellipse(319.5, 239.5, 30, 12, 0.3), 4);
  GstHarness *h = usvpose_harness([&](GstElement *e) {
    g_object_set(e, "pose-log", path.c_str(), nullptr);
    gst_util_set_object_arg(G_OBJECT(e), "target", "<319.5, 99.5>");
  });
  const double pitch = 30, altitude = 40;
  for (int i = 0; i < 5; ++i) {
    if (i == 2)
      fail_unless(gst_harness_push_event(
          h, gst_event_new_custom(
                 GST_EVENT_CUSTOM_DOWNSTREAM,
                 gst_structure_new("usvpose-camera", "camera-pitch", G_TYPE_DOUBLE, pitch,
                                   "camera-roll", G_TYPE_DOUBLE, 0.0, "camera-hfov",
                                   G_TYPE_DOUBLE, 70.0, "camera-altitude", G_TYPE_INT,
                                   int(altitude), nullptr))));
    gst_buffer_unref(push_pull(h, bgr_buffer(frame, GstClockTime(i) * kFrameDuration)));
  }
  gst_harness_teardown(h);

  std::ifstream in(path);
  std::string line;
  int n = 0;
  const double ahead = (altitude - 0.075) * std::tan(pitch * M_PI / 180);
  while (std::getline(in, line)) {
    g_print("%s\n", line.c_str());
    fail_unless(raw(line, "state") == "\"tracking\"", "frame %d: %s", n, line.c_str());
    const std::string gx = raw(line, "ground_x"), gy = raw(line, "ground_y");
    fail_if(gx.empty() || gy.empty(), "frame %d: no ground_x/ground_y field: %s", n,
            line.c_str());
    if (n < 2) {
      fail_unless(gx == "null" && gy == "null", "frame %d, before the event: %s", n,
                  line.c_str());
    } else {
      fail_if(gx == "null" || gy == "null", "frame %d, after the event: no ground position: %s",
              n, line.c_str());
      fail_unless(std::fabs(std::stod(gx) - ahead) < 0.5 && std::fabs(std::stod(gy)) < 0.5,
                  "frame %d: ground (%s, %s), expected (%.2f, 0)", n, gx.c_str(), gy.c_str(),
                  ahead);
    }
    // The target is 140 px above the boat.
    const std::string px = raw(line, "target_range_px");
    fail_if(px.empty() || px == "null", "frame %d: no target_range_px: %s", n, line.c_str());
    fail_unless(std::fabs(std::stod(px) - 140.0) < 1.5, "frame %d: target_range_px %s", n,
                px.c_str());
    ++n;
  }
  fail_unless_equals_int(n, 5);
  g_unlink(path.c_str());
  g_rmdir(dir);
  g_free(dir);
}
GST_END_TEST;

static Suite *usvpose_camera_suite(void) {
  Suite *s = suite_create("usvpose-camera");
  TCase *tc = tcase_create("camera");
  suite_add_tcase(s, tc);
  tcase_add_test(tc, test_camera_event_gives_ground_position_from_next_buffer);
  return s;
}

GST_CHECK_MAIN(usvpose_camera);
