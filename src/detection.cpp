#include "detection.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "pose.h"

namespace usvpose {

namespace {

// Paint is saturated even in shade; a specular glint or foam tinted by the
// sky or a cast is not, whatever its chroma. Not a per-scene threshold but
// the difference between a pigment and a reflection.
constexpr int kPaintSaturation = 80;

// The median and the median absolute deviation of 8-bit samples.
void median_mad(const std::vector<int> &hist, long n, double &median, double &mad) {
  median = mad = 0.0;
  if (n <= 0) return;
  long acc = 0;
  int m = 0;
  for (; m < 256; ++m) {
    acc += hist[m];
    if (2 * acc >= n) break;
  }
  median = m;
  std::vector<int> dev(256, 0);
  for (int v = 0; v < 256; ++v) dev[std::abs(v - m)] += hist[v];
  acc = 0;
  int d = 0;
  for (; d < 256; ++d) {
    acc += dev[d];
    if (2 * acc >= n) break;
  }
  mad = d;
}

}  // namespace

ColourGate measure_gate(const cv::Mat &bgr, const Settings &s, int step) {
  CV_Assert(bgr.type() == CV_8UC3);
  step = std::max(1, step);
  // Grey world over the pixels that carry colour: not the clipped sun or
  // glitter, not the black of a shadow.
  double sum[3] = {0, 0, 0};
  long used = 0;
  for (int y = step / 2; y < bgr.rows; y += step) {
    const cv::Vec3b *row = bgr.ptr<cv::Vec3b>(y);
    for (int x = step / 2; x < bgr.cols; x += step) {
      const cv::Vec3b &p = row[x];
      const int mx = std::max({p[0], p[1], p[2]});
      if (mx >= 250 || mx < 8) continue;
      sum[0] += p[0];
      sum[1] += p[1];
      sum[2] += p[2];
      ++used;
    }
  }
  ColourGate g;
  if (used > 0) {
    const double grey = (sum[0] + sum[1] + sum[2]) / 3.0;
    for (int c = 0; c < 3; ++c)
      g.gains[c] = sum[c] > 0 ? std::clamp(grey / sum[c], 0.67, 1.5) : 1.0;
  }
  // Chroma and value of the balanced scene: a hue is only trusted well above
  // the chroma noise of the scene, and of the scene's pixels of the prior's
  // hue (brown water, a cast); the lower of the two, so that neither a
  // colourful scene nor a large hull in view raises the gate above the hull.
  std::vector<int> chroma(256, 0), prior(256, 0), value(256, 0);
  long n = 0, n_prior = 0;
  for (int y = step / 2; y < bgr.rows; y += step) {
    const cv::Vec3b *row = bgr.ptr<cv::Vec3b>(y);
    for (int x = step / 2; x < bgr.cols; x += step) {
      const cv::Vec3b &p = row[x];
      int c[3];
      for (int k = 0; k < 3; ++k) c[k] = std::min(255, int(p[k] * g.gains[k] + 0.5));
      const int mx = std::max({c[0], c[1], c[2]}), mn = std::min({c[0], c[1], c[2]});
      chroma[mx - mn]++;
      value[mx]++;
      ++n;
      if (mx > mn) {
        // OpenCV's 8-bit hue of the balanced pixel
        double h;
        if (mx == c[2]) h = 30.0 * (c[1] - c[0]) / (mx - mn);
        else if (mx == c[1]) h = 60.0 + 30.0 * (c[0] - c[2]) / (mx - mn);
        else h = 120.0 + 30.0 * (c[2] - c[1]) / (mx - mn);
        if (h < 0) h += 180.0;
        if (hue_in_prior(int(std::lround(h)) % 180, s)) {
          prior[mx - mn]++;
          ++n_prior;
        }
      }
    }
  }
  double cm, cmad, vm, vmad;
  median_mad(chroma, n, cm, cmad);
  median_mad(value, n, vm, vmad);
  g.chroma_min = std::clamp(cm + 4.0 * 1.4826 * cmad, 20.0, 90.0);
  if (n_prior >= 50) {
    double pm, pmad;
    median_mad(prior, n_prior, pm, pmad);
    g.chroma_min = std::min(g.chroma_min, std::clamp(pm + 4.0 * 1.4826 * pmad, 20.0, 90.0));
  }
  g.value_min = std::max(35.0, 0.15 * vm);
  g.dark_max = std::max(8.0, 0.3 * vm);
  return g;
}

bool hue_in_prior(int hue, const Settings &s) {
  if (s.hue_min <= s.hue_max) return hue >= s.hue_min && hue <= s.hue_max;
  return hue >= s.hue_min || hue <= s.hue_max;
}

void hull_pixels(const cv::Mat &bgr, const ColourGate &gate, const Settings &s, cv::Mat &hsv,
                 cv::Mat &mask) {
  CV_Assert(bgr.type() == CV_8UC3);
  cv::multiply(bgr, gate.gains, hsv);  // balanced BGR, in place of the HSV below
  cv::cvtColor(hsv, hsv, cv::COLOR_BGR2HSV);
  mask.create(bgr.size(), CV_8UC1);
  bool in_prior[256];
  for (int h = 0; h < 256; ++h) in_prior[h] = h < 180 && hue_in_prior(h, s);
  const double weak_chroma = 0.5 * gate.chroma_min;
  for (int y = 0; y < hsv.rows; ++y) {
    const cv::Vec3b *p = hsv.ptr<cv::Vec3b>(y);
    uchar *m = mask.ptr<uchar>(y);
    for (int x = 0; x < hsv.cols; ++x) {
      const int chroma = p[x][1] * p[x][2] / 255;
      const bool hue = in_prior[p[x][0]];
      if (hue && chroma >= gate.chroma_min && p[x][2] >= gate.value_min && p[x][1] >= kPaintSaturation)
        m[x] = kStrong;
      else if ((hue && chroma >= weak_chroma) || p[x][2] < gate.dark_max)
        m[x] = kWeak;
      else
        m[x] = 0;
    }
  }
}

double max_boat_length(const cv::Size &frame) { return std::hypot(frame.width, frame.height) / 3.0; }

namespace {

// `blob` (CV_8UC1, 255 = in it) with the pixels it encloses added, into
// `out`: the hull's white or black deck patches and the cockpit are part of
// the boat though they are not hull colour, and leaving them out moves the
// centroid away from them. `scratch` is reused.
void fill_holes(const cv::Mat &blob, cv::Mat &scratch, cv::Mat &out) {
  // Background reachable from outside the box is not a hole: flood it from
  // a one-pixel frame around the blob; what the flood did not reach is in.
  scratch.create(blob.rows + 2, blob.cols + 2, CV_8UC1);
  scratch.setTo(0);
  const cv::Rect inside(1, 1, blob.cols, blob.rows);
  blob.copyTo(scratch(inside));
  cv::floodFill(scratch, cv::Point(0, 0), cv::Scalar(128), nullptr, cv::Scalar(0), cv::Scalar(0), 4);
  cv::compare(scratch(inside), 128, out, cv::CMP_NE);
}

}  // namespace

std::vector<Candidate> find_candidates(const cv::Mat &mask, const cv::Mat &hsv,
                                       const ColourGate &gate, double min_area, cv::Mat &closed,
                                       cv::Mat &labels) {
  static const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3));
  cv::compare(mask, kStrong, closed, cv::CMP_EQ);
  cv::morphologyEx(closed, closed, cv::MORPH_CLOSE, kernel);
  cv::Mat stats, centroids;
  const int n = cv::connectedComponentsWithStats(closed, labels, stats, centroids, 8, CV_32S);
  const double longest = max_boat_length(mask.size());
  const cv::Rect frame(0, 0, mask.cols, mask.rows);

  // The largest blobs first, at most a few hundred: a frame full of red
  // specks (sun glitter through a cast) must not cost a moment fit each, but
  // a shore full of red roofs must not crowd out a small boat either.
  std::vector<int> order;
  for (int i = 1; i < n; ++i)
    if (stats.at<int>(i, cv::CC_STAT_AREA) >= min_area) order.push_back(i);
  constexpr size_t kMaxBlobs = 400;
  if (order.size() > kMaxBlobs) {
    std::partial_sort(order.begin(), order.begin() + kMaxBlobs, order.end(), [&](int a, int b) {
      return stats.at<int>(a, cv::CC_STAT_AREA) > stats.at<int>(b, cv::CC_STAT_AREA);
    });
    order.resize(kMaxBlobs);
  }

  std::vector<Candidate> out;
  cv::Mat region, parts, holes, filled;
  for (int i : order) {
    Candidate c;
    const cv::Rect core(stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP),
                        stats.at<int>(i, cv::CC_STAT_WIDTH), stats.at<int>(i, cv::CC_STAT_HEIGHT));
    // The hull around the strong core: weak pixels (its shaded side, the
    // motor) connected to the core, no farther out than a quarter of its
    // size, so that a dark wake or shadow does not become part of the boat.
    const int grow = std::max(2, int(std::lround(0.25 * std::max(core.width, core.height))));
    const cv::Rect reach = cv::Rect(core.x - grow, core.y - grow, core.width + 2 * grow,
                                    core.height + 2 * grow) & frame;
    const cv::Mat seed = labels(reach) == i;
    region = seed | (mask(reach) == kWeak);
    const int np = cv::connectedComponents(region, parts, 8, CV_32S);
    std::vector<char> keep(np, 0);
    for (int y = 0; y < reach.height; ++y) {
      const uchar *sd = seed.ptr<uchar>(y);
      const int *pp = parts.ptr<int>(y);
      for (int x = 0; x < reach.width; ++x)
        if (sd[x]) keep[pp[x]] = 1;
    }
    for (int y = 0; y < reach.height; ++y) {
      uchar *r = region.ptr<uchar>(y);
      const int *pp = parts.ptr<int>(y);
      for (int x = 0; x < reach.width; ++x) r[x] = keep[pp[x]] && pp[x] ? 255 : 0;
    }
    const cv::Rect inner = cv::boundingRect(region);
    c.box = inner + reach.tl();
    c.pixels = region(inner).clone();
    c.strong = stats.at<int>(i, cv::CC_STAT_AREA);
    const cv::Mat &blob = c.pixels;
    const cv::Moments m = cv::moments(blob, true);
    if (m.m00 <= 0) continue;
    c.area = m.m00;
    // The centre is the whole boat's, the pixels it encloses included; the
    // rest describes the hull colour's own pixels.
    fill_holes(blob, holes, filled);
    const cv::Moments mf = cv::moments(filled, true);
    c.centre = cv::Point2d(c.box.x + mf.m10 / mf.m00, c.box.y + mf.m01 / mf.m00);
    // Axis and extents of the second moments (a filled ellipse of semi-axes
    // a, b has variances a^2/4, b^2/4 along them). A single pixel has
    // variance 1/12 per axis.
    const double mu20 = m.mu20 / m.m00 + 1.0 / 12, mu02 = m.mu02 / m.m00 + 1.0 / 12,
                 mu11 = m.mu11 / m.m00;
    const double common = std::sqrt(std::max(0.0, 0.25 * (mu20 - mu02) * (mu20 - mu02) + mu11 * mu11));
    const double l1 = 0.5 * (mu20 + mu02) + common, l2 = std::max(1e-6, 0.5 * (mu20 + mu02) - common);
    c.length = 4.0 * std::sqrt(l1);
    c.breadth = 4.0 * std::sqrt(l2);
    c.theta = fold_axis(0.5 * std::atan2(2.0 * mu11, mu20 - mu02));

    double chroma_sum = 0.0;
    int chroma_n = 0;
    for (int y = 0; y < c.box.height; ++y) {
      const uchar *b = blob.ptr<uchar>(y);
      const uchar *mk = mask.ptr<uchar>(c.box.y + y) + c.box.x;
      const cv::Vec3b *p = hsv.ptr<cv::Vec3b>(c.box.y + y) + c.box.x;
      for (int x = 0; x < c.box.width; ++x)
        if (b[x] && mk[x] == kStrong) {
          chroma_sum += p[x][1] * p[x][2] / 255.0;
          ++chroma_n;
        }
    }
    c.chroma = chroma_n ? chroma_sum / chroma_n / std::max(1.0, gate.chroma_min) : 0.0;

    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(blob.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE, c.box.tl());
    size_t best = 0;
    for (size_t k = 1; k < contours.size(); ++k)
      if (contours[k].size() > contours[best].size()) best = k;
    if (!contours.empty()) c.outline = std::move(contours[best]);

    // How boat-like on its own: strong hull colour, an elongated hull (a
    // round blob can still be a boat seen end-on or far away), a size a boat
    // can have in this frame.
    const double colour = 1.0 - std::exp(-1.5 * std::max(0.0, c.chroma - 0.6));
    const double elong = c.length / std::max(1.0, c.breadth);
    const double shape = 0.6 + 0.4 * std::min(1.0, std::max(0.0, elong - 1.0) / 1.5);
    const double size = c.length > longest ? 0.0 : (c.strong < 2 * min_area ? 0.6 : 1.0);
    c.appearance = colour * shape * size;
    out.push_back(std::move(c));
  }
  std::sort(out.begin(), out.end(),
            [](const Candidate &a, const Candidate &b) { return a.appearance > b.appearance; });
  return out;
}

}  // namespace usvpose
