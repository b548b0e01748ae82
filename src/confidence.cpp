#include "confidence.h"

#include <algorithm>
#include <cmath>

namespace usvpose {

void HueModel::clear() {
  std::fill(std::begin(bins_), std::end(bins_), 0.0);
  total_ = 0.0;
}

void HueModel::learn(const cv::Mat &hsv, const cv::Mat &mask, double rate) {
  double fresh[kBins] = {};
  double n = 0;
  for (int y = 0; y < mask.rows; ++y) {
    const uchar *m = mask.ptr<uchar>(y);
    const cv::Vec3b *p = hsv.ptr<cv::Vec3b>(y);
    for (int x = 0; x < mask.cols; ++x)
      if (m[x]) {
        // Half a vote to each neighbouring bin (hue wraps through 0): a
        // model learned from a few pixels of a small hull is not so sure of
        // their hue that the next frame's, a bin over, do not fit it.
        const int b = std::min(kBins - 1, p[x][0] * kBins / 180);
        fresh[b] += 1;
        fresh[(b + 1) % kBins] += 0.5;
        fresh[(b + kBins - 1) % kBins] += 0.5;
        n += 2;
      }
  }
  if (n <= 0) return;
  rate = empty() ? 1.0 : std::clamp(rate, 0.0, 1.0);
  total_ = 0;
  for (int i = 0; i < kBins; ++i) {
    bins_[i] = (1 - rate) * bins_[i] + rate * fresh[i] / n;
    total_ += bins_[i];
  }
}

double HueModel::fit(const cv::Mat &hsv, const cv::Mat &mask) const {
  if (empty()) return 0.0;
  const double peak = *std::max_element(std::begin(bins_), std::end(bins_));
  double sum = 0, n = 0;
  for (int y = 0; y < mask.rows; ++y) {
    const uchar *m = mask.ptr<uchar>(y);
    const cv::Vec3b *p = hsv.ptr<cv::Vec3b>(y);
    for (int x = 0; x < mask.cols; ++x)
      if (m[x]) {
        const double b = bins_[std::min(kBins - 1, p[x][0] * kBins / 180)] / peak;
        sum += b >= 0.1 ? std::min(1.0, 2.0 * b) : 0.0;
        n += 1;
      }
  }
  return n > 0 ? sum / n : 0.0;
}

double confidence(const Evidence &e) {
  // Each factor is 1 for evidence that fits and falls toward 0 as it stops
  // fitting; the geometric mean keeps one bad factor from being outvoted.
  const double colour = std::clamp(e.colour, 0.0, 1.0);
  const double look = std::clamp(e.appearance, 0.0, 1.0);
  const double where = std::exp(-std::max(0.0, e.distance2) / 18.0);
  const double lr = std::log(std::max(1e-3, e.size_ratio));
  const double size = std::exp(-lr * lr / (2 * 0.35 * 0.35));
  const double age = std::min(1.0, 0.55 + 0.15 * e.confirmed);
  const double motion = 0.45 + 0.55 * std::clamp(e.moved, 0.0, 1.0);
  double c = std::pow(colour * look * where * size, 0.25) * age * motion;
  if (e.ambiguous) c *= 0.7;
  // In clutter a match by chance is likelier: each rival in the gate counts.
  c /= 1.0 + 0.4 * std::max(0, e.rivals);
  return std::clamp(c, 0.0, 1.0);
}

}  // namespace usvpose
