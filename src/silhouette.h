// A hull by its silhouette: the blob darker than the water around a point of
// the picture. A small or backlit hull loses its colour before its shape:
// against a low sun it is a dark shape on bright water, and a codec at a
// drone link's bitrate drops the chroma of a hull a few pixels long in some
// frames and not in others. The hybrid tracker uses it only to carry what
// colour has found over frames without colour (tracker.h); it never takes a
// blob by its silhouette alone, since any dark thing on the water has one.
#pragma once

#include <optional>

#include <opencv2/core.hpp>

#include "frame.h"

namespace usvpose {

struct Silhouette {
  cv::Point2d centre;   // centroid of its pixels, frame pixels
  double length = 0.0;  // extent along the major axis (4 sigma of the moments, as Candidate's)
  double breadth = 0.0;
  double theta = 0.0;   // axis, (-pi/2, pi/2]
  double area = 0.0;    // pixels
};

class SilhouetteFinder {
 public:
  // Hulls at most this long (px) are looked for: a longer one keeps its
  // colour.
  static constexpr double kMaxLength = 64.0;
  // How much shorter or longer than `length` a silhouette may be: longer
  // by more, since the colour may show on a part of the hull only (against
  // a low sun, the lit side of its bow).
  static constexpr double kShorter = 1.6, kLonger = 3.0;

  // The blob darker than the water in the square around `at` whose half
  // side is twice `length` and 8 px: the pixels of the square's luma more
  // than four robust deviations (and at least 12 levels) below its median,
  // closed 3x3, each 8-connected part of at least 3 pixels whose length is
  // between `length` / kShorter and `length` x kLonger (`length` taken as 4
  // px at least); of those the nearest to `at`. A part touching the
  // square's sides is not a blob on the water (a shadow, the shore, a hull
  // the frame cuts; the square is clipped to the frame) and is left out.
  // Nothing when there is no such part, when `length` is above kMaxLength
  // or when less than 3 x 3 px of the square is in the frame.
  std::optional<Silhouette> find(const FrameView &frame, const cv::Point2d &at, double length);

 private:
  cv::Mat luma_, dark_, labels_, stats_, centroids_;
};

}  // namespace usvpose
