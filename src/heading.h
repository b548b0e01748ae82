// The bow direction: which end of the blob's axis is the bow. Two cues,
// each turned into evidence for one end, summed over time with hysteresis:
//
// - motion: a boat goes bow first, so the filtered image velocity, once it
//   is well above its own uncertainty, points to the bow;
// - the hull: the dark motor hangs off the stern, and the bow is pointed, so
//   the blob's pixels lean toward the stern (hull_cue()).
//
// The filter keeps one direction along the axis and follows the axis from
// frame to frame by continuity; evidence against it must build up before it
// turns round, so the heading does not flip with a noisy frame.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>

#include <opencv2/core.hpp>

namespace usvpose {

struct HeadingCues {
  double axis = 0.0;                 // the blob's axis in the image, rad
  double elongation = 1.0;           // length / breadth of the blob
  double length = 0.0;               // px
  cv::Point2d velocity;              // px/s, from the motion model
  double velocity_sigma = HUGE_VAL;  // px/s, its standard deviation
  // -1..1: the hull's own evidence that the bow lies toward +axis
  // (direction (cos axis, sin axis)), 0 when it says nothing.
  double hull = 0.0;
};

// The course made good: a straight-line fit to the blob's measured centres
// over the last second, with the standard error of its velocity from the
// fit's own residuals. Steadier than the Kalman filter's velocity, whose
// process noise is set wide so that its gate lets a manoeuvring boat in.
class Course {
 public:
  // t in ns, not decreasing; a second sample at the same time replaces the
  // first.
  void add(const cv::Point2d &centre, int64_t t);
  void clear() { samples_.clear(); }
  bool empty() const { return samples_.empty(); }
  // The velocity (px/s, or m/s for a course on the water) and its standard
  // error, from one fit; nothing before there are enough samples over
  // enough time.
  struct Velocity {
    cv::Point2d v;
    double sigma = 0.0;
  };
  std::optional<Velocity> velocity() const;

  static constexpr int64_t kWindow = 1'000'000'000;  // ns
  static constexpr size_t kMinSamples = 6;

 private:
  struct Sample {
    cv::Point2d p;
    int64_t t;
  };
  std::deque<Sample> samples_;
};

class HeadingFilter {
 public:
  // One frame, `dt` s after the last one. Returns the bow direction in
  // (-pi, pi] when it is known.
  std::optional<double> update(const HeadingCues &c, double dt);
  void reset();
  // Evidence for the direction held, -1..1 (for tests).
  double belief() const { return belief_; }

  // Above this much evidence the heading is reported; below -kFlip the
  // direction turns round.
  static constexpr double kReport = 0.3, kFlip = 0.25;

 private:
  bool started_ = false;
  double direction_ = 0.0;  // along the axis, not folded
  double belief_ = 0.0;
};

// The hull cue of a blob: `pixels` is the blob over `box` (CV_8UC1, 255 in
// it), `value` the frame's brightness over the same box (CV_8UC1), `dark`
// the value below which a pixel is the dark motor, `centre` and `axis` the
// blob's centroid (frame pixels) and axis. -1..1, + when the bow lies toward
// +axis; 0 for a blob too small to say.
double hull_cue(const cv::Mat &pixels, const cv::Mat &value, const cv::Rect &box, double dark,
                const cv::Point2d &centre, double axis);

}  // namespace usvpose
