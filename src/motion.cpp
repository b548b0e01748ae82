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

MotionModel::MotionModel() : kf_(kState, kMeasured, 0, CV_64F) {
  kf_.measurementMatrix = cv::Mat::zeros(kMeasured, kState, CV_64F);
  kf_.measurementMatrix.at<double>(0, 0) = 1;
  kf_.measurementMatrix.at<double>(1, 1) = 1;
  kf_.measurementMatrix.at<double>(2, 4) = 1;
}

void MotionModel::set_noise(double dt) {
  const double len = length();
  const double a = kAccelLengths * len + kAccelFloor;
  const double qp = a * a, qs = kSizeAccel * kSizeAccel;
  cv::Mat &Q = kf_.processNoiseCov;
  Q = cv::Mat::zeros(kState, kState, CV_64F);
  const double d3 = dt * dt * dt / 3, d2 = dt * dt / 2;
  for (int i = 0; i < 2; ++i) {
    Q.at<double>(i, i) = qp * d3;
    Q.at<double>(i, i + 2) = Q.at<double>(i + 2, i) = qp * d2;
    Q.at<double>(i + 2, i + 2) = qp * dt;
  }
  Q.at<double>(4, 4) = qs * d3;
  Q.at<double>(4, 5) = Q.at<double>(5, 4) = qs * d2;
  Q.at<double>(5, 5) = qs * dt;

  // Measurement noise: a centroid is good to a fraction of the blob's size,
  // less for a tiny blob whose pixels come and go.
  const double sp = 0.5 + 0.06 * len;
  kf_.measurementNoiseCov = cv::Mat::diag(cv::Mat(cv::Vec3d(sp * sp, sp * sp, 0.15 * 0.15)));
}

void MotionModel::start(const cv::Point2d &p, double length, int64_t t) {
  kf_.statePost = (cv::Mat_<double>(kState, 1) << p.x, p.y, 0, 0, std::log(std::max(1.0, length)), 0);
  const double len = std::max(1.0, length);
  const double sp = 0.5 + 0.06 * len, sv = 4.0 * len + 60.0;
  kf_.errorCovPost =
      cv::Mat::diag(cv::Mat((cv::Mat_<double>(kState, 1) << sp * sp, sp * sp, sv * sv, sv * sv,
                             0.2 * 0.2, 0.5 * 0.5)));
  kf_.statePre = kf_.statePost.clone();
  kf_.errorCovPre = kf_.errorCovPost.clone();
  time_ = t;
  started_ = true;
  set_noise(1.0 / 30);
}

void MotionModel::forget_velocity() {
  if (!started_) return;
  const double len = length(), sv = 4.0 * len + 60.0;
  for (cv::Mat *m : {&kf_.statePost, &kf_.statePre}) {
    m->at<double>(2) = m->at<double>(3) = m->at<double>(5) = 0.0;
  }
  for (cv::Mat *P : {&kf_.errorCovPost, &kf_.errorCovPre}) {
    for (int i : {2, 3, 5}) {
      P->row(i).setTo(0);
      P->col(i).setTo(0);
    }
    P->at<double>(2, 2) = P->at<double>(3, 3) = sv * sv;
    P->at<double>(5, 5) = 0.5 * 0.5;
  }
}

void MotionModel::shift(const cv::Point2d &d) {
  if (!started_) return;
  for (cv::Mat *m : {&kf_.statePost, &kf_.statePre}) {
    m->at<double>(0) += d.x;
    m->at<double>(1) += d.y;
  }
}

void MotionModel::predict(int64_t t) {
  if (!started_) return;
  double dt = t > time_ ? double(t - time_) * 1e-9 : 0.0;
  if (dt > kMaxStep) {
    forget_velocity();
    dt = kMaxStep;
  }
  time_ = std::max(time_, t);
  cv::Mat F = cv::Mat::eye(kState, kState, CV_64F);
  F.at<double>(0, 2) = F.at<double>(1, 3) = F.at<double>(4, 5) = dt;
  kf_.transitionMatrix = F;
  set_noise(dt);
  kf_.predict();
  // The prediction is also the posterior until a measurement corrects it,
  // so that a frame without one coasts on.
  kf_.statePre.copyTo(kf_.statePost);
  kf_.errorCovPre.copyTo(kf_.errorCovPost);
}

void MotionModel::correct(const cv::Point2d &p, double length) {
  if (!started_) return;
  kf_.correct((cv::Mat_<double>(kMeasured, 1) << p.x, p.y, std::log(std::max(1.0, length))));
}

cv::Point2d MotionModel::position() const {
  return {kf_.statePost.at<double>(0), kf_.statePost.at<double>(1)};
}

cv::Point2d MotionModel::velocity() const {
  return {kf_.statePost.at<double>(2), kf_.statePost.at<double>(3)};
}

double MotionModel::length() const {
  if (kf_.statePost.empty()) return 1.0;
  return std::exp(kf_.statePost.at<double>(4));
}

double MotionModel::distance2(const cv::Point2d &p) const {
  const cv::Mat &P = kf_.errorCovPost;
  const cv::Mat &R = kf_.measurementNoiseCov;
  const cv::Matx22d S(P.at<double>(0, 0) + R.at<double>(0, 0), P.at<double>(0, 1),
                      P.at<double>(1, 0), P.at<double>(1, 1) + R.at<double>(1, 1));
  const cv::Vec2d d(p.x - kf_.statePost.at<double>(0), p.y - kf_.statePost.at<double>(1));
  const cv::Vec2d s = S.inv() * d;
  return d.dot(s);
}

double MotionModel::position_sigma() const {
  const cv::Mat &P = kf_.errorCovPost;
  const cv::Mat &R = kf_.measurementNoiseCov;
  return std::sqrt(std::max(P.at<double>(0, 0) + R.at<double>(0, 0),
                            P.at<double>(1, 1) + R.at<double>(1, 1)));
}

}  // namespace usvpose
