#include "flow.h"

#include <algorithm>
#include <cmath>

#include <opencv2/calib3d.hpp>
#include <opencv2/video/tracking.hpp>

namespace usvpose {

namespace {

constexpr int kWindow = 11;  // Lucas-Kanade window, px
constexpr int kLevels = 2;   // pyramid levels above the frame's: up to ~20 px a frame
constexpr double kMaxShift = 20.0;  // px: what the pyramid can follow
constexpr double kAgree = 1.0;      // px from the transform: a point that moved with the rest

// Where the ring around a small blob is flat water, the surroundings are
// looked for farther out: rings each twice as far as the one before, out
// to this radius (px), the first whose points move as one giving the
// motion. A far buoy on calm water has the shore or a pier that far away.
constexpr double kFarthest = 160.0;

struct Ring {
  double inner, outer;
};

Ring ring_of(double length) {
  const double inner = 0.75 * length + 3.0;
  return {inner, std::max(inner + 6.0, 1.5 * length + 9.0)};
}

// The rings looked at, nearest first.
int rings_of(double length, Ring *rings, int max) {
  Ring r = ring_of(length);
  int n = 0;
  rings[n++] = r;
  while (n < max && r.outer < kFarthest) {
    r = {r.outer, std::min(kFarthest, 2.0 * r.outer)};
    rings[n++] = r;
  }
  return n;
}

constexpr int kMaxRings = 6;

// A long blob's patch is followed at 1/k of the frame's resolution, k the
// whole number of times its length holds this many px, at most kMaxScale:
// a 300 px boat's ring is 450 px out, and a pyramid of its whole patch at
// full resolution cost more than the rest of the frame's work. Its proof
// is 1.5 lengths, against which a pixel of the reduced patch is nothing;
// but reduced further, the flow's error grows with k (0.4-0.7 px of the
// frame at k = 4-7 on synthetic water in a review, about 0.1 px at k = 3),
// and the proof adds it up.
constexpr double kFlowLength = 100.0;
constexpr int kMaxScale = 3;

int scale_of(double length) { return std::clamp(int(length / kFlowLength), 1, kMaxScale); }

// The luma of `view` inside `r` (clipped to the frame), at 1/k.
void patch_luma(const FrameView &view, const cv::Rect &r, int k, cv::Mat &full, cv::Mat &out) {
  if (k == 1) {
    luma(view, r, out);
    return;
  }
  const cv::Rect part = r & cv::Rect(0, 0, view.width, view.height);
  if (part.width < k || part.height < k) {
    out.release();
    return;
  }
  const cv::Size small(part.width / k, part.height / k);
  // Whole k x k blocks from the patch's corner, as INTER_AREA averages them.
  const cv::Rect blocks(part.x, part.y, small.width * k, small.height * k);
  if (is_yuv(view.format) || view.format == PixelFormat::GRAY8) {
    cv::resize(view.planes[0](blocks), out, small, 0, 0, cv::INTER_AREA);
    return;
  }
  luma(view, blocks, full);
  cv::resize(full, out, small, 0, 0, cv::INTER_AREA);
}

cv::Rect patch_of(const cv::Point2d &centre, double length) {
  Ring rings[kMaxRings];
  const int n = rings_of(length, rings, kMaxRings);
  const double r = rings[n - 1].outer + kWindow + 4.0;
  return cv::Rect(int(std::floor(centre.x - r)), int(std::floor(centre.y - r)), int(std::ceil(2 * r)) + 1,
                  int(std::ceil(2 * r)) + 1);
}

}  // namespace

std::optional<cv::Point2d> BackgroundMotion::step(const FrameView &view, const cv::Point2d &centre,
                                                  double length) {
  std::optional<cv::Point2d> shift;
  const cv::Rect frame(0, 0, view.width, view.height);
  if (have_) {
    const int sc = scale_of(length_);
    // A reduced pixel q stands for the frame's pixels k q ... k q + k - 1:
    // its centre is k q + half.
    const double half = 0.5 * (sc - 1);
    patch_luma(view, rect_, sc, full_, cur_);
    const cv::Rect seen = rect_ & frame;
    if (!cur_.empty() && cur_.size() == prev_.size()) {
      // About 48 points on a grid over each ring, inside the patch, all
      // followed at once.
      Ring rings[kMaxRings];
      const int nr = rings_of(length_, rings, kMaxRings);
      from_.clear();
      int first[kMaxRings + 1];
      for (int k = 0; k < nr; ++k) {
        first[k] = int(from_.size());
        const Ring &ring = rings[k];
        const double area = CV_PI * (ring.outer * ring.outer - ring.inner * ring.inner);
        const double step = std::max(1.0, std::sqrt(area / 48.0));
        for (double y = -ring.outer; y <= ring.outer; y += step)
          for (double x = -ring.outer; x <= ring.outer; x += step) {
            const double r = std::hypot(x, y);
            if (r < ring.inner || r > ring.outer) continue;
            const float px = float((centre_.x + x - seen.x - half) / sc),
                        py = float((centre_.y + y - seen.y - half) / sc);
            const float edge = kWindow / 2 + 1;
            if (px < edge || py < edge || px > cur_.cols - 1 - edge || py > cur_.rows - 1 - edge) continue;
            from_.emplace_back(px, py);
          }
      }
      first[nr] = int(from_.size());
      if (!from_.empty())
        cv::calcOpticalFlowPyrLK(prev_, cur_, from_, to_, status_, err_, cv::Size(kWindow, kWindow), kLevels,
                                 cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 10, 0.03));
      for (int k = 0; k < nr && !shift; ++k) {
        const int all = first[k + 1] - first[k];
        if (all < kMinPoints) continue;
        good_from_.clear();
        good_to_.clear();
        for (int i = first[k]; i < first[k + 1]; ++i) {
          if (!status_[i]) continue;
          good_from_.push_back(from_[i]);
          good_to_.push_back(to_[i]);
        }
        if (int(good_from_.size()) < kMinPoints || 3 * int(good_from_.size()) < all) continue;
        // The surroundings move as one picture, or not at all: a shift,
        // turn and change of scale (a drone that flies, yaws or climbs;
        // close up, the ring's near and far sides move apart) that at
        // least half of the ring's points follow within kAgree px. Water
        // whose ripples change from one frame to the next gives shifts
        // all over. The surroundings' motion is that transform's at the
        // blob's centre.
        const cv::Mat m = cv::estimateAffinePartial2D(good_from_, good_to_, inliers_, cv::RANSAC,
                                                      kAgree / sc, 500, 0.99, 10);
        const int agree = cv::countNonZero(inliers_);
        if (m.empty() || agree < kMinPoints || 2 * agree < all) continue;
        const double cx = (centre_.x - seen.x - half) / sc, cy = (centre_.y - seen.y - half) / sc;
        const cv::Point2d d(sc * (m.at<double>(0, 0) * cx + m.at<double>(0, 1) * cy + m.at<double>(0, 2) - cx),
                            sc * (m.at<double>(1, 0) * cx + m.at<double>(1, 1) * cy + m.at<double>(1, 2) - cy));
        if (std::hypot(d.x, d.y) <= kMaxShift) shift = d;
      }
    }
  }
  rect_ = patch_of(centre, length);
  patch_luma(view, rect_, scale_of(length), full_, prev_);
  centre_ = centre;
  length_ = length;
  have_ = !prev_.empty();
  return shift;
}

}  // namespace usvpose
