#include "heading.h"

#include <algorithm>
#include <cmath>

#include "pose.h"

namespace usvpose {

namespace {

// Evidence per second of a cue at full strength: clear motion settles the
// heading in about three frames at 30 fps, the hull alone in about six.
constexpr double kMotionRate = 4.0, kHullRate = 1.5;
// Motion counts from this many standard deviations of the velocity on, and
// at full strength from twice that.
constexpr double kSigmas = 3.0;
// ...and only from this many boat lengths per second: slower, a boat drifts
// with the wind and the current as much as it goes ahead.
constexpr double kMinLengthsPerSecond = 0.3;

double unfold_near(double axis, double ref) {
  // The one of axis and axis + pi nearest to ref, unfolded around ref.
  double a = ref + std::remainder(axis - ref, 2 * M_PI);
  if (std::abs(a - ref) > M_PI / 2) a += a > ref ? -M_PI : M_PI;
  return a;
}

}  // namespace

void Course::add(const cv::Point2d &p, int64_t t) {
  if (!samples_.empty() && t < samples_.back().t) samples_.clear();
  if (!samples_.empty() && t == samples_.back().t) samples_.pop_back();
  samples_.push_back({p, t});
  while (samples_.size() > 2 && t - samples_.front().t > kWindow) samples_.pop_front();
}

std::optional<Course::Velocity> Course::velocity() const {
  if (samples_.size() < kMinSamples) return std::nullopt;
  if (samples_.back().t - samples_.front().t < kWindow / 4) return std::nullopt;
  // Least squares x(t) = a + b t for each coordinate; the residuals give the
  // centroid noise, which gives b's standard error.
  const double n = double(samples_.size());
  const int64_t t0 = samples_.front().t;
  double st = 0, stt = 0;
  cv::Point2d sp, stp;
  for (const Sample &s : samples_) {
    const double t = double(s.t - t0) * 1e-9;
    st += t;
    stt += t * t;
    sp += s.p;
    stp += t * s.p;
  }
  const double d = n * stt - st * st;
  if (d <= 1e-12) return std::nullopt;
  const cv::Point2d b = (n * stp - st * sp) / d, a = (sp - st * b) / n;
  double ss = 0;
  for (const Sample &s : samples_) {
    const double t = double(s.t - t0) * 1e-9;
    const cv::Point2d r = s.p - (a + t * b);
    ss += r.dot(r);
  }
  // Per-coordinate residual variance (2 coordinates, 2 parameters each); a
  // floor of a quarter pixel for a fit that is too good to be true.
  const double var = std::max(0.0625, ss / (2.0 * (n - 2)));
  return Velocity{b, std::sqrt(var * n / d)};
}

void HeadingFilter::reset() {
  started_ = false;
  belief_ = 0.0;
}

std::optional<double> HeadingFilter::update(const HeadingCues &c, double dt) {
  dt = std::clamp(dt, 0.0, 1.0);
  const double speed = std::hypot(c.velocity.x, c.velocity.y);
  const double floor = std::max(kSigmas * c.velocity_sigma, kMinLengthsPerSecond * c.length);
  const double motion = std::isfinite(floor) && speed > floor
                            ? std::min(1.0, (speed - floor) / std::max(1e-9, floor))
                            : 0.0;
  // A blob that is about as broad as it is long has no axis worth following:
  // while it moves, the way it moves is the axis.
  double axis = c.axis;
  const bool round = c.elongation < 1.4;
  if (round) {
    if (motion <= 0.0) {
      started_ = false;
      belief_ = 0.0;
      return std::nullopt;
    }
    axis = std::atan2(c.velocity.y, c.velocity.x);
  }
  if (!started_) {
    started_ = true;
    direction_ = axis;
    belief_ = 0.0;
  } else {
    direction_ = unfold_near(axis, direction_);
  }
  double evidence = 0.0;
  if (motion > 0.0) {
    const double along = std::cos(std::atan2(c.velocity.y, c.velocity.x) - direction_);
    evidence += kMotionRate * motion * along;
  }
  if (!round) {
    const double toward = std::cos(direction_ - c.axis) >= 0 ? 1.0 : -1.0;
    evidence += kHullRate * std::clamp(c.hull, -1.0, 1.0) * toward;
  }
  belief_ = std::clamp(belief_ + evidence * dt, -1.0, 1.0);
  if (belief_ < -kFlip) {
    direction_ += M_PI;
    belief_ = -belief_;
  }
  if (belief_ < kReport) return std::nullopt;
  return fold_direction(direction_);
}

double hull_cue(const cv::Mat &pixels, const cv::Mat &value, const cv::Rect &box, double dark,
                const cv::Point2d &centre, double axis) {
  CV_Assert(pixels.type() == CV_8UC1 && value.type() == CV_8UC1 && pixels.size() == box.size() &&
            value.size() == box.size());
  const double ca = std::cos(axis), sa = std::sin(axis);
  // Positions along the axis: of the bright (hull) pixels, for the shape,
  // and of the dark ones, for the motor.
  double n = 0, s1 = 0, s2 = 0, s3 = 0, nd = 0, sd = 0;
  for (int y = 0; y < box.height; ++y) {
    const uchar *in = pixels.ptr<uchar>(y), *v = value.ptr<uchar>(y);
    for (int x = 0; x < box.width; ++x) {
      if (!in[x]) continue;
      const double t = (x + box.x - centre.x) * ca + (y + box.y - centre.y) * sa;
      if (v[x] < dark) {
        nd += 1;
        sd += t;
      } else {
        n += 1;
        s1 += t;
        s2 += t * t;
        s3 += t * t * t;
      }
    }
  }
  if (n < 12) return 0.0;
  const double mean = s1 / n, var = std::max(1e-9, s2 / n - mean * mean);
  const double sigma = std::sqrt(var);
  // Third central moment: a pointed bow leaves less hull at its end, so the
  // hull's pixels trail off toward the bow (positive skew along it).
  const double m3 = s3 / n - 3 * mean * s2 / n + 2 * mean * mean * mean;
  const double skew = m3 / (var * sigma);
  const double shape = std::tanh(skew / 0.3);
  // The motor: dark pixels off one end of the hull (the stern).
  double motor = 0.0;
  if (nd >= 2) {
    const double off = (sd / nd - mean) / sigma;  // in hull sigmas; an end is ~1.7
    motor = -std::tanh(off / 0.8) * std::min(1.0, nd / 6.0);
  }
  // Small blobs say less: the shape of a 10 px hull is mostly its pixels' grid.
  const double size = std::clamp((4 * sigma - 8.0) / 24.0, 0.0, 1.0);
  return std::clamp(size * (0.65 * motor + 0.35 * shape), -1.0, 1.0);
}

}  // namespace usvpose
