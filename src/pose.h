// The pose the estimator reports for one frame, in image coordinates.
#pragma once

#include <cmath>
#include <optional>
#include <string_view>

namespace usvpose {

enum class State {
  Idle,       // no object model yet (histogramming without a selection)
  Searching,  // a model exists but the object has not been seen in this stream
  Tracking,   // the pose below is valid for this frame
  Lost,       // the object was seen earlier in this stream and is not found now
};

std::string_view state_name(State s);

// Angles are radians in image coordinates: x right, y down, measured from +x
// toward +y. `theta` is an axis (direction-less) in (-pi/2, pi/2]; `heading`,
// when known, is the bow direction in (-pi, pi].
struct Pose {
  State state = State::Idle;
  double x = 0.0, y = 0.0;            // blob centroid, input pixels
  double theta = 0.0;                 // blob axis
  std::optional<double> heading;      // bow direction, when known
  double confidence = 0.0;            // 0..1, see docs/element.md
  double width = 0.0, height = 0.0;   // fitted box: along and across theta

  // Image velocity from the motion model (hybrid only), px/s, once the track
  // has measured it.
  std::optional<double> vx, vy;
  // On the water, with a complete camera (see camera.h for the frame): the
  // hull's centre (m), its axis and bow direction (rad from forward toward
  // right, or from north when the camera's heading is known), its speed
  // relative to the camera's nadir point (m/s), and with the drone's position
  // and heading, its latitude and longitude (degrees).
  std::optional<double> ground_x, ground_y, ground_theta, ground_heading, ground_speed;
  std::optional<double> latitude, longitude;
  // With a target point: its direction relative to the bow (rad, + to
  // starboard; on the water with a camera, in the image otherwise), its
  // distance on the water (m, needs a camera) and in the image (px).
  std::optional<double> target_bearing, target_range, target_range_px;

  bool tracking() const { return state == State::Tracking; }
};

// Folds any angle into the axis range (-pi/2, pi/2].
double fold_axis(double a);
// Folds any angle into the direction range (-pi, pi].
double fold_direction(double a);

}  // namespace usvpose
