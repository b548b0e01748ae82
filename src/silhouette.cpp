#include "silhouette.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "detection.h"

namespace usvpose {

namespace {

// Below the water by this many robust deviations of its luma, and at least
// by kMinDrop levels: the water's own troughs and ripples stay above it.
constexpr double kDeviations = 4.0;
constexpr double kMinDrop = 12.0;
constexpr int kMinPixels = 3;
constexpr double kMinLength = 4.0;

}  // namespace

std::optional<Silhouette> SilhouetteFinder::find(const FrameView &frame, const cv::Point2d &at,
                                                 double length) {
  if (!(length > 0.0) || length > kMaxLength || !std::isfinite(at.x) || !std::isfinite(at.y))
    return std::nullopt;
  const double half = 2.0 * length + 8.0;
  if (at.x + half < 0 || at.y + half < 0 || at.x - half >= frame.width || at.y - half >= frame.height)
    return std::nullopt;
  const cv::Rect square(int(std::floor(at.x - half)), int(std::floor(at.y - half)),
                        int(std::ceil(2 * half)) + 1, int(std::ceil(2 * half)) + 1);
  const cv::Rect part = square & cv::Rect(0, 0, frame.width, frame.height);
  if (part.width < 3 || part.height < 3) return std::nullopt;
  luma(frame, part, luma_);

  int hist[256] = {};
  for (int y = 0; y < luma_.rows; ++y) {
    const uchar *p = luma_.ptr<uchar>(y);
    for (int x = 0; x < luma_.cols; ++x) ++hist[p[x]];
  }
  double median, mad;
  median_mad(hist, long(luma_.total()), median, mad);
  const double below = median - std::max(kDeviations * 1.4826 * mad, kMinDrop);
  if (below <= 0.0) return std::nullopt;
  cv::compare(luma_, below, dark_, cv::CMP_LT);
  static const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3));
  cv::morphologyEx(dark_, dark_, cv::MORPH_CLOSE, kernel);
  const int n = cv::connectedComponentsWithStats(dark_, labels_, stats_, centroids_, 8, CV_32S);

  const double lo = std::max(kMinLength, length) / kShorter, hi = std::max(kMinLength, length) * kLonger;
  std::optional<Silhouette> best;
  double best_d = HUGE_VAL;
  for (int i = 1; i < n; ++i) {
    const int *s = stats_.ptr<int>(i);
    if (s[cv::CC_STAT_AREA] < kMinPixels) continue;
    if (s[cv::CC_STAT_LEFT] == 0 || s[cv::CC_STAT_TOP] == 0 ||
        s[cv::CC_STAT_LEFT] + s[cv::CC_STAT_WIDTH] == part.width ||
        s[cv::CC_STAT_TOP] + s[cv::CC_STAT_HEIGHT] == part.height)
      continue;
    const cv::Rect box(s[cv::CC_STAT_LEFT], s[cv::CC_STAT_TOP], s[cv::CC_STAT_WIDTH], s[cv::CC_STAT_HEIGHT]);
    const cv::Moments m = cv::moments(labels_(box) == i, true);
    if (m.m00 <= 0) continue;
    const Extents e = extents_of(m);
    if (e.length < lo || e.length > hi) continue;
    Silhouette sil;
    sil.length = e.length;
    sil.breadth = e.breadth;
    sil.theta = e.theta;
    sil.area = m.m00;
    sil.centre = cv::Point2d(part.x + box.x + m.m10 / m.m00, part.y + box.y + m.m01 / m.m00);
    const double d = std::hypot(sil.centre.x - at.x, sil.centre.y - at.y);
    if (d < best_d) {
      best_d = d;
      best = sil;
    }
  }
  return best;
}

}  // namespace usvpose
