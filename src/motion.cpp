#include "motion.h"

#include <algorithm>
#include <cmath>

namespace usvpose {

namespace {

// State: x, y, vx, vy (px, px/s), s, vs (log px, per s). Measured: x, y, s.
constexpr int kState = 6, kMeasured = 3;

// Random accelerations the filter allows, as spectral densities: position in
// boat lengths per s^2 plus a floor for camera shake (px/s^2), log length
// per s^2.
constexpr double kAccelLengths = 6.0, kAccelFloor = 120.0, kSizeAccel = 1.0;

}  // namespace

void MotionModel::set_noise(double dt) {
  const double len = length();
  const double a = kAccelLengths * len + kAccelFloor;
  const double qp = a * a, qs = kSizeAccel * kSizeAccel;
  Cov &Q = Q_;
  Q = Cov::zeros();
  const double d3 = dt * dt * dt / 3, d2 = dt * dt / 2;
  for (int i = 0; i < 2; ++i) {
    Q(i, i) = qp * d3;
    Q(i, i + 2) = Q(i + 2, i) = qp * d2;
    Q(i + 2, i + 2) = qp * dt;
  }
  Q(4, 4) = qs * d3;
  Q(4, 5) = Q(5, 4) = qs * d2;
  Q(5, 5) = qs * dt;

  // Measurement noise: a centroid is good to a fraction of the blob's size,
  // less for a tiny blob whose pixels come and go.
  const double sp = 0.5 + 0.06 * len;
  R_ = cv::Matx33d::diag(cv::Vec3d(sp * sp, sp * sp, 0.15 * 0.15));
}

void MotionModel::start(const cv::Point2d &p, double length, int64_t t) {
  x_ = State(p.x, p.y, 0, 0, std::log(std::max(1.0, length)), 0);
  const double len = std::max(1.0, length);
  const double sp = 0.5 + 0.06 * len, sv = 4.0 * len + 60.0;
  P_ = Cov::diag(State(sp * sp, sp * sp, sv * sv, sv * sv, 0.2 * 0.2, 0.5 * 0.5));
  time_ = t;
  started_ = true;
  set_noise(1.0 / 30);
}

void MotionModel::forget_velocity() {
  if (!started_) return;
  const double len = length(), sv = 4.0 * len + 60.0;
  x_(2) = x_(3) = x_(5) = 0.0;
  for (int i : {2, 3, 5})
    for (int j = 0; j < kState; ++j) P_(i, j) = P_(j, i) = 0.0;
  P_(2, 2) = P_(3, 3) = sv * sv;
  P_(5, 5) = 0.5 * 0.5;
}

void MotionModel::shift(const cv::Point2d &d) {
  if (!started_) return;
  x_(0) += d.x;
  x_(1) += d.y;
}

void MotionModel::predict(int64_t t) {
  if (!started_) return;
  double dt = t > time_ ? double(t - time_) * 1e-9 : 0.0;
  if (dt > kMaxStep) {
    forget_velocity();
    dt = kMaxStep;
  }
  time_ = std::max(time_, t);
  Cov F = Cov::eye();
  F(0, 2) = F(1, 3) = F(4, 5) = dt;
  set_noise(dt);
  // The prediction is also the posterior until a measurement corrects it,
  // so that a frame without one coasts on.
  x_ = F * x_;
  P_ = F * P_ * F.t() + Q_;
}

void MotionModel::correct(const cv::Point2d &p, double length) {
  if (!started_) return;
  cv::Matx<double, kMeasured, kState> H = cv::Matx<double, kMeasured, kState>::zeros();
  H(0, 0) = H(1, 1) = H(2, 4) = 1;
  const cv::Matx<double, kMeasured, kState> HP = H * P_;
  const cv::Matx33d S = HP * H.t() + R_;
  // The gain K = P H' S^-1, as K' = S^-1 H P (S is symmetric).
  cv::Matx<double, kMeasured, kState> Kt;
  cv::solve(S, HP, Kt, cv::DECOMP_SVD);
  const cv::Vec3d z(p.x, p.y, std::log(std::max(1.0, length)));
  x_ = x_ + Kt.t() * (z - H * x_);
  P_ = P_ - Kt.t() * HP;
}

cv::Point2d MotionModel::position() const {
  return {x_(0), x_(1)};
}

cv::Point2d MotionModel::velocity() const { return {x_(2), x_(3)}; }

double MotionModel::length() const { return std::exp(x_(4)); }

double MotionModel::distance2(const cv::Point2d &p) const {
  const cv::Matx22d S(P_(0, 0) + R_(0, 0), P_(0, 1), P_(1, 0), P_(1, 1) + R_(1, 1));
  const cv::Vec2d d(p.x - x_(0), p.y - x_(1));
  const cv::Vec2d s = S.inv() * d;
  return d.dot(s);
}

double MotionModel::position_sigma() const {
  return std::sqrt(std::max(P_(0, 0) + R_(0, 0), P_(1, 1) + R_(1, 1)));
}

}  // namespace usvpose
