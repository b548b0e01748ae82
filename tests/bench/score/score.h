// The benchmark scorer: reads a ground-truth CSV and usvpose pose logs (JSON
// Lines), computes the paper's error metrics (Dufek & Murphy, section 5.1)
// and its comparison of two algorithms (F-test, Welch t-test), and writes
// them as a Markdown table, a JSON object and a PNG plot.
//
// The command-line tool usvpose-score is run(); the tests drive the pieces.
// Every reading function throws InputError with "FILE:LINE: what" on
// malformed input.

#ifndef USVPOSE_BENCH_SCORE_H
#define USVPOSE_BENCH_SCORE_H

#include <cstdint>
#include <istream>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

namespace usvscore {

struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// ---------------------------------------------------------------------------
// Input.

struct Box {
  double x = 0, y = 0, w = 0, h = 0;
};

// One ground-truth frame. x, y are only meaningful when visible.
struct TruthFrame {
  int64_t frame = 0;
  bool visible = false;
  double x = 0, y = 0;
  std::optional<double> theta;    // axis, radians
  std::optional<double> heading;  // bow direction, radians
  std::optional<Box> box;         // bx, by, bw, bh when all four are given
  // On the water (usvpose-scene's ground frame, docs/scenes.md), when the
  // truth has these columns: the hull centre's ground point (m), the bow's
  // direction and axis (rad), the speed over the water (m/s) and the range
  // from the camera (m). Read whether or not the boat is visible.
  std::optional<double> ground_x, ground_y, ground_heading, ground_theta, speed, range;
  // The hull centre's world x, y (m; world_x, world_y), when the truth has them.
  std::optional<double> world_x, world_y;
  // The camera's look direction in the world (degrees; camera_yaw).
  std::optional<double> camera_yaw;
};

// Header columns: frame, visible, x, y required; theta, heading, bx, by, bw,
// bh, area, ground_x, ground_y, ground_heading, ground_theta, speed, range,
// world_x, world_y optional (other columns are ignored). Rows sorted by frame on
// return; a repeated frame is an error.
std::vector<TruthFrame> parse_truth(std::istream &in, const std::string &name);
std::vector<TruthFrame> read_truth(const std::string &path);
// Turns the truth's ground_heading and ground_theta (from the camera's look
// direction) to angles from north, as the element gives them once it has
// the camera's compass heading: in the benchmark's world +x is north and
// angles run counter-clockwise, so the camera's compass heading is
// -camera_yaw (docs/scenes.md). Rows without camera_yaw are left alone.
void ground_angles_from_north(std::vector<TruthFrame> &truth);

// One line of the pose log (docs/element.md).
struct Pose {
  int64_t frame = 0;
  std::optional<int64_t> pts;
  std::string state;
  bool tracking = false;  // state == "tracking"
  double x = 0, y = 0;    // valid when tracking
  std::optional<double> theta;    // null or absent: e_theta is not scored for the frame
  std::optional<double> heading;
  std::optional<double> confidence;  // null or absent: no confidence (e.g. cvtracker's logs)
  // On the water (null or absent: not reported, not scored): ground_x,
  // ground_y (m), ground_theta (axis, rad), ground_heading (rad),
  // ground_speed (m/s). Like theta, kept only when tracking.
  std::optional<double> ground_x, ground_y, ground_theta, ground_heading, ground_speed;
  // The boat's latitude and longitude (degrees, WGS 84; null or absent: not
  // reported). Kept only when tracking.
  std::optional<double> latitude, longitude;
};

// Blank lines are skipped; anything else must be a pose object. A repeated
// frame is an error. Sorted by frame on return.
std::vector<Pose> parse_log(std::istream &in, const std::string &name);
std::vector<Pose> read_log(const std::string &path);

// ---------------------------------------------------------------------------
// Errors of one frame.

// The paper's orientation error for axes (directions without a sense):
// d = |theta_g - theta_o| wrapped into [0, pi), e = pi/2 - | d - pi/2 |, in
// [0, pi/2]. E.g. 1.5 vs -1.5 gives pi - 3.
double axis_error(double theta_g, double theta_o);

// Heading error: the difference folded by 2 pi, in [0, pi].
double heading_error(double heading_g, double heading_o);

// The benchmark's geodesy (docs/scenes.md): the scene world's +x is north,
// +y west, its origin at 45 N 14 E; a world point (x, y) is north = x,
// east = -y m from it, converted with the WGS 84 meridian (M) and prime
// vertical (N) radii of curvature at 45 N: lat = 45 + north / M,
// lon = 14 + east / (N cos 45) (radians to degrees). geodetic_to_world is
// its inverse: the world x, y of a latitude and longitude.
void world_to_geodetic(double x, double y, double *lat, double *lon);
void geodetic_to_world(double lat, double lon, double *x, double *y);

// ---------------------------------------------------------------------------
// Summaries and tests. Undefined values are NaN.

struct Summary {
  size_t n = 0;
  double mean = 0, median = 0, sd = 0;  // sd: sample SD (n - 1); NaN for n < 2
};
Summary summarize(std::vector<double> v);

// Two-tailed F-test for equal variances: F = s_a^2 / s_b^2 on (n_a - 1,
// n_b - 1) degrees of freedom, p = 2 min(P(F' <= F), P(F' >= F)), at most 1.
struct FTest {
  bool valid = false;
  double f = 0, df1 = 0, df2 = 0, p = 0;
};
FTest f_test(const std::vector<double> &a, const std::vector<double> &b);

// One-tailed (left) Welch t-test, H1: mean_a < mean_b. t = (m_a - m_b) /
// sqrt(s_a^2/n_a + s_b^2/n_b), df by Welch-Satterthwaite, p = P(T_df <= t).
struct WelchTest {
  bool valid = false;
  double t = 0, df = 0, p = 0;
};
WelchTest welch_left(const std::vector<double> &a, const std::vector<double> &b);

// The area under the ROC curve of a score separating positives from
// negatives: the fraction of (positive, negative) pairs where the positive
// scores higher, a tie counting one half (the Mann-Whitney U / (n_p n_n)).
// NaN when either side is empty.
double auroc(const std::vector<double> &positive, const std::vector<double> &negative);

// ---------------------------------------------------------------------------
// Scoring one log against the truth.
//
// Truth and log are matched by frame number. Over the truth's frames:
// - e_x, e_theta, heading error: frames where the boat is visible AND the log
//   is tracking (e_theta also needs the truth's theta, the heading error both
//   headings);
// - heading coverage: of the frames where the boat is visible, moving (the
//   truth's speed > 0.5 m/s) and the log tracking, the share with a heading
//   error (a reported heading); undefined when the truth has no speed or
//   the log reports no heading in any frame (not reported, rather than 0);
//   flips: heading errors > pi/2, as % of the frames with one;
// - on the water, over the visible and tracking frames where the log and the
//   truth both give them: the ground position error (Euclidean, m, and as %
//   of the truth's range), the ground axis error (ground_theta, folded by
//   pi), the ground heading error (folded by 2 pi) and the ground speed
//   error |ground_speed - speed| (m/s);
// - geodetic, over the visible and tracking frames where the log gives
//   latitude and longitude and the truth world_x and world_y: the distance
//   (m, and as % of the truth's range) between the log's position, turned
//   back into north and east metres (geodetic_to_world), and the truth's
//   (world_x, -world_y);
// - lost: visible, not tracking (a truth frame missing from the log counts as
//   not tracking, and also as missing);
// - false: tracking while not visible;
// - off target: visible and tracking, the centre outside the truth's box;
// - on target: tracking, the boat visible and the centre inside the truth's
//   box (without a box in the truth, visible counts as on target, as for the
//   off-target count); a tracking frame while the boat is not visible is off
//   target;
// - confidence: over the tracking frames whose log line gives a confidence,
//   how many have confidence >= 0.5, the fraction of those on target, and the
//   AUROC of the confidence separating on-target from off-target frames;
// - re-acquisition: for the first visible frame and every visible 0 -> 1
//   transition, the frames from there until the log first tracks (0 = at
//   once), or none when the boat disappears (or the truth ends) first.
// With the wall-clock time of the run: the update rate is the log's frames
// with a pose (tracking) per second, the processing rate all its frames per
// second.

struct FrameScore {
  int64_t frame = 0;
  bool visible = false;
  bool tracking = false;
  bool in_log = false;
  bool on_target = false;  // tracking, visible, centre inside the box (if any)
  std::optional<double> ex, etheta, eheading;
  std::optional<double> confidence;  // tracking frames only
  std::optional<bool> moving;        // truth speed > 0.5 m/s (when the truth has a speed)
  std::optional<double> eground, eground_pct, eground_theta, eground_heading, espeed;
  std::optional<double> egeo, egeo_pct;
};

struct Metrics {
  std::vector<FrameScore> frames;           // one per truth frame
  std::vector<double> ex, etheta, eheading; // the samples, in frame order
  Summary ex_s, etheta_s, heading_s;
  // The heading's coverage while the boat moves, and its flips.
  bool reports_heading = false;        // some tracking line gives a heading
  size_t moving_frames = 0;            // visible, tracking, truth speed > 0.5 m/s
  size_t moving_with_heading = 0;      // of those, with a heading error
  double heading_coverage = 0;         // their ratio; NaN when not reported or no moving frame
  size_t heading_flips = 0;            // heading error > pi/2
  double heading_flip_pct = 0;         // % of the heading errors; NaN without one
  // On the water (empty: not reported by the log, or no such truth columns).
  bool truth_has_ground = false;       // the truth gives ground_x, ground_y
  bool reports_ground = false;         // some tracking line gives a ground field
  std::vector<double> eground, eground_pct, eground_theta, eground_heading, espeed;
  Summary ground_s, ground_pct_s, ground_theta_s, ground_heading_s, speed_s;
  // Geodetic (empty: not reported by the log, or no world columns in the truth).
  bool truth_has_world = false;        // the truth gives world_x, world_y
  bool reports_geo = false;            // some tracking line gives latitude and longitude
  std::vector<double> egeo, egeo_pct;
  Summary geo_s, geo_pct_s;
  size_t truth_frames = 0, visible_frames = 0, tracking_frames = 0;
  size_t lost_frames = 0, false_frames = 0, off_target_frames = 0;
  size_t missing_frames = 0;  // truth frames without a log line
  size_t extra_frames = 0;    // log lines without a truth frame
  size_t log_frames = 0, log_tracking = 0;
  std::vector<std::optional<int64_t>> reacquire;
  // Confidence, over the tracking frames with a confidence.
  size_t conf_frames = 0, conf_ge_half_frames = 0, conf_ge_half_on_target = 0;
  size_t conf_on_target_frames = 0, conf_off_target_frames = 0;
  double conf_ge_half_on_target_frac = 0;  // NaN when no frame has confidence >= 0.5
  double conf_auroc = 0;                   // NaN when either class is empty
  std::optional<double> seconds;
  double update_rate_hz = 0, process_rate_hz = 0;  // NaN without seconds
};

Metrics score(const std::vector<TruthFrame> &truth, const std::vector<Pose> &log,
              std::optional<double> seconds = std::nullopt);

struct Comparison {
  FTest ex_f, etheta_f;
  WelchTest ex_t, etheta_t;
};
Comparison compare(const Metrics &a, const Metrics &b);

// ---------------------------------------------------------------------------
// Output.

struct Scored {
  std::string label;
  std::string poses;  // the log's file name, as given
  Metrics m;
};

// The metrics table (one column per log) and, with a comparison, the tests.
std::string markdown(const std::vector<Scored> &logs, const Comparison *cmp);

// One JSON object: the first log's metrics at the top level; with a second
// log, "compare" holds its metrics ("b") and the tests ("ex", "etheta").
std::string to_json(const std::string &truth, const Scored &a, const Scored *b,
                    const Comparison *cmp);

// One CSV row per truth frame and log: label, frame, visible, in_log,
// tracking, ex, etheta, eheading, on_target, confidence, moving, eground,
// eground_pct, eground_theta, eground_heading, espeed, egeo, egeo_pct (empty when undefined
// or not reported), under a header. For pooling frames over several runs.
std::string frames_csv(const std::vector<Scored> &logs);

// Error over time (e_x, e_theta and the tracking state per frame) as a PNG,
// drawn by gnuplot (found on PATH, or $USVPOSE_GNUPLOT). Throws
// std::runtime_error when gnuplot is missing or fails.
void plot(const std::string &png, const std::string &title, const std::vector<Scored> &logs);

// The command line; returns the exit status (0 done, 2 bad usage or input,
// 1 failure writing an output).
int run(int argc, char **argv, std::ostream &out, std::ostream &err);

}  // namespace usvscore

#endif
