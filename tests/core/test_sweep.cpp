// Size and angle sweeps of both algorithms on synthetic 640x480 frames with
// the default Settings: the targets (centre within 1 px, theta within
// 0.05 rad) are asserted at the smallest size measured to meet them and
// above it, on 12 angles each with its own non-integer centre, and below the
// smallest visible size the state must be honest. The sizes come from
// LIMITS.md (measured by build/tests/core/usvpose-limits); if a change to the
// core moves a limit, measure again and update both.
#include <cmath>
#include <optional>
#include <vector>

#include <gtest/gtest.h>

#include "common.h"

using namespace usvpose;
using namespace usvpose::test;

namespace {

// meson runs the two sweep tests side by side on 2 cores: one OpenCV thread
// each is faster than both oversubscribing the cores.
[[maybe_unused]] const int kOneThread = (cv::setNumThreads(1), 0);

// Measured limits: semi-major axis a (b = a / 2.5) from which every size of
// the scan grid meets the target on all 12 angles, both frames.
struct Limits {
  double tracking;  // orientation=ellipse, state tracking on every angle
  double centre;    // ... and centre within 1 px
  std::optional<double> theta[4];  // ellipse, rectangle, line, pca; none = not met up to 80
};

const Limits &limits_of(Algorithm alg) {
  static const Limits thresholding{9.75, 9.75, {12.5, std::nullopt, 14.0, 11.75}};
  static const Limits histogramming{9.5, 9.5, {12.5, std::nullopt, 14.0, 11.75}};
  return alg == Algorithm::Thresholding ? thresholding : histogramming;
}

// Largest size at which no angle is tracking in either frame (measured):
// at and below it the object is invisible to the defaults.
double invisible_up_to(Algorithm alg) { return alg == Algorithm::Thresholding ? 9.0 : 8.75; }

// The sizes tested from `a0` up: every grid step (0.25) for the first pixel
// above the limit, whole pixels to 20, then 25, 30 and 40..80 by 10. All are
// points of the limits program's scan grid.
std::vector<double> sizes_from(double a0) {
  std::vector<double> v;
  for (double a = a0; a < a0 + 1.0 - 1e-9; a += 0.25) v.push_back(a);
  for (double a = std::ceil(a0 + 1.0); a <= 20.0; a += 1.0) v.push_back(a);
  for (double a : {25.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0})
    if (a >= a0) v.push_back(a);
  return v;
}

std::string where(const synth::Ellipse &e, int frame) {
  return ::testing::PrintToString(e.a) + "x" + ::testing::PrintToString(e.b) + " angle " +
         ::testing::PrintToString(e.angle) + " centre (" + ::testing::PrintToString(e.cx) + ", " +
         ::testing::PrintToString(e.cy) + ") frame " + std::to_string(frame);
}

class Sweep : public ::testing::TestWithParam<Algorithm> {};

// Default settings (orientation=ellipse): tracking with the centre within
// 1 px from the tracking limit up, and theta within 0.05 rad from the
// ellipse limit up.
TEST_P(Sweep, CentreAndEllipseThetaFromTheLimit) {
  const Algorithm alg = GetParam();
  const Limits &lim = limits_of(alg);
  ASSERT_EQ(lim.centre, lim.tracking) << "the centre target is met wherever tracking starts";
  double worst_centre = 0.0, worst_theta = 0.0;
  for (double a : sizes_from(lim.tracking)) {
    for (int k = 0; k < kAngles; ++k) {
      const synth::Ellipse e = sweep_ellipse(a, k);
      const SweepRun r = run_sweep(e, with(alg, Orientation::Ellipse));
      int n = 1;
      for (const Pose &p : {r.first, r.second}) {
        SCOPED_TRACE(where(e, n++));
        ASSERT_TRUE(p.tracking()) << state_name(p.state);
        const double ce = centre_error(p, e);
        EXPECT_LE(ce, kCentreTol) << "at (" << p.x << ", " << p.y << ")";
        worst_centre = std::max(worst_centre, ce);
        if (a >= *lim.theta[0]) {
          const double te = axis_error(p.theta, e.angle);
          EXPECT_LE(te, kThetaTol) << "theta " << p.theta;
          worst_theta = std::max(worst_theta, te);
        }
      }
    }
  }
  RecordProperty("worst_centre_error_px", std::to_string(worst_centre));
  RecordProperty("worst_ellipse_theta_error_rad", std::to_string(worst_theta));
}

// The other techniques, from their own limits up. Rectangle has no limit up
// to 80x32 and is held to its own measured accuracy below.
class SweepTheta : public ::testing::TestWithParam<std::tuple<Algorithm, Orientation>> {};

TEST_P(SweepTheta, ThetaFromTheLimit) {
  const auto [alg, o] = GetParam();
  const std::optional<double> from = limits_of(alg).theta[int(o)];
  ASSERT_TRUE(from) << "no measured limit for " << orientation_name(o);
  for (double a : sizes_from(*from)) {
    for (int k = 0; k < kAngles; ++k) {
      const synth::Ellipse e = sweep_ellipse(a, k);
      const SweepRun r = run_sweep(e, with(alg, o));
      int n = 1;
      for (const Pose &p : {r.first, r.second}) {
        SCOPED_TRACE(where(e, n++));
        ASSERT_TRUE(p.tracking()) << state_name(p.state);
        EXPECT_LE(centre_error(p, e), kCentreTol);
        EXPECT_LE(axis_error(p.theta, e.angle), kThetaTol) << "theta " << p.theta;
      }
    }
  }
}

// orientation=rectangle does not meet 0.05 rad at any size up to 80x32:
// minAreaRect puts a side on an edge of the digitised outline's hull, whose
// directions are lattice slopes (tan = 1/4, 2/7, 2, ...), so the axis snaps
// to the nearest of them (0.26 rad at many sizes up to a = 16.75). Its own
// measured accuracy is asserted instead, so that a regression shows: from
// a = 17 the worst over the angles and both frames is 0.091 rad, from
// a = 40 it is 0.060 (measured with this test's sizes; LIMITS.md).
struct RectangleBound {
  double from;  // semi-major axis a
  double theta;  // rad
};
const RectangleBound kRectangleBounds[] = {{17.0, 0.10}, {40.0, 0.065}};

TEST_P(Sweep, RectangleThetaWithinItsMeasuredLimit) {
  const Algorithm alg = GetParam();
  double worst_small = 0.0, worst_large = 0.0;
  for (double a : sizes_from(kRectangleBounds[0].from)) {
    const bool large = a >= kRectangleBounds[1].from;
    const double tol = kRectangleBounds[large ? 1 : 0].theta;
    for (int k = 0; k < kAngles; ++k) {
      const synth::Ellipse e = sweep_ellipse(a, k);
      const SweepRun r = run_sweep(e, with(alg, Orientation::Rectangle));
      int n = 1;
      for (const Pose &p : {r.first, r.second}) {
        SCOPED_TRACE(where(e, n++));
        ASSERT_TRUE(p.tracking()) << state_name(p.state);
        EXPECT_LE(centre_error(p, e), kCentreTol);
        const double te = axis_error(p.theta, e.angle);
        EXPECT_LE(te, tol) << "theta " << p.theta;
        (large ? worst_large : worst_small) = std::max(large ? worst_large : worst_small, te);
      }
    }
  }
  RecordProperty("worst_rectangle_theta_error_rad_from_17", std::to_string(worst_small));
  RecordProperty("worst_rectangle_theta_error_rad_from_40", std::to_string(worst_large));
}

// Below the smallest size tracked on every angle the state is honest: never
// tracking with a wrong position. Where tracking on some angles (the band
// just below the limit) the centre is still within 1 px; at and below the
// invisible size nothing is tracking: thresholding is searching, and
// histogramming is idle (the selection gave no model: none of its pixels
// passes the S/V gate) or searching.
TEST_P(Sweep, HonestBelowTheSmallestVisibleSize) {
  const Algorithm alg = GetParam();
  const double limit = limits_of(alg).tracking, invisible = invisible_up_to(alg);
  std::vector<double> sizes;
  for (double a = 3.0; a < invisible - 1.0 - 1e-9; a += 0.5) sizes.push_back(a);
  for (double a = invisible - 1.0; a < limit - 1e-9; a += 0.25) sizes.push_back(a);
  int tracked = 0;
  for (double a : sizes) {
    for (int k = 0; k < kAngles; ++k) {
      const synth::Ellipse e = sweep_ellipse(a, k);
      PoseEstimator est;
      const SweepRun r = run_on(est, sweep_frames(e), e, with(alg));
      int n = 1;
      bool seen = false;
      for (const Pose &p : {r.first, r.second}) {
        SCOPED_TRACE(where(e, n++));
        EXPECT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.theta) &&
                    std::isfinite(p.confidence));
        switch (p.state) {
          case State::Tracking:
            ++tracked;
            seen = true;
            EXPECT_GT(a, invisible) << "tracking an object measured invisible";
            EXPECT_LE(centre_error(p, e), kCentreTol) << "tracking with a wrong position ("
                                                      << p.x << ", " << p.y << ")";
            break;
          case State::Lost: EXPECT_TRUE(seen) << "lost although never seen"; break;
          case State::Searching:
            EXPECT_FALSE(seen) << "searching after it was seen";
            if (alg == Algorithm::Histogramming) {
              EXPECT_TRUE(est.has_model());
            }
            break;
          case State::Idle:
            EXPECT_EQ(alg, Algorithm::Histogramming) << "thresholding is never idle";
            EXPECT_FALSE(est.has_model());
            break;
        }
      }
    }
  }
  // The band is real: some angles do track just below the limit.
  EXPECT_GT(tracked, 0);
}

INSTANTIATE_TEST_SUITE_P(Core, Sweep,
                         ::testing::Values(Algorithm::Thresholding, Algorithm::Histogramming),
                         [](const auto &info) { return std::string(algorithm_name(info.param)); });

INSTANTIATE_TEST_SUITE_P(
    Core, SweepTheta,
    ::testing::Combine(::testing::Values(Algorithm::Thresholding, Algorithm::Histogramming),
                       ::testing::Values(Orientation::Line, Orientation::Pca)),
    [](const auto &info) {
      return std::string(algorithm_name(std::get<0>(info.param))) + "_" +
             orientation_name(std::get<1>(info.param));
    });

}  // namespace
