// Tests of the benchmark scorer: hand-made truth and logs with answers worked
// out by hand, the axis fold by pi and the heading fold by 2 pi, the counts,
// the F-test and the Welch t-test against reference values, and malformed
// input through the real usvpose-score binary ($USVPOSE_SCORE).
//
// The reference p-values below were computed with 30-digit arithmetic from
// the regularized incomplete beta function (the closed forms of the F and t
// CDFs) and checked against a numerical integration of the densities; the
// tests here integrate the densities again (Simpson's rule), independently of
// Boost, to confirm each reference number before comparing the scorer's.

#include <gio/gio.h>
#include <glib/gstdio.h>
#include <gtest/gtest.h>
#include <json-glib/json-glib.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>

#include "score.h"

using namespace usvscore;

namespace {

// ---------------------------------------------------------------------------
// Independent check of the reference p-values: Simpson's rule on the
// densities, normalised with std::lgamma.

double simpson(const std::function<double(double)> &f, double a, double b, int n = 200000) {
  if (n % 2) ++n;
  const double h = (b - a) / n;
  double s = f(a) + f(b);
  for (int i = 1; i < n; ++i) s += f(a + i * h) * (i % 2 ? 4 : 2);
  return s * h / 3;
}

double t_pdf(double x, double nu) {
  const double lc = std::lgamma((nu + 1) / 2) - std::lgamma(nu / 2) - 0.5 * std::log(nu * M_PI);
  return std::exp(lc - (nu + 1) / 2 * std::log1p(x * x / nu));
}

// P(T <= t) for t < 0: the tail integrated directly from -200 (the mass
// beyond is below 1e-25 for the degrees of freedom used here).
double t_cdf_numeric(double t, double nu) {
  return simpson([nu](double x) { return t_pdf(x, nu); }, -200, t);
}

double f_pdf(double x, double d1, double d2) {
  if (x <= 0) return 0;
  const double lc = std::lgamma((d1 + d2) / 2) - std::lgamma(d1 / 2) - std::lgamma(d2 / 2) +
                    d1 / 2 * std::log(d1 / d2);
  return std::exp(lc + (d1 / 2 - 1) * std::log(x) - (d1 + d2) / 2 * std::log1p(d1 * x / d2));
}

double f_p_two_tailed_numeric(double f, double d1, double d2) {
  const double lower = simpson([=](double x) { return f_pdf(x, d1, d2); }, 0, f);
  return 2 * std::min(lower, 1 - lower);
}

// ---------------------------------------------------------------------------
// Files.

class TempDir {
 public:
  TempDir() {
    GError *e = nullptr;
    gchar *d = g_dir_make_tmp("usvpose-score-XXXXXX", &e);
    if (!d) throw std::runtime_error(e->message);
    path_ = d;
    g_free(d);
  }
  ~TempDir() {
    GDir *d = g_dir_open(path_.c_str(), 0, nullptr);
    if (d) {
      while (const gchar *n = g_dir_read_name(d)) g_remove((path_ + "/" + n).c_str());
      g_dir_close(d);
    }
    g_rmdir(path_.c_str());
  }
  std::string write(const std::string &name, const std::string &text) const {
    const std::string p = path_ + "/" + name;
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }
  std::string file(const std::string &name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

struct RunResult {
  bool exited = false;  // normally, not by a signal
  int status = -1;
  std::string out, err;
};

// Runs the real binary.
RunResult run_score(std::vector<std::string> args) {
  const char *exe = std::getenv("USVPOSE_SCORE");
  RunResult r;
  if (!exe) {
    ADD_FAILURE() << "USVPOSE_SCORE is not set (run through meson test)";
    return r;
  }
  std::vector<char *> argv{const_cast<char *>(exe)};
  for (auto &a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  gchar *out = nullptr, *err = nullptr;
  gint wait = 0;
  GError *e = nullptr;
  if (!g_spawn_sync(nullptr, argv.data(), nullptr, G_SPAWN_DEFAULT, nullptr, nullptr, &out, &err,
                    &wait, &e)) {
    ADD_FAILURE() << "cannot run " << exe << ": " << e->message;
    g_clear_error(&e);
    return r;
  }
  r.out = out ? out : "";
  r.err = err ? err : "";
  g_free(out);
  g_free(err);
  r.exited = WIFEXITED(wait);
  r.status = r.exited ? WEXITSTATUS(wait) : -1;
  return r;
}

// The hand-made case. Ten truth frames:
//
//  frame visible  truth (x, y, theta, heading)  log                         scores
//  0     1        100,100  1.5  -               tracking 103,104 th -1.5    ex 5, eth pi-3
//  1     1        100,100  0.0  3.0             tracking 100,100 th 0.3 h -3  ex 0, eth 0.3, eh 2pi-6
//  2     1        100,100  0.0  -               lost                        lost
//  3     0                                      tracking 50,50              false
//  4     0                                      searching
//  5     1        200,150  1.0  -               lost                        lost (appearance: +2)
//  6     1        200,150  1.0  -               lost                        lost
//  7     1        200,150  1.0  -               tracking 212,159 th 0.8     ex 15, eth 0.2, off target
//  8     0                                      (no line)                   missing
//  9     1        300,300  0.0  -               searching                   lost (appearance: never)
//  log frame 10 (searching) has no truth frame: extra.
const char *const kTruth =
    "frame,visible,x,y,theta,heading,bx,by,bw,bh,area\n"
    "0,1,100,100,1.5,,90,95,20,10,150\n"
    "1,1,100,100,0.0,3.0,90,95,20,10,150\n"
    "2,1,100,100,0.0,,90,95,20,10,150\n"
    "3,0,,,,,,,,,\n"
    "4,0,,,,,,,,,\n"
    "5,1,200,150,1.0,,190,145,20,10,150\n"
    "6,1,200,150,1.0,,190,145,20,10,150\n"
    "7,1,200,150,1.0,,190,145,20,10,150\n"
    "8,0,,,,,,,,,\n"
    "9,1,300,300,0.0,,290,295,20,10,150\n";

std::string pose(int frame, const char *state, const char *x = "null", const char *y = "null",
                 const char *theta = "null", const char *heading = "null") {
  std::ostringstream o;
  o << "{\"frame\":" << frame << ",\"pts\":" << int64_t(frame) * 33333333 << ",\"state\":\""
    << state << "\",\"x\":" << x << ",\"y\":" << y << ",\"theta\":" << theta
    << ",\"heading\":" << heading << ",\"confidence\":0.5,\"width\":"
    << (std::string(state) == "tracking" ? "20" : "null")
    << ",\"height\":" << (std::string(state) == "tracking" ? "8" : "null") << "}\n";
  return o.str();
}

std::string log_a() {
  return pose(0, "tracking", "103", "104", "-1.5") +
         pose(1, "tracking", "100.0", "100.0", "0.3", "-3.0") + pose(2, "lost") +
         pose(3, "tracking", "50", "50", "0.0") + pose(4, "searching") + pose(5, "lost") +
         pose(6, "lost") + pose(7, "tracking", "212", "159", "0.8") + pose(9, "searching") +
         pose(10, "searching");
}

Metrics score_text(const std::string &truth, const std::string &log,
                   std::optional<double> seconds = std::nullopt) {
  std::istringstream t(truth), l(log);
  return score(parse_truth(t, "gt.csv"), parse_log(l, "log.jsonl"), seconds);
}

double sample_sd3(double a, double b, double c) {
  const double m = (a + b + c) / 3;
  return std::sqrt(((a - m) * (a - m) + (b - m) * (b - m) + (c - m) * (c - m)) / 2);
}

}  // namespace

// ---------------------------------------------------------------------------

TEST(Errors, AxisFoldByPi) {
  EXPECT_NEAR(axis_error(1.5, -1.5), M_PI - 3.0, 1e-12);  // 0.14159...
  EXPECT_NEAR(axis_error(-1.5, 1.5), M_PI - 3.0, 1e-12);
  EXPECT_NEAR(axis_error(-1.4, 1.4), M_PI - 2.8, 1e-12);
  EXPECT_NEAR(axis_error(0.1, 0.3), 0.2, 1e-12);
  EXPECT_NEAR(axis_error(0.0, M_PI / 2), M_PI / 2, 1e-12);  // the largest
  EXPECT_NEAR(axis_error(M_PI / 2, -M_PI / 2), 0.0, 1e-12); // the same axis
  EXPECT_NEAR(axis_error(0.2, 0.2 + M_PI), 0.0, 1e-12);
  EXPECT_NEAR(axis_error(0.2, 0.2 + 3 * M_PI + 0.1), 0.1, 1e-12);
  for (double g = -3; g <= 3; g += 0.37)
    for (double o = -3; o <= 3; o += 0.41) {
      const double e = axis_error(g, o);
      EXPECT_GE(e, 0.0);
      EXPECT_LE(e, M_PI / 2 + 1e-12);
      EXPECT_NEAR(e, axis_error(o, g), 1e-12);
    }
}

TEST(Errors, HeadingFoldByTwoPi) {
  EXPECT_NEAR(heading_error(3.0, -3.0), 2 * M_PI - 6.0, 1e-12);  // 0.2832
  EXPECT_NEAR(heading_error(0.0, M_PI), M_PI, 1e-12);            // opposite
  EXPECT_NEAR(heading_error(1.5, -1.5), 3.0, 1e-12);             // not folded by pi
  EXPECT_NEAR(heading_error(0.5, 0.5 + 2 * M_PI), 0.0, 1e-12);
  EXPECT_NEAR(heading_error(-M_PI + 0.1, M_PI - 0.1), 0.2, 1e-12);
}

TEST(Summary, MeanMedianSampleSd) {
  Summary s = summarize({10, 1, 3, 2, 4});
  EXPECT_EQ(s.n, 5u);
  EXPECT_DOUBLE_EQ(s.mean, 4.0);
  EXPECT_DOUBLE_EQ(s.median, 3.0);
  // sum of squares about the mean 36 + 9 + 1 + 4 + 0 = 50; / (n - 1) = 12.5
  EXPECT_NEAR(s.sd, std::sqrt(12.5), 1e-12);
  s = summarize({4, 1, 3, 2});
  EXPECT_DOUBLE_EQ(s.median, 2.5);
  s = summarize({7});
  EXPECT_DOUBLE_EQ(s.mean, 7);
  EXPECT_TRUE(std::isnan(s.sd));
  s = summarize({});
  EXPECT_EQ(s.n, 0u);
  EXPECT_TRUE(std::isnan(s.mean));
}

TEST(Score, HandMadeCase) {
  const Metrics m = score_text(kTruth, log_a(), 2.0);
  EXPECT_EQ(m.truth_frames, 10u);
  EXPECT_EQ(m.visible_frames, 7u);
  EXPECT_EQ(m.log_frames, 10u);
  EXPECT_EQ(m.log_tracking, 4u);
  EXPECT_EQ(m.tracking_frames, 4u);

  ASSERT_EQ(m.ex.size(), 3u);
  EXPECT_NEAR(m.ex[0], 5.0, 1e-12);
  EXPECT_NEAR(m.ex[1], 0.0, 1e-12);
  EXPECT_NEAR(m.ex[2], 15.0, 1e-12);
  EXPECT_NEAR(m.ex_s.mean, 20.0 / 3, 1e-12);
  EXPECT_NEAR(m.ex_s.median, 5.0, 1e-12);
  // (5 - 20/3)^2 + (20/3)^2 + (15 - 20/3)^2 = 350/3; / 2 = 175/3
  EXPECT_NEAR(m.ex_s.sd, std::sqrt(175.0 / 3), 1e-12);

  ASSERT_EQ(m.etheta.size(), 3u);
  EXPECT_NEAR(m.etheta[0], M_PI - 3.0, 1e-12);  // 1.5 vs -1.5: the fold by pi
  EXPECT_NEAR(m.etheta[1], 0.3, 1e-12);
  EXPECT_NEAR(m.etheta[2], 0.2, 1e-12);
  EXPECT_NEAR(m.etheta_s.mean, (M_PI - 3.0 + 0.5) / 3, 1e-12);
  EXPECT_NEAR(m.etheta_s.median, 0.2, 1e-12);
  EXPECT_NEAR(m.etheta_s.sd, sample_sd3(M_PI - 3.0, 0.3, 0.2), 1e-12);

  ASSERT_EQ(m.eheading.size(), 1u);
  EXPECT_NEAR(m.eheading[0], 2 * M_PI - 6.0, 1e-12);
  EXPECT_NEAR(m.heading_s.median, 2 * M_PI - 6.0, 1e-12);

  EXPECT_EQ(m.lost_frames, 4u);   // 2, 5, 6, 9
  EXPECT_EQ(m.false_frames, 1u);  // 3
  EXPECT_EQ(m.off_target_frames, 1u);  // 7
  EXPECT_EQ(m.missing_frames, 1u);     // 8
  EXPECT_EQ(m.extra_frames, 1u);       // 10
  ASSERT_EQ(m.reacquire.size(), 3u);   // appearances at 0, 5, 9
  EXPECT_EQ(m.reacquire[0], std::optional<int64_t>(0));
  EXPECT_EQ(m.reacquire[1], std::optional<int64_t>(2));
  EXPECT_FALSE(m.reacquire[2].has_value());

  EXPECT_NEAR(m.update_rate_hz, 2.0, 1e-12);   // 4 poses in 2 s
  EXPECT_NEAR(m.process_rate_hz, 5.0, 1e-12);  // 10 frames in 2 s
  const Metrics no_time = score_text(kTruth, log_a());
  EXPECT_TRUE(std::isnan(no_time.update_rate_hz));
}

TEST(Score, TruthWithoutOptionalColumnsAndReordered) {
  // Columns in another order, no theta: e_theta has no frame; rows unsorted.
  const std::string truth = "x,y,visible,frame\n10,10,1,1\n0,0,0,0\n";
  const std::string log = pose(1, "tracking", "13", "14", "0.1") + pose(0, "tracking", "1", "1");
  const Metrics m = score_text(truth, log);
  ASSERT_EQ(m.ex.size(), 1u);
  EXPECT_NEAR(m.ex[0], 5.0, 1e-12);
  EXPECT_TRUE(m.etheta.empty());
  EXPECT_TRUE(std::isnan(m.etheta_s.mean));
  EXPECT_EQ(m.false_frames, 1u);
  ASSERT_EQ(m.reacquire.size(), 1u);
  EXPECT_EQ(m.reacquire[0], std::optional<int64_t>(0));
}

// ---------------------------------------------------------------------------
// Heading coverage and flips; the ground plane.

namespace {

// A truth with usvpose-scene's ground and camera columns. Five frames:
//
//  frame vis heading  ground (x, y)  g.heading g.theta speed range
//  0     1   0.0      10, 0          0.0       0.0     2.0   20
//  1     1   1.0      10, 5          -1.5      -1.5    2.0   25
//  2     1   0.0      0, 0           0.0       0.0     0.2   10   (not moving)
//  3     0   -        7, 7           0.0       0.0     2.0   30   (not visible)
//  4     1   -3.0     4, 3           -3.0      0.2     3.0   50
const char *const kGroundTruth =
    "frame,visible,x,y,theta,heading,bx,by,bw,bh,area,ground_x,ground_y,ground_heading,"
    "ground_theta,speed,range,camera_pitch,camera_roll,camera_hfov,camera_altitude,camera_yaw\n"
    "0,1,100,100,0.0,0.0,90,95,20,10,150,10,0,0.0,0.0,2.0,20,60,0,78,10,0\n"
    "1,1,100,100,1.0,1.0,90,95,20,10,150,10,5,-1.5,-1.5,2.0,25,60,0,78,10,0\n"
    "2,1,100,100,0.0,0.0,90,95,20,10,150,0,0,0.0,0.0,0.2,10,60,0,78,10,0\n"
    "3,0,,,,,,,,,,7,7,0.0,0.0,2.0,30,60,0,78,10,0\n"
    "4,1,100,100,-3.0,-3.0,90,95,20,10,150,4,3,-3.0,0.2,3.0,50,60,0,78,10,0\n";

std::string num(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

// A tracking line at (100, 100) with the given heading and ground fields
// (JSON text: a number or null).
std::string pose_g(int frame, const std::string &heading, const std::string &gx,
                   const std::string &gy, const std::string &gtheta, const std::string &gheading,
                   const std::string &gspeed) {
  return "{\"frame\":" + std::to_string(frame) +
         ",\"state\":\"tracking\",\"x\":100,\"y\":100,\"theta\":0.0,\"heading\":" + heading +
         ",\"confidence\":0.9,\"vx\":null,\"vy\":null,\"ground_x\":" + gx + ",\"ground_y\":" + gy +
         ",\"ground_theta\":" + gtheta + ",\"ground_heading\":" + gheading +
         ",\"ground_speed\":" + gspeed +
         ",\"latitude\":null,\"longitude\":null,\"target_bearing\":null,\"target_range\":null,"
         "\"target_range_px\":null}\n";
}

//  frame  heading (error)     ground (error, % of range)  g.theta (error)    g.heading (error)    speed (error)
//  0      0.1 (0.1)           13, 4 (5 m, 25 %)           0.3 (0.3)          0.3 (0.3)            2.5 (0.5)
//  1      null (moving)       null                        1.5 (pi - 3)       1.7 (2 pi - 3.2)     null
//  2      3.0 (3.0: a flip)   0, 1 (1 m, 10 %)            null               null                 0.0 (0.2)
//  3      (not visible: not scored)
//  4      2.9 (2 pi - 5.9)    4, 3 (0 m, 0 %)             0.2 + pi (0)       3.0 (2 pi - 6)       null
std::string log_g() {
  return pose_g(0, "0.1", "13", "4", "0.3", "0.3", "2.5") +
         pose_g(1, "null", "null", "null", "1.5", "1.7", "null") +
         pose_g(2, "3.0", "0", "1", "null", "null", "0.0") +
         pose_g(3, "1.0", "7", "7", "0.0", "0.0", "2.0") +
         pose_g(4, "2.9", "4", "3", num(0.2 + M_PI), "3.0", "null");
}

// The same frames, as an element before the heading and the water: heading
// null, no ground fields at all.
std::string log_old() {
  std::string s;
  for (int f = 0; f < 5; ++f) s += pose(f, "tracking", "100", "100", "0.0");
  return s;
}

double json_double(JsonObject *o, const char *key) {
  return json_object_get_double_member(o, key);
}

}  // namespace

TEST(Ground, HandMadeCase) {
  const Metrics m = score_text(kGroundTruth, log_g());
  EXPECT_TRUE(m.truth_has_ground);
  EXPECT_TRUE(m.reports_ground);
  EXPECT_TRUE(m.reports_heading);
  EXPECT_EQ(m.ex.size(), 4u);  // 0, 1, 2, 4
  EXPECT_EQ(m.false_frames, 1u);

  // The image heading: errors at 0, 2 and 4.
  ASSERT_EQ(m.eheading.size(), 3u);
  EXPECT_NEAR(m.eheading[0], 0.1, 1e-12);
  EXPECT_NEAR(m.eheading[1], 3.0, 1e-12);
  EXPECT_NEAR(m.eheading[2], 2 * M_PI - 5.9, 1e-12);
  EXPECT_NEAR(m.heading_s.mean, (0.1 + 3.0 + 2 * M_PI - 5.9) / 3, 1e-12);
  EXPECT_NEAR(m.heading_s.median, 2 * M_PI - 5.9, 1e-12);
  // Moving, visible and tracked: 0, 1, 4 (2 is slow, 3 not visible); with a
  // heading: 0 and 4.
  EXPECT_EQ(m.moving_frames, 3u);
  EXPECT_EQ(m.moving_with_heading, 2u);
  EXPECT_NEAR(m.heading_coverage, 2.0 / 3, 1e-12);
  EXPECT_EQ(m.heading_flips, 1u);  // frame 2
  EXPECT_NEAR(m.heading_flip_pct, 100.0 / 3, 1e-12);

  // Ground position: 5, 1, 0 m; 25, 10, 0 % of the range.
  ASSERT_EQ(m.eground.size(), 3u);
  EXPECT_NEAR(m.eground[0], 5, 1e-12);
  EXPECT_NEAR(m.ground_s.mean, 2, 1e-12);
  EXPECT_NEAR(m.ground_s.median, 1, 1e-12);
  ASSERT_EQ(m.eground_pct.size(), 3u);
  EXPECT_NEAR(m.ground_pct_s.mean, 35.0 / 3, 1e-12);
  EXPECT_NEAR(m.ground_pct_s.median, 10, 1e-12);
  // Axis on the water, folded by pi: 0.3, 1.5 vs -1.5 = pi - 3, 0.2 + pi vs 0.2 = 0.
  ASSERT_EQ(m.eground_theta.size(), 3u);
  EXPECT_NEAR(m.eground_theta[1], M_PI - 3, 1e-12);
  EXPECT_NEAR(m.eground_theta[2], 0, 1e-12);
  EXPECT_NEAR(m.ground_theta_s.mean, (0.3 + M_PI - 3) / 3, 1e-12);
  EXPECT_NEAR(m.ground_theta_s.median, M_PI - 3, 1e-12);
  // Heading on the water, folded by 2 pi: 0.3, 2 pi - 3.2, 2 pi - 6.
  ASSERT_EQ(m.eground_heading.size(), 3u);
  EXPECT_NEAR(m.eground_heading[1], 2 * M_PI - 3.2, 1e-12);
  EXPECT_NEAR(m.eground_heading[2], 2 * M_PI - 6, 1e-12);
  EXPECT_NEAR(m.ground_heading_s.mean, (0.3 + 4 * M_PI - 9.2) / 3, 1e-12);
  EXPECT_NEAR(m.ground_heading_s.median, 0.3, 1e-12);
  // Speed: 0.5 and 0.2 m/s off.
  ASSERT_EQ(m.espeed.size(), 2u);
  EXPECT_NEAR(m.speed_s.mean, 0.35, 1e-12);

  // Per frame.
  EXPECT_EQ(m.frames[2].moving, std::optional<bool>(false));
  EXPECT_EQ(m.frames[1].moving, std::optional<bool>(true));
  EXPECT_FALSE(m.frames[1].eground.has_value());
  EXPECT_FALSE(m.frames[3].eground.has_value());  // not visible: not scored
}

TEST(Ground, OldLogsAndOldTruthsAreNotReported) {
  // An old log against the new truth: nothing new is reported, nothing is 0.
  Metrics m = score_text(kGroundTruth, log_old());
  EXPECT_FALSE(m.reports_heading);
  EXPECT_FALSE(m.reports_ground);
  EXPECT_EQ(m.moving_frames, 3u);
  EXPECT_TRUE(std::isnan(m.heading_coverage));  // not 0: the log has no heading
  EXPECT_TRUE(std::isnan(m.heading_flip_pct));
  EXPECT_TRUE(m.eground.empty());
  EXPECT_TRUE(std::isnan(m.ground_s.mean));
  EXPECT_TRUE(std::isnan(m.ground_theta_s.mean));
  EXPECT_TRUE(std::isnan(m.speed_s.mean));

  // Every ground field null: the same.
  std::string nulls;
  for (int f = 0; f < 5; ++f) nulls += pose_g(f, "null", "null", "null", "null", "null", "null");
  m = score_text(kGroundTruth, nulls);
  EXPECT_FALSE(m.reports_heading);
  EXPECT_FALSE(m.reports_ground);
  EXPECT_TRUE(m.eground.empty());
  EXPECT_TRUE(std::isnan(m.heading_coverage));

  // A new log against an old truth (no ground columns, no speed): the
  // image heading is scored (and its flips), the water and the coverage not.
  std::string old_truth;
  {
    std::istringstream in(kGroundTruth);
    for (std::string line; std::getline(in, line);) {
      size_t cut = 0;
      for (int i = 0; i < 11; ++i) cut = line.find(',', cut) + 1;
      old_truth += line.substr(0, cut - 1) + "\n";
    }
  }
  EXPECT_EQ(old_truth.substr(0, old_truth.find('\n')), "frame,visible,x,y,theta,heading,bx,by,bw,bh,area");
  m = score_text(old_truth, log_g());
  EXPECT_FALSE(m.truth_has_ground);
  EXPECT_TRUE(m.reports_ground);
  EXPECT_EQ(m.eheading.size(), 3u);
  EXPECT_EQ(m.heading_flips, 1u);
  EXPECT_EQ(m.moving_frames, 0u);
  EXPECT_TRUE(std::isnan(m.heading_coverage));
  EXPECT_TRUE(m.eground.empty() && m.eground_theta.empty() && m.eground_heading.empty() &&
              m.espeed.empty());
  EXPECT_FALSE(m.frames[0].moving.has_value());

  // The old metrics are the same whichever truth: the same markdown for an
  // old log, without any of the new rows.
  const auto table = [](const std::string &truth, const std::string &log) {
    Scored s;
    s.label = "A";
    s.m = score_text(truth, log);
    return markdown({s}, nullptr);
  };
  const std::string a = table(kGroundTruth, log_old()), b = table(old_truth, log_old());
  EXPECT_EQ(a, b);
  EXPECT_EQ(a.find("ground"), std::string::npos) << a;
  EXPECT_EQ(a.find("coverage"), std::string::npos) << a;
  // A new log's table has them; against the old truth they say why they are empty.
  const std::string c = table(kGroundTruth, log_g()), d = table(old_truth, log_g());
  EXPECT_NE(c.find("| ground position error mean (m) | 2.000 |"), std::string::npos) << c;
  EXPECT_NE(c.find("| heading coverage while moving > 0.5 m/s (%) | 66.7 (2 / 3) |"),
            std::string::npos) << c;
  EXPECT_NE(c.find("| heading flips, error > π/2 (% of frames with a heading) | 33.3 (1) |"),
            std::string::npos) << c;
  EXPECT_NE(d.find("| ground position error mean (m) | — (no ground truth) |"), std::string::npos)
      << d;
  // The new rows come after the old ones (before the frame counts and times).
  EXPECT_LT(c.find("| confidence AUROC"), c.find("| heading error mean"));
  EXPECT_LT(c.find("| ground speed error mean (m/s)"), c.find("| truth frames missing"));
}

TEST(Ground, BadFieldsAreErrors) {
  std::istringstream in("{\"frame\":0,\"state\":\"tracking\",\"x\":1,\"y\":1,\"ground_x\":\"far\"}\n");
  try {
    parse_log(in, "log.jsonl");
    ADD_FAILURE() << "no error";
  } catch (const InputError &e) {
    EXPECT_NE(std::string(e.what()).find("\"ground_x\": expected a number or null"),
              std::string::npos) << e.what();
  }
  std::istringstream t("frame,visible,x,y,ground_x,ground_y\n0,1,1,1,abc,2\n");
  try {
    parse_truth(t, "gt.csv");
    ADD_FAILURE() << "no error";
  } catch (const InputError &e) {
    EXPECT_NE(std::string(e.what()).find("gt.csv:2: ground_x: not a number"), std::string::npos)
        << e.what();
  }
}

TEST(Ground, JsonAndFramesOut) {
  TempDir d;
  const std::string gt = d.write("gt.csv", kGroundTruth), log = d.write("g.jsonl", log_g());
  const std::string old = d.write("old.jsonl", log_old()), csv = d.file("frames.csv");
  RunResult r = run_score({"--truth", gt, "--poses", log, "--json", "--frames-out", csv});
  ASSERT_EQ(r.status, 0) << r.err;
  JsonParser *p = json_parser_new();
  ASSERT_TRUE(json_parser_load_from_data(p, r.out.c_str(), -1, nullptr)) << r.out;
  JsonObject *o = json_node_get_object(json_parser_get_root(p));
  EXPECT_TRUE(json_object_get_boolean_member(o, "reports_ground"));
  EXPECT_EQ(json_object_get_int_member(o, "moving_frames"), 3);
  EXPECT_NEAR(json_double(o, "heading_coverage"), 2.0 / 3, 1e-9);
  EXPECT_NEAR(json_double(o, "heading_flip_pct"), 100.0 / 3, 1e-9);
  EXPECT_NEAR(json_double(o, "heading_median"), 2 * M_PI - 5.9, 1e-9);
  EXPECT_EQ(json_object_get_int_member(o, "ground_frames"), 3);
  EXPECT_NEAR(json_double(o, "ground_mean"), 2, 1e-9);
  EXPECT_NEAR(json_double(o, "ground_median"), 1, 1e-9);
  EXPECT_NEAR(json_double(o, "ground_pct_mean"), 35.0 / 3, 1e-9);
  EXPECT_NEAR(json_double(o, "ground_theta_mean"), (0.3 + M_PI - 3) / 3, 1e-9);
  EXPECT_NEAR(json_double(o, "ground_heading_median"), 0.3, 1e-9);
  EXPECT_NEAR(json_double(o, "speed_mean"), 0.35, 1e-9);
  g_object_unref(p);

  std::ifstream f(csv);
  std::vector<std::string> lines;
  for (std::string l; std::getline(f, l);) lines.push_back(l);
  ASSERT_EQ(lines.size(), 6u);
  EXPECT_EQ(lines[1], "A,0,1,1,1,0.000000,0.000000,0.100000,1,0.900000,1,5.000000,25.000000,"
                      "0.300000,0.300000,0.500000,,");
  EXPECT_EQ(lines[3], "A,2,1,1,1,0.000000,0.000000,3.000000,1,0.900000,0,1.000000,10.000000,,,"
                      "0.200000,,");
  EXPECT_EQ(lines[4], "A,3,0,1,1,,,,0,0.900000,1,,,,,,,");  // not visible: nothing scored

  // The old log: null, not 0.
  r = run_score({"--truth", gt, "--poses", old, "--json"});
  ASSERT_EQ(r.status, 0) << r.err;
  p = json_parser_new();
  ASSERT_TRUE(json_parser_load_from_data(p, r.out.c_str(), -1, nullptr)) << r.out;
  o = json_node_get_object(json_parser_get_root(p));
  EXPECT_FALSE(json_object_get_boolean_member(o, "reports_ground"));
  EXPECT_FALSE(json_object_get_boolean_member(o, "reports_heading"));
  for (const char *k : {"heading_coverage", "heading_flip_pct", "ground_mean", "ground_pct_mean",
                        "ground_theta_mean", "ground_heading_median", "speed_mean"})
    EXPECT_TRUE(json_object_get_null_member(o, k)) << k;
  EXPECT_EQ(json_object_get_int_member(o, "ground_frames"), 0);
  g_object_unref(p);
}

// ---------------------------------------------------------------------------
// Latitude and longitude.

namespace {

// kGroundTruth with usvpose-scene's full header: the camera's and the hull's
// world x, y at the end (the camera at the world origin throughout).
//
//  frame  world (x, y)   range
//  0      100, 50        20
//  1      -30, 200       25
//  2      0, 0           10
//  3      7, 7           30   (not visible)
//  4      500, -400      50
const char *const kWorldTruth =
    "frame,visible,x,y,theta,heading,bx,by,bw,bh,area,ground_x,ground_y,ground_heading,"
    "ground_theta,speed,range,camera_pitch,camera_roll,camera_hfov,camera_altitude,camera_yaw,"
    "camera_x,camera_y,world_x,world_y\n"
    "0,1,100,100,0.0,0.0,90,95,20,10,150,10,0,0.0,0.0,2.0,20,60,0,78,10,0,0,0,100,50\n"
    "1,1,100,100,1.0,1.0,90,95,20,10,150,10,5,-1.5,-1.5,2.0,25,60,0,78,10,0,0,0,-30,200\n"
    "2,1,100,100,0.0,0.0,90,95,20,10,150,0,0,0.0,0.0,0.2,10,60,0,78,10,0,0,0,0,0\n"
    "3,0,,,,,,,,,,7,7,0.0,0.0,2.0,30,60,0,78,10,0,0,0,7,7\n"
    "4,1,100,100,-3.0,-3.0,90,95,20,10,150,4,3,-3.0,0.2,3.0,50,60,0,78,10,0,0,0,500,-400\n";

std::string with_geo(std::string line, const std::string &lat, const std::string &lon) {
  const std::string from = "\"latitude\":null,\"longitude\":null";
  const size_t at = line.find(from);
  EXPECT_NE(at, std::string::npos);
  return line.replace(at, from.size(), "\"latitude\":" + lat + ",\"longitude\":" + lon);
}

// The latitudes and longitudes (%.8f, as the element writes them) of these
// world points, worked out on their own (45 + x / M, 14 - y / (N cos 45)):
//  frame  reported at (x, y)        error                 % of range
//  0      103, 54                   5 m (3 north, 4 west)  25
//  1      latitude only             not scored
//  2      0, -1                     1 m (east)             10
//  3      7, 7 (not visible)        not scored
//  4      500, -400                 0 m (the rounding)     0
std::string log_geo() {
  return with_geo(pose_g(0, "0.1", "13", "4", "0.3", "0.3", "2.5"), "45.00092683", "13.99931513") +
         with_geo(pose_g(1, "null", "null", "null", "1.5", "1.7", "null"), "44.99973005", "null") +
         with_geo(pose_g(2, "3.0", "0", "1", "null", "null", "0.0"), "45.00000000", "14.00001268") +
         with_geo(pose_g(3, "1.0", "7", "7", "0.0", "0.0", "2.0"), "45.00006299", "13.99991122") +
         with_geo(pose_g(4, "2.9", "4", "3", num(0.2 + M_PI), "3.0", "null"), "45.00449916",
                  "14.00507313");
}

}  // namespace

TEST(Geo, TheBenchmarksGeodesy) {
  double lat, lon, x, y;
  world_to_geodetic(0, 0, &lat, &lon);
  EXPECT_EQ(lat, 45.0);
  EXPECT_EQ(lon, 14.0);
  // 1 km north and 1 km west (world +x, +y).
  world_to_geodetic(1000, 1000, &lat, &lon);
  EXPECT_NEAR(lat, 45.0089983263, 1e-10);
  EXPECT_NEAR(lon, 13.9873171828, 1e-10);
  geodetic_to_world(lat, lon, &x, &y);
  EXPECT_NEAR(x, 1000, 1e-6);
  EXPECT_NEAR(y, 1000, 1e-6);
  // East is -y.
  geodetic_to_world(45.0, 14.00001268, &x, &y);
  EXPECT_NEAR(x, 0, 1e-9);
  EXPECT_NEAR(y, -1, 1e-3);
}

TEST(Geo, HandMadeCase) {
  const Metrics m = score_text(kWorldTruth, log_geo());
  EXPECT_TRUE(m.truth_has_world);
  EXPECT_TRUE(m.reports_geo);
  // The ground figures are as without the world columns.
  EXPECT_NEAR(m.ground_s.mean, 2, 1e-12);
  ASSERT_EQ(m.egeo.size(), 3u);  // 0, 2, 4
  EXPECT_NEAR(m.egeo[0], 5, 2e-3);
  EXPECT_NEAR(m.egeo[1], 1, 2e-3);
  EXPECT_NEAR(m.egeo[2], 0, 2e-3);
  EXPECT_NEAR(m.geo_s.mean, 2, 2e-3);
  EXPECT_NEAR(m.geo_s.median, 1, 2e-3);
  ASSERT_EQ(m.egeo_pct.size(), 3u);
  EXPECT_NEAR(m.geo_pct_s.mean, 35.0 / 3, 1e-2);
  EXPECT_NEAR(m.geo_pct_s.median, 10, 2e-2);
  EXPECT_FALSE(m.frames[1].egeo.has_value());  // no longitude
  EXPECT_FALSE(m.frames[3].egeo.has_value());  // not visible
  ASSERT_TRUE(m.frames[0].egeo_pct.has_value());
  EXPECT_NEAR(*m.frames[0].egeo_pct, 25, 1e-2);

  // A lat/lon with the wrong sense of east (y instead of -y) is far off:
  // frame 0 reported at world (103, -54) is 104 m from (100, 50).
  const Metrics w = score_text(
      kWorldTruth,
      with_geo(pose_g(0, "0.1", "13", "4", "0.3", "0.3", "2.5"), "45.00092683", "14.00068487"));
  ASSERT_EQ(w.egeo.size(), 1u);
  EXPECT_NEAR(w.egeo[0], std::hypot(3.0, 104.0), 2e-3);
}

TEST(Geo, NotReportedIsNotZero) {
  // An old truth (kGroundTruth: no world columns) with a log that reports them.
  Metrics m = score_text(kGroundTruth, log_geo());
  EXPECT_TRUE(m.reports_geo);
  EXPECT_FALSE(m.truth_has_world);
  EXPECT_TRUE(m.egeo.empty());
  EXPECT_TRUE(std::isnan(m.geo_s.mean));
  EXPECT_TRUE(std::isnan(m.geo_pct_s.median));
  // A log whose latitudes and longitudes are all null against the full truth.
  m = score_text(kWorldTruth, log_g());
  EXPECT_FALSE(m.reports_geo);
  EXPECT_TRUE(m.truth_has_world);
  EXPECT_TRUE(m.egeo.empty());
  EXPECT_TRUE(std::isnan(m.geo_s.mean));
  // Not tracking: the fields are dropped, as for the ground ones.
  m = score_text(kWorldTruth,
                 "{\"frame\":0,\"state\":\"lost\",\"x\":null,\"y\":null,\"latitude\":45.0,"
                 "\"longitude\":14.0}\n");
  EXPECT_FALSE(m.reports_geo);

  // The table: no geodetic rows without a log reporting them; with one, the
  // values, or why there are none.
  const auto table = [](const std::string &truth, const std::string &log) {
    Scored s;
    s.label = "A";
    s.m = score_text(truth, log);
    return markdown({s}, nullptr);
  };
  const std::string a = table(kWorldTruth, log_g());
  EXPECT_EQ(a.find("geodetic"), std::string::npos) << a;
  EXPECT_EQ(a, table(kGroundTruth, log_g()));  // the world columns change nothing else
  const std::string b = table(kWorldTruth, log_geo());
  EXPECT_NE(b.find("| geodetic position frames | 3 |"), std::string::npos) << b;
  EXPECT_NE(b.find("| geodetic position error mean (m) | 2.000 |"), std::string::npos) << b;
  EXPECT_NE(b.find("| geodetic position error median (m) | 1.000 |"), std::string::npos) << b;
  EXPECT_NE(b.find("| geodetic position error mean (% of range) | 11.67 |"), std::string::npos)
      << b;
  EXPECT_NE(b.find("| geodetic position error median (% of range) | 10.00 |"), std::string::npos)
      << b;
  EXPECT_LT(b.find("| ground speed error mean (m/s)"), b.find("| geodetic position frames"));
  const std::string c = table(kGroundTruth, log_geo());
  EXPECT_NE(c.find("| geodetic position error mean (m) | — (no world truth) |"),
            std::string::npos) << c;
}

TEST(Geo, JsonAndFramesOut) {
  TempDir d;
  const std::string gt = d.write("gt.csv", kWorldTruth), log = d.write("geo.jsonl", log_geo());
  const std::string old_gt = d.write("old.csv", kGroundTruth), csv = d.file("frames.csv");
  RunResult r = run_score({"--truth", gt, "--poses", log, "--json", "--frames-out", csv});
  ASSERT_EQ(r.status, 0) << r.err;
  JsonParser *p = json_parser_new();
  ASSERT_TRUE(json_parser_load_from_data(p, r.out.c_str(), -1, nullptr)) << r.out;
  JsonObject *o = json_node_get_object(json_parser_get_root(p));
  EXPECT_TRUE(json_object_get_boolean_member(o, "reports_geo"));
  EXPECT_EQ(json_object_get_int_member(o, "geo_frames"), 3);
  EXPECT_NEAR(json_double(o, "geo_mean"), 2, 2e-3);
  EXPECT_NEAR(json_double(o, "geo_median"), 1, 2e-3);
  EXPECT_NEAR(json_double(o, "geo_pct_mean"), 35.0 / 3, 1e-2);
  EXPECT_NEAR(json_double(o, "geo_pct_median"), 10, 2e-2);
  g_object_unref(p);

  std::ifstream f(csv);
  std::vector<std::string> lines;
  for (std::string l; std::getline(f, l);) lines.push_back(l);
  ASSERT_EQ(lines.size(), 6u);
  const std::string header = lines[0];
  EXPECT_EQ(header.substr(header.size() - 14), ",egeo,egeo_pct");
  // The last two fields of a line: egeo, egeo_pct.
  auto tail2 = [](const std::string &l) {
    const size_t b = l.rfind(','), a = l.rfind(',', b - 1);
    return std::make_pair(l.substr(a + 1, b - a - 1), l.substr(b + 1));
  };
  EXPECT_NEAR(std::stod(tail2(lines[1]).first), 5, 2e-3) << lines[1];
  EXPECT_NEAR(std::stod(tail2(lines[1]).second), 25, 1e-2) << lines[1];
  EXPECT_EQ(tail2(lines[2]), std::make_pair(std::string(), std::string())) << lines[2];  // no longitude
  EXPECT_NEAR(std::stod(tail2(lines[3]).first), 1, 2e-3) << lines[3];
  EXPECT_EQ(tail2(lines[4]), std::make_pair(std::string(), std::string())) << lines[4];  // not visible

  // Against the old truth: null, not 0.
  r = run_score({"--truth", old_gt, "--poses", log, "--json"});
  ASSERT_EQ(r.status, 0) << r.err;
  p = json_parser_new();
  ASSERT_TRUE(json_parser_load_from_data(p, r.out.c_str(), -1, nullptr)) << r.out;
  o = json_node_get_object(json_parser_get_root(p));
  EXPECT_TRUE(json_object_get_boolean_member(o, "reports_geo"));
  EXPECT_EQ(json_object_get_int_member(o, "geo_frames"), 0);
  for (const char *k : {"geo_mean", "geo_median", "geo_pct_mean", "geo_pct_median"})
    EXPECT_TRUE(json_object_get_null_member(o, k)) << k;
  g_object_unref(p);
}

// ---------------------------------------------------------------------------
// Confidence.

namespace {
// A pose line with a given confidence (JSON text: a number or null) and no
// theta.
std::string pose_c(int frame, const char *state, const char *x, const char *y,
                   const char *confidence) {
  return std::string("{\"frame\":") + std::to_string(frame) + ",\"state\":\"" + state +
         "\",\"x\":" + x + ",\"y\":" + y + ",\"theta\":null,\"confidence\":" +
         confidence + "}\n";
}
}  // namespace

TEST(Confidence, Auroc) {
  EXPECT_DOUBLE_EQ(auroc({3, 2, 1}, {0}), 1.0);
  EXPECT_DOUBLE_EQ(auroc({1}, {2, 3}), 0.0);
  EXPECT_DOUBLE_EQ(auroc({1, 1}, {1}), 0.5);  // all ties count half
  // Pairs (p, n): (0.2, 0.5) 0, (0.2, 0.1) 1, (0.8, *) 1 + 1, (0.5, 0.5) 1/2,
  // (0.5, 0.1) 1: 4.5 of 6.
  EXPECT_DOUBLE_EQ(auroc({0.2, 0.8, 0.5}, {0.5, 0.1}), 0.75);
  EXPECT_TRUE(std::isnan(auroc({}, {1})));
  EXPECT_TRUE(std::isnan(auroc({1}, {})));
}

TEST(Confidence, HandMadeCase) {
  // kTruth; tracking frames with their confidence and target:
  //   0  0.9  on (103,104 inside 90..110 x 95..105)
  //   1  0.4  on
  //   3  0.6  off (the boat is not visible)
  //   5  null on, but without a confidence: not counted
  //   7  0.4  off (212 > 210: outside the box)
  // frame 2 is lost with confidence 0: not a tracking frame.
  // conf frames 4; >= 0.5: frames 0 and 3, of which 0 is on target: 1/2.
  // AUROC, on {0.9, 0.4} vs off {0.6, 0.4}: (0.9, 0.6) 1, (0.9, 0.4) 1,
  // (0.4, 0.6) 0, (0.4, 0.4) 1/2: 2.5 / 4 = 0.625.
  const std::string log = pose_c(0, "tracking", "103", "104", "0.9") +
                          pose_c(1, "tracking", "100", "100", "0.4") +
                          pose_c(2, "lost", "null", "null", "0") +
                          pose_c(3, "tracking", "50", "50", "0.6") +
                          pose_c(5, "tracking", "200", "150", "null") +
                          pose_c(7, "tracking", "212", "159", "0.4");
  const Metrics m = score_text(kTruth, log);
  EXPECT_EQ(m.conf_frames, 4u);
  EXPECT_EQ(m.conf_ge_half_frames, 2u);
  EXPECT_EQ(m.conf_ge_half_on_target, 1u);
  EXPECT_DOUBLE_EQ(m.conf_ge_half_on_target_frac, 0.5);
  EXPECT_EQ(m.conf_on_target_frames, 2u);
  EXPECT_EQ(m.conf_off_target_frames, 2u);
  EXPECT_DOUBLE_EQ(m.conf_auroc, 0.625);
  // theta is null throughout: no e_theta, but e_x is scored (0, 1, 5, 7).
  EXPECT_TRUE(m.etheta.empty());
  EXPECT_EQ(m.ex.size(), 4u);
  EXPECT_EQ(m.off_target_frames, 1u);  // 7 (3 is a false frame, not off target)
  ASSERT_EQ(m.frames.size(), 10u);
  EXPECT_TRUE(m.frames[0].on_target);
  EXPECT_FALSE(m.frames[3].on_target);
  EXPECT_TRUE(m.frames[5].on_target);
  EXPECT_FALSE(m.frames[5].confidence.has_value());
  EXPECT_FALSE(m.frames[7].on_target);
}

TEST(Confidence, UndefinedCases) {
  // All on target: frac 1, AUROC undefined (no off-target frame).
  const std::string on = pose_c(0, "tracking", "100", "100", "0.7") +
                         pose_c(1, "tracking", "100", "100", "0.2");
  Metrics m = score_text(kTruth, on);
  EXPECT_EQ(m.conf_frames, 2u);
  EXPECT_EQ(m.conf_ge_half_frames, 1u);
  EXPECT_DOUBLE_EQ(m.conf_ge_half_on_target_frac, 1.0);
  EXPECT_TRUE(std::isnan(m.conf_auroc));
  // No confidence at all (cvtracker's logs): nothing counted, both undefined;
  // exactly 0.5 counts as >= 0.5.
  m = score_text(kTruth, pose_c(0, "tracking", "100", "100", "null"));
  EXPECT_EQ(m.conf_frames, 0u);
  EXPECT_TRUE(std::isnan(m.conf_ge_half_on_target_frac));
  EXPECT_TRUE(std::isnan(m.conf_auroc));
  m = score_text(kTruth, pose_c(3, "tracking", "1", "1", "0.5"));
  EXPECT_EQ(m.conf_ge_half_frames, 1u);
  EXPECT_DOUBLE_EQ(m.conf_ge_half_on_target_frac, 0.0);
}

// ---------------------------------------------------------------------------
// The comparison.

namespace {
// A textbook example of the F-test (chocolate chips per cookie, brand A and
// brand B; the worked answer gives s_A^2 = 5.16, s_B^2 = 11.25, F = 2.18 on
// 8 and 9 degrees of freedom).
const std::vector<double> kBrandA{32, 31, 28, 29, 31, 33, 35, 29, 28, 30};
const std::vector<double> kBrandB{23, 18, 15, 19, 22, 26, 17, 19, 21};
// A second pair with a moderate one-tailed p.
const std::vector<double> kX{1.2, 2.4, 1.9, 3.1, 2.2, 1.7};
const std::vector<double> kY{2.5, 3.9, 2.1, 4.4, 3.3, 2.9, 3.6};
}  // namespace

TEST(Compare, ReferenceValuesHoldByNumericIntegration) {
  // The hard-coded references used below, re-derived here without Boost.
  EXPECT_NEAR(f_p_two_tailed_numeric(2.182112068965517, 8, 9), 0.2664741532880976, 1e-9);
  EXPECT_NEAR(f_p_two_tailed_numeric(0.6525423728813559, 5, 6), 0.6561294687734974, 1e-9);
  EXPECT_NEAR(t_cdf_numeric(-2.875622125384058, 10.97796512768959), 0.007558508912886991, 1e-10);
  EXPECT_NEAR(t_cdf_numeric(-7.977469847831756, 13.86367795666481), 7.550667508385355e-07, 1e-12);
}

TEST(Compare, FTestTextbookExample) {
  const FTest f = f_test(kBrandB, kBrandA);
  ASSERT_TRUE(f.valid);
  EXPECT_NEAR(f.f, 11.25 / (46.4 / 9), 1e-12);  // s_A^2 = 46.4 / 9 = 5.1556
  EXPECT_NEAR(f.f, 2.18, 0.005);
  EXPECT_EQ(f.df1, 8);
  EXPECT_EQ(f.df2, 9);
  EXPECT_NEAR(f.p, 0.2664741532880976, 1e-9);
  // Swapping the samples gives 1/F with the same two-tailed p.
  const FTest g = f_test(kBrandA, kBrandB);
  EXPECT_NEAR(g.f, 1 / f.f, 1e-12);
  EXPECT_NEAR(g.p, f.p, 1e-9);

  const FTest h = f_test(kX, kY);
  ASSERT_TRUE(h.valid);
  EXPECT_NEAR(h.f, 0.6525423728813559, 1e-12);
  EXPECT_NEAR(h.p, 0.6561294687734974, 1e-9);
}

TEST(Compare, WelchLeftTailed) {
  const WelchTest w = welch_left(kX, kY);
  ASSERT_TRUE(w.valid);
  // Means 12.5/6 and 22.7/7; variances 2.10833/5 and 3.87714/6.
  EXPECT_NEAR(w.t, -2.875622125384058, 1e-9);
  EXPECT_NEAR(w.df, 10.97796512768959, 1e-9);
  EXPECT_NEAR(w.p, 0.007558508912886991, 1e-10);
  // The other way round the one-tailed (left) p is its complement.
  const WelchTest r = welch_left(kY, kX);
  EXPECT_NEAR(r.t, 2.875622125384058, 1e-9);
  EXPECT_NEAR(r.p, 1 - 0.007558508912886991, 1e-10);

  const WelchTest c = welch_left(kBrandB, kBrandA);
  ASSERT_TRUE(c.valid);
  EXPECT_NEAR(c.t, -7.977469847831756, 1e-9);
  EXPECT_NEAR(c.df, 13.86367795666481, 1e-9);
  EXPECT_NEAR(c.p, 7.550667508385355e-07, 1e-12);
}

TEST(Compare, UndefinedCases) {
  EXPECT_FALSE(f_test({1.0}, {1.0, 2.0}).valid);
  EXPECT_FALSE(welch_left({1.0}, {1.0, 2.0}).valid);
  EXPECT_FALSE(f_test({1.0, 2.0}, {3.0, 3.0}).valid);       // zero variance below
  EXPECT_FALSE(welch_left({1.0, 1.0}, {3.0, 3.0}).valid);   // zero standard error
  EXPECT_TRUE(welch_left({1.0, 1.0}, {3.0, 4.0}).valid);
}

// ---------------------------------------------------------------------------
// Malformed input, parsed in process.

TEST(Input, Errors) {
  auto truth_error = [](const std::string &text) {
    std::istringstream in(text);
    try {
      parse_truth(in, "gt.csv");
    } catch (const InputError &e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(truth_error(""), "gt.csv: empty file: expected a CSV header");
  EXPECT_NE(truth_error("frame,x,y\n0,1,1\n").find("gt.csv:1: missing column 'visible'"),
            std::string::npos);
  EXPECT_NE(truth_error("frame,visible,x,y\n").find("no frames"), std::string::npos);
  EXPECT_NE(truth_error("frame,visible,x,y\n0,1,1\n").find("gt.csv:2: expected 4 fields, found 3"),
            std::string::npos);
  EXPECT_NE(truth_error("frame,visible,x,y\n0,1,,5\n").find("gt.csv:2: x: empty"),
            std::string::npos);
  EXPECT_NE(truth_error("frame,visible,x,y\n0,2,1,5\n").find("visible: expected 0 or 1"),
            std::string::npos);
  EXPECT_NE(truth_error("frame,visible,x,y\n0,1,1e999,5\n").find("x: not a number"),
            std::string::npos);
  EXPECT_NE(truth_error("frame,visible,x,y\n0,1,1,5\n0,1,1,5\n").find("frame 0 appears twice"),
            std::string::npos);
  EXPECT_EQ(truth_error("frame,visible,x,y\r\n0,0,,\r\n"), "no error");  // CRLF, invisible

  auto log_error = [](const std::string &text) {
    std::istringstream in(text);
    try {
      parse_log(in, "log.jsonl");
    } catch (const InputError &e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(log_error(pose(0, "lost") + "{\"frame\":1,\n").find("log.jsonl:2: invalid JSON"),
            std::string::npos);
  EXPECT_NE(log_error("[1,2]\n").find("log.jsonl:1: expected a JSON object"), std::string::npos);
  EXPECT_NE(log_error("{\"state\":\"lost\"}\n").find("missing \"frame\""), std::string::npos);
  EXPECT_NE(log_error("{\"frame\":1.5,\"state\":\"lost\"}\n").find("\"frame\": expected an integer"),
            std::string::npos);
  EXPECT_NE(log_error("{\"frame\":1,\"state\":\"flying\"}\n").find("unknown state"),
            std::string::npos);
  EXPECT_NE(log_error("{\"frame\":1,\"state\":\"tracking\",\"x\":null,\"y\":2}\n")
                .find("\"x\" or \"y\" is null"),
            std::string::npos);
  EXPECT_NE(log_error("{\"frame\":1,\"state\":\"tracking\",\"x\":\"1\",\"y\":2}\n")
                .find("\"x\": expected a number or null"),
            std::string::npos);
  EXPECT_NE(log_error("").find("no poses"), std::string::npos);
  // Deep nesting would overflow json-glib's recursive parser: refused first.
  EXPECT_NE(log_error(std::string(100000, '[') + std::string(100000, ']') + "\n")
                .find("log.jsonl:1: invalid JSON: nested more than"),
            std::string::npos);
  EXPECT_NE(log_error("{\"frame\":1,\"state\":\"lost\",\"note\":\"[[[[\\\"\"}\n" +
                      std::string(10, '{'))
                .find("log.jsonl:2: invalid JSON"),
            std::string::npos);
  EXPECT_NE(log_error(pose(3, "lost") + pose(3, "lost")).find("frame 3 appears twice"),
            std::string::npos);
  EXPECT_EQ(log_error("\n" + pose(0, "idle") + "\n"), "no error");  // blank lines are fine
}

// ---------------------------------------------------------------------------
// The command line, through the real binary.

TEST(Cli, TableAndJson) {
  TempDir d;
  const std::string gt = d.write("gt.csv", kTruth), log = d.write("a.jsonl", log_a());
  RunResult r = run_score({"--truth", gt, "--poses", log, "--label", "thresholding"});
  ASSERT_TRUE(r.exited);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("| metric | thresholding |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("| e_x mean (px) | 6.67 |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("| e_θ median (rad) | 0.200 |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("| frames to re-acquire, per appearance | 0, 2, never |"),
            std::string::npos) << r.out;

  r = run_score({"--truth", gt, "--poses", log, "--json", "--seconds", "2"});
  ASSERT_TRUE(r.exited);
  ASSERT_EQ(r.status, 0) << r.err;
  JsonParser *p = json_parser_new();
  ASSERT_TRUE(json_parser_load_from_data(p, r.out.c_str(), -1, nullptr)) << r.out;
  JsonObject *o = json_node_get_object(json_parser_get_root(p));
  EXPECT_NEAR(json_object_get_double_member(o, "ex_mean"), 20.0 / 3, 1e-9);
  EXPECT_NEAR(json_object_get_double_member(o, "ex_median"), 5.0, 1e-9);
  EXPECT_NEAR(json_object_get_double_member(o, "ex_sd"), std::sqrt(175.0 / 3), 1e-9);
  EXPECT_NEAR(json_object_get_double_member(o, "etheta_mean"), (M_PI - 3.0 + 0.5) / 3, 1e-9);
  EXPECT_NEAR(json_object_get_double_member(o, "etheta_median"), 0.2, 1e-9);
  EXPECT_NEAR(json_object_get_double_member(o, "etheta_sd"), sample_sd3(M_PI - 3.0, 0.3, 0.2),
              1e-9);
  EXPECT_NEAR(json_object_get_double_member(o, "heading_median"), 2 * M_PI - 6.0, 1e-9);
  EXPECT_EQ(json_object_get_int_member(o, "frames"), 10);
  EXPECT_EQ(json_object_get_int_member(o, "lost_frames"), 4);
  EXPECT_EQ(json_object_get_int_member(o, "false_frames"), 1);
  EXPECT_NEAR(json_object_get_double_member(o, "update_rate_hz"), 2.0, 1e-9);
  JsonArray *re = json_object_get_array_member(o, "reacquire_frames");
  ASSERT_EQ(json_array_get_length(re), 3u);
  EXPECT_EQ(json_array_get_int_element(re, 0), 0);
  EXPECT_EQ(json_array_get_int_element(re, 1), 2);
  EXPECT_TRUE(json_array_get_null_element(re, 2));
  // log_a's confidence is 0.5 on every line: tracking frames 0, 1 (on
  // target), 3 (not visible) and 7 (outside the box): 2 of 4 on target, all
  // tied, so the AUROC is 1/2.
  EXPECT_EQ(json_object_get_int_member(o, "conf_frames"), 4);
  EXPECT_EQ(json_object_get_int_member(o, "conf_ge_half_frames"), 4);
  EXPECT_NEAR(json_object_get_double_member(o, "conf_ge_half_on_target_frac"), 0.5, 1e-12);
  EXPECT_NEAR(json_object_get_double_member(o, "conf_auroc"), 0.5, 1e-12);
  g_object_unref(p);

  // Undefined confidence figures are null in the JSON, — in the table.
  const std::string none = d.write("none.jsonl", pose_c(0, "tracking", "100", "100", "null"));
  r = run_score({"--truth", gt, "--poses", none, "--json"});
  ASSERT_EQ(r.status, 0) << r.err;
  p = json_parser_new();
  ASSERT_TRUE(json_parser_load_from_data(p, r.out.c_str(), -1, nullptr)) << r.out;
  o = json_node_get_object(json_parser_get_root(p));
  EXPECT_EQ(json_object_get_int_member(o, "conf_frames"), 0);
  EXPECT_TRUE(json_object_get_null_member(o, "conf_ge_half_on_target_frac"));
  EXPECT_TRUE(json_object_get_null_member(o, "conf_auroc"));
  g_object_unref(p);
  r = run_score({"--truth", gt, "--poses", log});
  EXPECT_NE(r.out.find("| on target at confidence ≥ 0.5 (%) | 50.0 |"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("| confidence AUROC, on vs off target (frames) | 0.500 (2 / 2) |"),
            std::string::npos) << r.out;
}

TEST(Cli, FramesOut) {
  TempDir d;
  const std::string gt = d.write("gt.csv", kTruth), a = d.write("a.jsonl", log_a());
  const std::string b = d.write("b.jsonl", pose_c(0, "tracking", "100", "100", "null"));
  const std::string csv = d.file("frames.csv");
  RunResult r = run_score({"--truth", gt, "--poses", a, "--label", "A,1", "--compare", b,
                           "--compare-label", "B", "--frames-out", csv});
  ASSERT_EQ(r.status, 0) << r.err;
  std::ifstream f(csv);
  std::vector<std::string> lines;
  for (std::string l; std::getline(f, l);) lines.push_back(l);
  ASSERT_EQ(lines.size(), 21u);  // header + 10 truth frames per log
  EXPECT_EQ(lines[0],
            "label,frame,visible,in_log,tracking,ex,etheta,eheading,on_target,confidence,moving,"
            "eground,eground_pct,eground_theta,eground_heading,espeed,egeo,egeo_pct");
  // An old truth and old logs: the new columns are empty (not reported).
  EXPECT_EQ(lines[1], "\"A,1\",0,1,1,1,5.000000,0.141593,,1,0.500000,,,,,,,,");
  EXPECT_EQ(lines[3], "\"A,1\",2,1,1,0,,,,0,,,,,,,,,");           // lost
  EXPECT_EQ(lines[4], "\"A,1\",3,0,1,1,,,,0,0.500000,,,,,,,,");   // false: off target
  EXPECT_EQ(lines[9], "\"A,1\",8,0,0,0,,,,0,,,,,,,,,");           // missing from the log
  EXPECT_EQ(lines[11], "B,0,1,1,1,0.000000,,,1,,,,,,,,,");          // no theta, no confidence
}

TEST(Cli, CompareAndPlot) {
  TempDir d;
  const std::string gt = d.write("gt.csv", kTruth), a = d.write("a.jsonl", log_a());
  // B: tracks every visible frame, 10 px off, axis 0.5 rad off.
  std::string b;
  const double xs[] = {100, 100, 100, 0, 0, 200, 200, 200, 0, 300};
  const double ys[] = {100, 100, 100, 0, 0, 150, 150, 150, 0, 300};
  const double th[] = {1.5, 0.0, 0.0, 0, 0, 1.0, 1.0, 1.0, 0, 0.0};
  const bool vis[] = {1, 1, 1, 0, 0, 1, 1, 1, 0, 1};
  for (int i = 0; i < 10; ++i) {
    if (!vis[i]) {
      b += pose(i, "lost");
      continue;
    }
    const std::string x = std::to_string(xs[i] + 6), y = std::to_string(ys[i] + 8),
                      t = std::to_string(th[i] > 0 ? th[i] - 0.5 : th[i] + 0.5);
    b += pose(i, "tracking", x.c_str(), y.c_str(), t.c_str());
  }
  const std::string blog = d.write("b.jsonl", b);
  const std::string png = d.file("plot.png"), js = d.file("out.json");
  RunResult r = run_score({"--truth", gt, "--poses", a, "--label", "thresholding", "--compare",
                           blog, "--compare-label", "histogramming", "--plot", png,
                           "--json-out", js, "--title", "it's a test"});
  ASSERT_TRUE(r.exited);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("| metric | thresholding | histogramming |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("| e_x | "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("p (t, one-tailed)"), std::string::npos) << r.out;

  // The tests in the JSON are the library's on the same samples.
  const Metrics ma = score_text(kTruth, log_a()), mb = score_text(kTruth, b);
  ASSERT_EQ(mb.ex.size(), 7u);
  const WelchTest w = welch_left(ma.ex, mb.ex);
  JsonParser *p = json_parser_new();
  ASSERT_TRUE(json_parser_load_from_file(p, js.c_str(), nullptr));
  JsonObject *o = json_node_get_object(json_parser_get_root(p));
  JsonObject *c = json_object_get_object_member(o, "compare");
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(json_object_get_int_member(json_object_get_object_member(c, "b"), "lost_frames"), 0);
  JsonObject *ex = json_object_get_object_member(c, "ex");
  EXPECT_NEAR(json_object_get_double_member(ex, "t"), w.t, 1e-9);
  EXPECT_NEAR(json_object_get_double_member(ex, "t_p"), w.p, 1e-9);
  // B's errors are all 10 px: zero variance, so the F-test is undefined (null).
  EXPECT_TRUE(json_object_get_null_member(ex, "f"));
  g_object_unref(p);

  std::ifstream f(png, std::ios::binary);
  char sig[8] = {};
  f.read(sig, 8);
  EXPECT_EQ(std::string(sig, 8), std::string("\x89PNG\r\n\x1a\n", 8));
}

TEST(Cli, MalformedInputExitsCleanly) {
  TempDir d;
  const std::string gt = d.write("gt.csv", kTruth);
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  const std::string bad_json = d.write("bad.jsonl", pose(0, "lost") + "{\"frame\": 1, \"state\"\n");
  const std::string no_col = d.write("nocol.csv", "frame,x,y,theta\n0,1,2,0.1\n");
  const std::string log = d.write("a.jsonl", log_a());
  const std::string binary = d.write("binary.jsonl", std::string("\x00\xff\xfe{", 4));
  const std::string deep =
      d.write("deep.jsonl", std::string(300000, '[') + std::string(300000, ']') + "\n");
  const std::vector<Case> cases = {
      {{"--truth", gt, "--poses", bad_json}, "bad.jsonl:2: invalid JSON"},
      {{"--truth", no_col, "--poses", log}, "nocol.csv:1: missing column 'visible'"},
      {{"--truth", gt, "--poses", d.file("absent.jsonl")}, "absent.jsonl: cannot open"},
      {{"--truth", gt, "--poses", binary}, "binary.jsonl:1: invalid JSON"},
      {{"--truth", gt, "--poses", deep}, "deep.jsonl:1: invalid JSON: nested"},
      {{"--truth", log, "--poses", log}, "a.jsonl:1: missing column 'frame'"},
      {{"--truth", gt, "--poses", log, "--compare", bad_json}, "bad.jsonl:2: invalid JSON"},
      {{"--truth", gt}, "--poses LOG.jsonl is required"},
      {{"--poses", log}, "--truth GT.csv is required"},
      {{"--truth", gt, "--poses", log, "--frobnicate"}, "Unknown option"},
      {{"--truth", gt, "--poses", log, "--seconds", "fast"}, "Cannot parse double"},
      {{"--truth", gt, "--poses", log, "--seconds", "0"}, "--seconds: must be > 0"},
      {{"--truth", gt, "--poses", log, "--seconds", "-1"}, "--seconds: must be > 0"},
      {{"--truth", gt, "--poses", log, "extra"}, "unexpected argument 'extra'"},
  };
  for (const Case &c : cases) {
    const RunResult r = run_score(c.args);
    ASSERT_TRUE(r.exited) << "killed by a signal: " << c.message;
    EXPECT_EQ(r.status, 2) << c.message << "\n" << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
    EXPECT_EQ(r.out, "") << c.message;
  }
  // An unwritable plot: the table is printed, the exit status is 1.
  const RunResult r = run_score({"--truth", gt, "--poses", log, "--plot", d.file("no/such/dir.png")});
  ASSERT_TRUE(r.exited);
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_NE(r.out.find("| metric |"), std::string::npos);
}

TEST(Ground, AnglesFromNorth) {
  // A camera looking along world +y (yaw 90: west in the benchmark's world)
  // and a boat heading along world +x (north): relative to the look
  // direction the bow points right (+pi/2); from north it is 0.
  std::istringstream in(
      "frame,visible,x,y,ground_heading,ground_theta,camera_yaw\n"
      "0,1,10,10,1.570796,1.570796,90\n"
      "1,1,10,10,3.0,-0.2,-170\n"
      "2,1,10,10,0.5,0.5,\n");
  std::vector<TruthFrame> t = parse_truth(in, "t");
  ground_angles_from_north(t);
  ASSERT_EQ(t.size(), 3u);
  EXPECT_NEAR(*t[0].ground_heading, 0.0, 1e-6);
  EXPECT_NEAR(*t[0].ground_theta, 0.0, 1e-6);
  // 3.0 + 170 degrees = 5.967 rad, folded to -0.316; the axis -0.2 + 2.967 = 2.767 folded by pi.
  EXPECT_NEAR(*t[1].ground_heading, 3.0 + 170 * M_PI / 180 - 2 * M_PI, 1e-9);
  EXPECT_NEAR(*t[1].ground_theta, -0.2 + 170 * M_PI / 180 - M_PI, 1e-9);
  EXPECT_NEAR(*t[2].ground_heading, 0.5, 1e-12);  // no camera_yaw: as it was
}
