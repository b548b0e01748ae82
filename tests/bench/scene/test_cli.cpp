// Tests of the usvpose-scene program (its path in $USVPOSE_SCENE): --list,
// errors, and one tiny scene written and read back — the CSV byte for byte
// against the renderer, the MP4 decoded through GStreamer and compared with
// the renderer's frames.

#include <gst/app/gstappsink.h>
#include <gst/gst.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "render.h"
#include "suite.h"

namespace fs = std::filesystem;

namespace {

std::string program() {
  const char *p = std::getenv("USVPOSE_SCENE");
  return p ? p : "usvpose-scene";
}

// Runs the program with `args`; returns its exit code, stdout in `out`.
int run(const std::string &args, std::string *out = nullptr) {
  const std::string cmd = "'" + program() + "' " + args + " 2>/dev/null";
  FILE *f = popen(cmd.c_str(), "r");
  if (!f) return -1;
  std::string s;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, f)) > 0) s.append(buf, n);
  const int st = pclose(f);
  if (out) *out = s;
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

std::string slurp(const fs::path &p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class TempDir {
 public:
  TempDir() {
    std::string t = (fs::temp_directory_path() / "usvpose-scene-test-XXXXXX").string();
    path_ = mkdtemp(t.data()) ? t : "";
  }
  ~TempDir() {
    std::error_code ec;
    if (!path_.empty()) fs::remove_all(path_, ec);
  }
  const std::string &path() const { return path_; }

 private:
  std::string path_;
};

// Decodes an MP4 to BGR frames through GStreamer.
std::vector<cv::Mat> decode(const std::string &file) {
  std::vector<cv::Mat> frames;
  GError *err = nullptr;
  const std::string desc = "filesrc location=\"" + file +
                           "\" ! qtdemux ! h264parse ! avdec_h264 ! videoconvert ! "
                           "video/x-raw,format=BGR ! appsink name=sink sync=false";
  GstElement *pipe = gst_parse_launch(desc.c_str(), &err);
  if (!pipe) {
    ADD_FAILURE() << "cannot build the decoder: " << (err ? err->message : "?");
    if (err) g_error_free(err);
    return frames;
  }
  GstElement *sink = gst_bin_get_by_name(GST_BIN(pipe), "sink");
  gst_element_set_state(pipe, GST_STATE_PLAYING);
  for (;;) {
    GstSample *s = gst_app_sink_pull_sample(GST_APP_SINK(sink));
    if (!s) break;
    GstCaps *caps = gst_sample_get_caps(s);
    const GstStructure *st = gst_caps_get_structure(caps, 0);
    int w = 0, h = 0;
    gst_structure_get_int(st, "width", &w);
    gst_structure_get_int(st, "height", &h);
    GstBuffer *b = gst_sample_get_buffer(s);
    GstMapInfo m;
    gst_buffer_map(b, &m, GST_MAP_READ);
    const size_t stride = (size_t(w) * 3 + 3) & ~size_t(3);
    cv::Mat f(h, w, CV_8UC3);
    for (int y = 0; y < h; ++y) std::memcpy(f.ptr(y), m.data + y * stride, size_t(w) * 3);
    gst_buffer_unmap(b, &m);
    gst_sample_unref(s);
    frames.push_back(f);
  }
  gst_element_set_state(pipe, GST_STATE_NULL);
  gst_object_unref(sink);
  gst_object_unref(pipe);
  return frames;
}

TEST(Cli, ListsTheSuite) {
  std::string out;
  ASSERT_EQ(run("--list", &out), 0);
  std::vector<std::string> names;
  std::istringstream in(out);
  for (std::string line; std::getline(in, line);) names.push_back(line);
  EXPECT_GE(names.size(), 10u);
  EXPECT_EQ(names, usvpose::scene::scene_names());
  ASSERT_EQ(run("--describe", &out), 0);
  EXPECT_NE(out.find("trial1"), std::string::npos);
}

TEST(Cli, RejectsBadArguments) {
  TempDir d;
  EXPECT_EQ(run("no-such-scene --out " + d.path()), 2);
  EXPECT_EQ(run("trial1"), 2);                                        // no --out
  EXPECT_EQ(run("trial1 --out " + d.path() + " --width 321"), 2);     // odd
  EXPECT_EQ(run("trial1 --out " + d.path() + " --frames 0"), 2);
  EXPECT_EQ(run("trial1 --out " + d.path() + " --bitrate x"), 2);
  EXPECT_EQ(run("trial1 --out " + d.path() + " --bogus 1"), 2);
  EXPECT_TRUE(fs::is_empty(d.path()));
}

TEST(Cli, WritesTheVideoAndTheTruth) {
  TempDir d;
  ASSERT_FALSE(d.path().empty());
  const std::string out = d.path() + "/sub";
  ASSERT_EQ(run("trial2 --out " + out + " --width 320 --height 180 --frames 10 --seed 3"), 0);
  const fs::path csv = fs::path(out) / "trial2.gt.csv", mp4 = fs::path(out) / "trial2.mp4";
  ASSERT_TRUE(fs::exists(csv));
  ASSERT_TRUE(fs::exists(mp4));

  // The CSV: the exact header, then one row per frame, as the renderer says.
  const auto scene = usvpose::scene::make_scene("trial2", 3);
  const usvpose::scene::Renderer r(*scene, cv::Size(320, 180), 3);
  std::string expected = usvpose::scene::csv_header();
  std::vector<cv::Mat> rendered;
  for (int i = 0; i < 10; ++i) {
    const usvpose::scene::Frame f = r.render(i);
    expected += usvpose::scene::csv_row(i, f.truth, f.ground);
    rendered.push_back(f.bgr);
  }
  const std::string got = slurp(csv);
  EXPECT_EQ(got.substr(0, got.find('\n') + 1),
            "frame,visible,x,y,theta,heading,bx,by,bw,bh,area,"
            "ground_x,ground_y,ground_heading,ground_theta,speed,range,"
            "camera_pitch,camera_roll,camera_hfov,camera_altitude,camera_yaw,"
            "camera_x,camera_y,world_x,world_y\n");
  EXPECT_EQ(got, expected);
  std::istringstream in(got);
  std::string line;
  std::getline(in, line);
  int rows = 0;
  while (std::getline(in, line)) {
    EXPECT_EQ(std::count(line.begin(), line.end(), ','), 25) << line;
    EXPECT_EQ(line.rfind(std::to_string(rows) + ",1,", 0), 0u) << line;  // visible throughout
    // The camera columns read back as the camera the renderer used (degrees,
    // shake included), the range as the camera-to-hull distance.
    std::vector<double> v;
    std::istringstream fields(line);
    for (std::string field; std::getline(fields, field, ',');) v.push_back(std::atof(field.c_str()));
    ASSERT_EQ(v.size(), 26u);
    const double t = rows / 30.0, deg = 180 / M_PI;
    const usvpose::scene::Camera cam = r.camera_at(t);
    EXPECT_NEAR(v[17], cam.pose().pitch * deg, 1e-6) << line;
    EXPECT_NEAR(v[18], cam.pose().roll * deg, 1e-6) << line;
    EXPECT_NEAR(v[19], scene->hfov * deg, 1e-6) << line;
    EXPECT_NEAR(v[20], cam.centre()[2], 1e-4) << line;
    EXPECT_NEAR(v[21], cam.pose().yaw * deg, 1e-6) << line;
    EXPECT_NEAR(v[16], cv::norm(r.boat_at(t).position - cam.centre()), 1e-4) << line;
    EXPECT_NEAR(v[15], scene->boat.at(t).speed, 1e-4) << line;
    EXPECT_GT(v[15], 7);  // trial2's boat goes at 8-8.5 m/s
    // The world positions: the camera centre's and the hull centre's x, y.
    EXPECT_NEAR(v[22], cam.centre()[0], 1e-4) << line;
    EXPECT_NEAR(v[23], cam.centre()[1], 1e-4) << line;
    EXPECT_NEAR(v[24], r.boat_at(t).position[0], 1e-4) << line;
    EXPECT_NEAR(v[25], r.boat_at(t).position[1], 1e-4) << line;
    ++rows;
  }
  EXPECT_EQ(rows, 10);

  // The MP4: 10 frames of 320x180 that look like the rendered ones.
  const std::vector<cv::Mat> frames = decode(mp4.string());
  ASSERT_EQ(frames.size(), 10u);
  for (size_t i = 0; i < frames.size(); ++i) {
    ASSERT_EQ(frames[i].size(), cv::Size(320, 180));
    const double psnr = cv::PSNR(frames[i], rendered[i]);
    EXPECT_GT(psnr, 28) << "frame " << i;
  }
  // The same seed writes the same truth again.
  ASSERT_EQ(run("trial2 --out " + out + " --width 320 --height 180 --frames 10 --seed 3 --no-video"),
            0);
  EXPECT_EQ(slurp(csv), got);
}

TEST(Cli, WritesAPicture) {
  TempDir d;
  ASSERT_EQ(run("exit --out " + d.path() + " --width 640 --height 360 --frames 3 --png 2 "
                "--png-width 320 --no-video"),
            0);
  EXPECT_FALSE(fs::exists(fs::path(d.path()) / "exit.mp4"));
  const std::string png = slurp(fs::path(d.path()) / "exit.png");
  ASSERT_GT(png.size(), 24u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
  // width and height in the IHDR chunk, big-endian
  auto be32 = [&](size_t o) {
    return (unsigned(uint8_t(png[o])) << 24) | (unsigned(uint8_t(png[o + 1])) << 16) |
           (unsigned(uint8_t(png[o + 2])) << 8) | unsigned(uint8_t(png[o + 3]));
  };
  EXPECT_EQ(be32(16), 320u);
  EXPECT_EQ(be32(20), 180u);
  const std::string csv = slurp(fs::path(d.path()) / "exit.gt.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 4);  // header and 3 frames
}

}  // namespace

int main(int argc, char **argv) {
  gst_init(&argc, &argv);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
