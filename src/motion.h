// The motion model of the hybrid tracker: a constant-velocity Kalman filter
// on the image position and on the log of the blob's length, stepped over
// buffer timestamps (seconds between frames), not frame counts. Its
// matrices are of fixed size (cv::Matx): a step allocates nothing, and a
// search that follows dozens of hypotheses makes no heap traffic for them.
#pragma once

#include <cstdint>

#include <opencv2/core.hpp>

namespace usvpose {

class MotionModel {
 public:
  // Starts a track at a measurement taken at time `t` (ns).
  void start(const cv::Point2d &position, double length, int64_t t);
  bool started() const { return started_; }
  void stop() { started_ = false; }

  // Moves the state to time `t` (ns, not before the last one). A step longer
  // than `kMaxStep` forgets the velocity: across a gap or a discontinuity the
  // boat may have done anything.
  void predict(int64_t t);
  // Corrects the prediction with a measurement at the predicted time.
  void correct(const cv::Point2d &position, double length);
  // Moves the position by `d` px without touching the velocity: the whole
  // picture moved (the drone's own motion, measured on the scene).
  void shift(const cv::Point2d &d);
  // Keeps the position and length but forgets the velocity (a DISCONT buffer,
  // a jump of the camera).
  void forget_velocity();

  cv::Point2d position() const;
  cv::Point2d velocity() const;  // px/s
  double length() const;         // px
  int64_t time() const { return time_; }

  // Squared Mahalanobis distance of a measured position from the
  // prediction, under the innovation covariance.
  double distance2(const cv::Point2d &position) const;
  // Standard deviation of the predicted position (the larger axis), px.
  double position_sigma() const;

  static constexpr double kMaxStep = 1.0;  // s

 private:
  // State: x, y, vx, vy (px, px/s), s, vs (log px, per s). Measured: x, y, s.
  using State = cv::Matx<double, 6, 1>;
  using Cov = cv::Matx<double, 6, 6>;
  // Before start(), as cv::KalmanFilter has them: state and covariance 0,
  // the noises the identity (a point's distance2() is its squared distance
  // from the origin, position_sigma() is 1).
  State x_;
  Cov P_, Q_ = Cov::eye();
  cv::Matx33d R_ = cv::Matx33d::eye();
  bool started_ = false;
  int64_t time_ = 0;
  void set_noise(double dt);
};

}  // namespace usvpose
