// How the picture moves around a blob from one frame to the next. A drone
// that flies or turns moves everything in the picture: a roof on the shore
// or a buoy then moves as much as a boat does, but only the boat moves
// against what lies around it.
#pragma once

#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "frame.h"

namespace usvpose {

class BackgroundMotion {
 public:
  // Forgets the last frame (a new track, a frame without the blob).
  void clear() { have_ = false; }
  // The blob measured at `centre`, `length` px long, in `view`: how far the
  // ring around it (from 0.75 length + 3 px out to 1.5 length + 9, at least
  // 6 px wide) moved since the last call (px, frame coordinates), measured
  // by pyramidal Lucas-Kanade on the luma. Where too few of the ring's
  // points could be followed (flat water, the frame's edge), or they do not
  // move together (half of all the ring's points within 1 px of one shift,
  // turn and scale, cv::estimateAffinePartial2D with RANSAC; water whose
  // ripples change from frame to frame) or further than 20 px, the rings
  // beyond it are tried in turn, each twice as far out as the one before,
  // out to 160 px from the blob: a far buoy on calm water has the shore or
  // a pier farther out. Nothing on the first call after clear() or where no
  // ring gives a motion. The shift is that motion's at the blob's centre.
  // A blob 200 px long or more is followed at 1/k of the resolution, k the
  // whole number of times 100 px goes into its length, at most 3
  // (INTER_AREA).
  std::optional<cv::Point2d> step(const FrameView &view, const cv::Point2d &centre, double length);
  // Where the blob was in the last call since clear(), if any.
  std::optional<cv::Point2d> last_centre() const {
    return have_ ? std::optional<cv::Point2d>(centre_) : std::nullopt;
  }

  static constexpr int kMinPoints = 8;  // followed points a shift needs

 private:
  bool have_ = false;
  cv::Rect rect_;       // the last frame's patch, frame pixels
  cv::Point2d centre_;  // the blob there
  double length_ = 0.0;
  cv::Mat prev_, cur_, full_;  // the patch's luma (at reduced size for a long blob)
  std::vector<cv::Point2f> from_, to_;
  std::vector<uchar> status_;
  std::vector<float> err_;
  std::vector<cv::Point2f> good_from_, good_to_;
  std::vector<uchar> inliers_;
};

}  // namespace usvpose
