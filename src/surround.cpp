#include "surround.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

namespace usvpose {

namespace {

constexpr int kBin = 4, kBins = 256 / kBin;
constexpr int kSectors = 8;

double inner_radius(double length) { return 0.6 * length + 2.0; }
double outer_radius(double length) { return length + 6.0; }

}  // namespace

void prepare_colour_tables() {
  uchar in[3] = {0, 0, 0}, out[3];
  cv::cvtColor(cv::Mat(1, 1, CV_8UC3, in), cv::Mat(1, 1, CV_8UC3, out), cv::COLOR_BGR2Lab);
}

Dominant dominant_colour(const cv::Mat &bgr) {
  CV_Assert(bgr.type() == CV_8UC3);
  Dominant d;
  if (bgr.empty()) return d;
  cv::Mat lab;
  cv::cvtColor(bgr, lab, cv::COLOR_BGR2Lab);
  // The peak of the a-b histogram, each bin counted with its neighbours (a
  // colour on a bin's edge is not split in two).
  cv::Mat hist = cv::Mat::zeros(kBins, kBins, CV_32S);
  for (int y = 0; y < lab.rows; ++y) {
    const cv::Vec3b *p = lab.ptr<cv::Vec3b>(y);
    for (int x = 0; x < lab.cols; ++x) hist.at<int>(p[x][1] / kBin, p[x][2] / kBin)++;
  }
  int best = -1;
  cv::Point peak;
  for (int a = 0; a < kBins; ++a)
    for (int b = 0; b < kBins; ++b) {
      int n = 0;
      for (int i = std::max(0, a - 1); i <= std::min(kBins - 1, a + 1); ++i)
        for (int j = std::max(0, b - 1); j <= std::min(kBins - 1, b + 1); ++j) n += hist.at<int>(i, j);
      if (n > best) {
        best = n;
        peak = cv::Point(a, b);
      }
    }
  // The mean of the samples near the peak, then the share within kLike.
  const cv::Vec2f centre((peak.x + 0.5f) * kBin, (peak.y + 0.5f) * kBin);
  double sa = 0, sb = 0;
  long n = 0;
  for (int y = 0; y < lab.rows; ++y) {
    const cv::Vec3b *p = lab.ptr<cv::Vec3b>(y);
    for (int x = 0; x < lab.cols; ++x)
      if (std::hypot(p[x][1] - centre[0], p[x][2] - centre[1]) <= 2.0 * kBin) {
        sa += p[x][1];
        sb += p[x][2];
        ++n;
      }
  }
  if (n == 0) return d;
  d.ab = cv::Vec2f(float(sa / n), float(sb / n));
  long like = 0;
  for (int y = 0; y < lab.rows; ++y) {
    const cv::Vec3b *p = lab.ptr<cv::Vec3b>(y);
    for (int x = 0; x < lab.cols; ++x)
      if (std::hypot(p[x][1] - d.ab[0], p[x][2] - d.ab[1]) <= kLike) ++like;
  }
  d.share = double(like) / double(lab.total());
  d.valid = true;
  return d;
}

cv::Rect surround_rect(const cv::Point2d &centre, double length) {
  const double r = outer_radius(length);
  const int x0 = int(std::floor(centre.x - r)), y0 = int(std::floor(centre.y - r));
  const int x1 = int(std::ceil(centre.x + r)), y1 = int(std::ceil(centre.y + r));
  return cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1);
}

int surround_step(double length, double breadth) {
  int step = int(outer_radius(length) / 16.0);
  // Across a thin blob's ring of its shape (0.4 breadth + 4 px wide), at
  // least three samples.
  if (breadth > 0.0 && breadth < length) step = std::min(step, int((0.4 * breadth + 4.0) / 3.0));
  return std::max(1, step);
}

Surround surround(const cv::Mat &bgr, const cv::Point &origin, const cv::Point2d &centre,
                  double length, const Dominant &d, const cv::Size2d &scale, double breadth,
                  double theta) {
  CV_Assert(bgr.type() == CV_8UC3 && scale.width >= 1.0 && scale.height >= 1.0);
  Surround s;
  if (!d.valid || bgr.empty()) return s;
  // The ring's box in the picture's pixels (frame pixel origin + floor(x *
  // scale) is the picture's pixel x, as cv::resize's nearest neighbour has it).
  const cv::Rect box = surround_rect(centre, length) - origin;
  const int x0 = std::max(0, int(std::floor(box.x / scale.width)));
  const int y0 = std::max(0, int(std::floor(box.y / scale.height)));
  const int x1 = std::min(bgr.cols, int(std::ceil((box.x + box.width) / scale.width)) + 1);
  const int y1 = std::min(bgr.rows, int(std::ceil((box.y + box.height) / scale.height)) + 1);
  if (x1 <= x0 || y1 <= y0) return s;
  // The ring follows the blob's shape: along its axis as far out as its
  // length says, across it as its breadth does (a circle when they are
  // one), so what lies right beside a long blob is looked at.
  if (!(breadth > 0.0) || breadth > length) breadth = length;
  const double a1 = inner_radius(length), a2 = outer_radius(length);
  const double b1 = inner_radius(breadth), b2 = outer_radius(breadth);
  const double cs = std::cos(theta), sn = std::sin(theta);
  std::vector<cv::Vec3b> picked;
  std::vector<uchar> sector;
  for (int y = y0; y < y1; ++y) {
    const cv::Vec3b *p = bgr.ptr<cv::Vec3b>(y);
    const double dy = origin.y + std::floor(y * scale.height) - centre.y;
    for (int x = x0; x < x1; ++x) {
      const double dx = origin.x + std::floor(x * scale.width) - centre.x;
      const double u = dx * cs + dy * sn, v = -dx * sn + dy * cs;  // along, across
      if ((u / a1) * (u / a1) + (v / b1) * (v / b1) < 1.0) continue;
      if ((u / a2) * (u / a2) + (v / b2) * (v / b2) > 1.0) continue;
      // Sectors of the ring's own shape: each an eighth of it around.
      const double at = std::atan2(v / b2, u / a2) + theta;
      const double turn = std::fmod(at + 3 * CV_PI, 2 * CV_PI);  // the image angle + pi, in [0, 2 pi)
      picked.push_back(p[x]);
      sector.push_back(uchar(std::min(kSectors - 1, int(turn / (2 * CV_PI) * kSectors))));
    }
  }
  if (picked.empty()) return s;
  // One conversion for all the samples.
  cv::Mat lab;
  cv::cvtColor(cv::Mat(1, int(picked.size()), CV_8UC3, picked.data()), lab, cv::COLOR_BGR2Lab);
  int total[kSectors] = {}, like[kSectors] = {};
  const cv::Vec3b *p = lab.ptr<cv::Vec3b>(0);
  for (size_t i = 0; i < picked.size(); ++i) {
    ++total[sector[i]];
    if (std::hypot(p[i][1] - d.ab[0], p[i][2] - d.ab[1]) <= kLike) ++like[sector[i]];
  }
  for (int k = 0; k < kSectors; ++k) {
    if (total[k] < 3) continue;
    ++s.seen;
    if (2 * like[k] >= total[k]) ++s.like;
  }
  return s;
}

}  // namespace usvpose
