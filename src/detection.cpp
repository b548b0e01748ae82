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

// Below the gate's value floor a hue is not trusted on its own, but next to
// a hull's strong pixels a pixel of the prior's hue and paint's saturation
// is its side in shade: weak hull colour down to this chroma, where an 8-bit
// pixel's hue is still within a few units (a hull's shaded side at value 28
// and chroma 9 under a dusk sky, which half the gate's chroma leaves out).
constexpr int kShadedChroma = 6;

// A BGR pixel's 8-bit HSV saturation, 255 (max - min) / max (truncated; 0
// for black). The strong pixels' floor applies to the pixel as it came too:
// the white balance of a blue-green scene (red gain up to 1.5) tints white
// foam and glitter pink enough to pass it (a wake's foam reaches 93 after
// the balance, 34 before), paint is saturated either way.
inline int saturation_of(const uchar *bgr) {
  const int mx = std::max({bgr[0], bgr[1], bgr[2]}), mn = std::min({bgr[0], bgr[1], bgr[2]});
  return mx ? 255 * (mx - mn) / mx : 0;
}

// How far (hue units) a weak hull pixel's hue as it came may lie outside the
// prior: a shaded hull under a colour cast stays near its hue; water or foam
// the balance tints red (a blue-green sea's red gain of 1.5 makes teal foam,
// hue 90-99, red) does not.
constexpr int kRawHueMargin = 30;

}  // namespace

// The first 8-bit value at which `hist` (256 bins holding `n` samples in
// all) has gathered a `1/parts` share of them: its median for 2.
int quantile(const int *hist, long n, int parts) {
  long acc = 0;
  int v = 0;
  for (; v < 255; ++v) {
    acc += hist[v];
    if (parts * acc >= n) break;
  }
  return v;
}

// The median and the median absolute deviation of 8-bit samples.
void median_mad(const int *hist, long n, double &median, double &mad) {
  median = mad = 0.0;
  if (n <= 0) return;
  const int m = quantile(hist, n, 2);
  median = m;
  int dev[256] = {};
  for (int v = 0; v < 256; ++v) dev[std::abs(v - m)] += hist[v];
  mad = quantile(dev, n, 2);
}

Extents extents_of(const cv::Moments &m) {
  // A filled ellipse of semi-axes a, b has variances a^2/4, b^2/4 along
  // them; a single pixel has variance 1/12 per axis.
  const double mu20 = m.mu20 / m.m00 + 1.0 / 12, mu02 = m.mu02 / m.m00 + 1.0 / 12, mu11 = m.mu11 / m.m00;
  const double common = std::sqrt(std::max(0.0, 0.25 * (mu20 - mu02) * (mu20 - mu02) + mu11 * mu11));
  const double l1 = 0.5 * (mu20 + mu02) + common, l2 = std::max(1e-6, 0.5 * (mu20 + mu02) - common);
  return {4.0 * std::sqrt(l1), 4.0 * std::sqrt(l2), fold_axis(0.5 * std::atan2(2.0 * mu11, mu20 - mu02))};
}

std::array<bool, 3> thirds_reached(const Settings &s) {
  // rounded_hue()'s thirds: blue 90-150, green 30-90, red 0-30 and 150-180.
  auto reaches = [&](int from, int to) {
    for (int h = from; h <= to; ++h)
      if (hue_in_prior(h % 180, s)) return true;
    return false;
  };
  return {reaches(90, 150), reaches(30, 90), reaches(0, 30) || reaches(150, 180)};
}

ColourGate measure_gate(const cv::Mat &bgr, const Settings &s) {
  CV_Assert(bgr.type() == CV_8UC3);
  // Grey world over the pixels that carry colour: not the clipped sun or
  // glitter, not the black of a shadow.
  double sum[3] = {0, 0, 0};
  long used = 0;
  for (int y = 0; y < bgr.rows; ++y) {
    const cv::Vec3b *row = bgr.ptr<cv::Vec3b>(y);
    for (int x = 0; x < bgr.cols; ++x) {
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
  int chroma[256] = {}, prior[256] = {}, value[256] = {};
  long n = 0, n_prior = 0;
  bool in_prior[181];
  for (int h = 0; h <= 180; ++h) in_prior[h] = hue_in_prior(h % 180, s);
  // The balanced value of each code value, channel by channel (the pixel's
  // own arithmetic, once per value), and the hue's thirds the prior
  // reaches into: only there is a pixel's hue worked out.
  int balanced[3][256];
  for (int k = 0; k < 3; ++k)
    for (int v = 0; v < 256; ++v) balanced[k][v] = std::min(255, int(v * g.gains[k] + 0.5));
  const std::array<bool, 3> third = thirds_reached(s);
  for (int y = 0; y < bgr.rows; ++y) {
    const cv::Vec3b *row = bgr.ptr<cv::Vec3b>(y);
    for (int x = 0; x < bgr.cols; ++x) {
      const cv::Vec3b &p = row[x];
      const int b = balanced[0][p[0]], gr = balanced[1][p[1]], r = balanced[2][p[2]];
      const int mx = std::max({b, gr, r}), mn = std::min({b, gr, r}), d = mx - mn;
      chroma[d]++;
      value[mx]++;
      ++n;
      if (d == 0 || !third[mx == r ? 2 : mx == gr ? 1 : 0]) continue;
      if (in_prior[rounded_hue(b, gr, r)]) {
        prior[d]++;
        ++n_prior;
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

void white_balance(const cv::Mat &bgr, const cv::Scalar &gains, cv::Mat &out) {
  // cv::multiply's own arithmetic on every code value, then a table look-up:
  // the same result at a fraction of the cost.
  CV_Assert(bgr.type() == CV_8UC3);
  uchar ramp_data[256 * 3], table_data[256 * 3];
  cv::Mat ramp(1, 256, CV_8UC3, ramp_data), table(1, 256, CV_8UC3, table_data);
  for (int v = 0; v < 256; ++v) ramp.at<cv::Vec3b>(v) = cv::Vec3b(uchar(v), uchar(v), uchar(v));
  cv::multiply(ramp, gains, table);
  uchar lut[3][256];
  for (int v = 0; v < 256; ++v)
    for (int c = 0; c < 3; ++c) lut[c][v] = table_data[3 * v + c];
  out.create(bgr.size(), CV_8UC3);
  // (cv::LUT with a three-channel table goes pixel by pixel, slower than
  // cv::multiply; three plain look-ups are not.)
  for (int y = 0; y < bgr.rows; ++y) {
    const uchar *p = bgr.ptr<uchar>(y);
    uchar *q = out.ptr<uchar>(y);
    for (int x = 0; x < 3 * bgr.cols; x += 3) {
      q[x] = lut[0][p[x]];
      q[x + 1] = lut[1][p[x + 1]];
      q[x + 2] = lut[2][p[x + 2]];
    }
  }
}

bool hue_in_prior(int hue, const Settings &s) {
  if (s.hue_min <= s.hue_max) return hue >= s.hue_min && hue <= s.hue_max;
  return hue >= s.hue_min || hue <= s.hue_max;
}

void hull_pixels(const cv::Mat &bgr, const ColourGate &gate, const Settings &s, cv::Mat &hsv,
                 cv::Mat &mask, cv::Mat &balanced) {
  CV_Assert(bgr.type() == CV_8UC3);
  // (Converted in place, cv::cvtColor would copy its source first.)
  cv::Mat white = grown(balanced, bgr.size(), CV_8UC3);
  white_balance(bgr, gate.gains, white);
  cv::cvtColor(white, hsv, cv::COLOR_BGR2HSV);
  mask.create(bgr.size(), CV_8UC1);
  uchar in_prior[256], near_prior[181];
  for (int h = 0; h < 256; ++h) in_prior[h] = h < 180 && hue_in_prior(h, s);
  Settings wide = s;
  wide.hue_min = (s.hue_min - kRawHueMargin + 180) % 180;
  wide.hue_max = (s.hue_max + kRawHueMargin) % 180;
  const bool all = (s.hue_max - s.hue_min + 360) % 180 + 2 * kRawHueMargin >= 179;
  for (int h = 0; h <= 180; ++h) near_prior[h] = all || hue_in_prior(h % 180, wide);
  // The tests in integers: chroma = S*V/255 (truncated) >= c, for a real c,
  // is S*V >= 255*ceil(c); V >= v is V >= ceil(v), V < d is V < ceil(d).
  const int strong_sv = 255 * int(std::ceil(gate.chroma_min));
  const int weak_sv = 255 * int(std::ceil(0.5 * gate.chroma_min));
  const int value_min = int(std::ceil(gate.value_min)), dark = int(std::ceil(gate.dark_max));
  const int shaded_sv = 255 * kShadedChroma;
  auto raw_near = [&](const uchar *q) {
    const int h = rounded_hue(q[0], q[1], q[2]);
    return h >= 0 && near_prior[h];
  };
  for (int y = 0; y < hsv.rows; ++y) {
    const uchar *p = hsv.ptr<uchar>(y);
    const uchar *raw = bgr.ptr<uchar>(y);
    uchar *m = mask.ptr<uchar>(y);
    for (int x = 0; x < hsv.cols; ++x, p += 3, raw += 3) {
      const int sv = p[1] * p[2];
      const bool hue = in_prior[p[0]];
      // Paint's saturation after the balance and as it came (tested last).
      const auto painted = [&] { return p[1] >= kPaintSaturation && saturation_of(raw) >= kPaintSaturation; };
      if (hue && sv >= strong_sv && p[2] >= value_min && painted())
        m[x] = kStrong;
      else if ((hue && raw_near(raw) &&
                ((sv >= weak_sv && p[1] >= kPaintSaturation / 2) ||
                 (p[2] < value_min && sv >= shaded_sv && painted()))) ||
               p[2] < dark)
        m[x] = kWeak;
      else
        m[x] = 0;
    }
  }
}

double max_boat_length(const cv::Size &frame) { return std::hypot(frame.width, frame.height) / 3.0; }

double appearance_of(const Candidate &c, double longest, double min_area) {
  // A round blob can still be a boat seen end-on or far away.
  const double colour = 1.0 - std::exp(-1.5 * std::max(0.0, c.chroma - 0.6));
  const double elong = c.length / std::max(1.0, c.breadth);
  const double shape = 0.6 + 0.4 * std::min(1.0, std::max(0.0, elong - 1.0) / 1.5);
  const double size = c.length > longest ? 0.0 : (c.strong < 2 * min_area ? 0.6 : 1.0);
  return colour * shape * size;
}

namespace {

// Pixels the closing reads beyond a pixel (3x3 dilation, then erosion), plus
// one so that nothing outside can join a core: a core this far inside its
// window is the whole frame's.
constexpr int kClosingReach = 3;
// The coarse look's tiles (frame pixels), and the margin a tile's window
// gets: a small hull's reach (its weak pixels, the zone of a core of the
// same boat: 2 x 2 + 6 px for the smallest growth) and the closing.
constexpr int kTile = 32, kTileMargin = 10;
// A tracking window at least this large (px) is looked at coarsely first,
// as a search looks at the frame: a close boat's window is mostly water,
// and at full resolution it cost as much as a search.
constexpr int kCoarseNear = 256 * 256;
// Frames a tracking window is worked out as it is after its coarse look
// marked half of it or more.
constexpr int kCoarseRest = 8;

cv::Rect grow_rect(const cv::Rect &r, int by) {
  return cv::Rect(r.x - by, r.y - by, r.width + 2 * by, r.height + 2 * by);
}

// `r` shrunk by `by` on each side that is not on a side of `edges` (the
// frame's extent).
cv::Rect inside_of(const cv::Rect &r, const cv::Rect &edges, int by) {
  const int l = r.x > edges.x ? by : 0, t = r.y > edges.y ? by : 0;
  const int rr = r.x + r.width < edges.x + edges.width ? by : 0;
  const int b = r.y + r.height < edges.y + edges.height ? by : 0;
  return cv::Rect(r.x + l, r.y + t, std::max(0, r.width - l - rr), std::max(0, r.height - t - b));
}

// `r` shrunk by `by` on each side that is not on the frame's edge.
cv::Rect inside(const cv::Rect &r, const cv::Size &frame, int by) {
  return inside_of(r, cv::Rect(cv::Point(0, 0), frame), by);
}

bool contains(const cv::Rect &outer, const cv::Rect &r) { return (outer & r) == r; }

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

// How far out from its strong core (a fraction of the core's larger side) a
// hull's weak pixels may lie: a motor hangs off the transom, past a stern
// whose shaded sides are not core. Cores of one boat split by its deck are
// joined over twice kMergeGrowth of the smaller one.
constexpr double kHullReach = 0.4, kMergeGrowth = 0.25;

// The value below which a pixel is darker than the water around a hull:
// three quarters of what the darkest twentieth of the pixels of `mask`
// (over the hull's reach) that are neither hull colour nor dark reach in
// `hsv`'s value. The water's own troughs and streaks stay above it; a
// motor, a shaded hull side, the rub rail do not. 0 when there is no such
// pixel.
double darker_than_water(const cv::Mat &mask, const cv::Mat &hsv) {
  int hist[256] = {};
  long n = 0;
  for (int y = 0; y < mask.rows; ++y) {
    const uchar *m = mask.ptr<uchar>(y);
    const cv::Vec3b *p = hsv.ptr<cv::Vec3b>(y);
    for (int x = 0; x < mask.cols; ++x)
      if (!m[x]) {
        ++hist[p[x][2]];
        ++n;
      }
  }
  return n == 0 ? 0.0 : 0.75 * quantile(hist, n, 20);
}

// Whether two blobs (pixels over boxes, frame pixels) share a pixel or
// touch (8-neighbours).
bool touching(const Candidate &a, const Candidate &b) {
  const cv::Rect over = grow_rect(a.box, 1) & b.box;
  for (int y = over.y; y < over.y + over.height; ++y) {
    const uchar *pb = b.pixels.ptr<uchar>(y - b.box.y) + (over.x - b.box.x);
    for (int x = 0; x < over.width; ++x) {
      if (!pb[x]) continue;
      const int ax = over.x + x - a.box.x, ay = y - a.box.y;
      for (int dy = std::max(0, ay - 1); dy <= std::min(a.box.height - 1, ay + 1); ++dy) {
        const uchar *pa = a.pixels.ptr<uchar>(dy);
        for (int dx = std::max(0, ax - 1); dx <= std::min(a.box.width - 1, ax + 1); ++dx)
          if (pa[dx]) return true;
      }
    }
  }
  return false;
}

// Whether `labels` holds `label` inside `r` (clipped to it).
bool has_label(const cv::Mat &labels, int label, cv::Rect r) {
  r &= cv::Rect(0, 0, labels.cols, labels.rows);
  for (int y = r.y; y < r.y + r.height; ++y) {
    const int *l = labels.ptr<int>(y) + r.x;
    for (int x = 0; x < r.width; ++x)
      if (l[x] == label) return true;
  }
  return false;
}

}  // namespace

std::vector<cv::Point> outline_of(const Candidate &c) {
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(c.pixels.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE, c.box.tl());
  size_t best = 0;
  for (size_t k = 1; k < contours.size(); ++k)
    if (contours[k].size() > contours[best].size()) best = k;
  return contours.empty() ? std::vector<cv::Point>() : std::move(contours[best]);
}

std::vector<Candidate> find_candidates(const cv::Mat &mask, const cv::Mat &hsv, const cv::Mat &raw,
                                       const ColourGate &gate, double min_area,
                                       CandidateScratch &scratch, const cv::Size &frame_size,
                                       const cv::Point &origin, bool *capped, const cv::Rect *sides) {
  static const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3));
  cv::Mat closed = grown(scratch.closed, mask.size(), CV_8UC1);
  cv::Mat labels = grown(scratch.labels, mask.size(), CV_32S);
  cv::compare(mask, kStrong, closed, cv::CMP_EQ);
  cv::morphologyEx(closed, closed, cv::MORPH_CLOSE, kernel);
  cv::Mat &stats = scratch.stats, &centroids = scratch.centroids;
  // Grana's block-based labelling: the same labels and statistics as
  // OpenCV's default for 8-connectivity (Spaghetti), which with statistics
  // takes 2.4 times as long on a 1080p frame of specks (17.6 ms, 7.3 ms).
  const int n = cv::connectedComponentsWithStats(closed, labels, stats, centroids, 8, CV_32S,
                                                 cv::CCL_GRANA);
  const double longest = max_boat_length(frame_size);
  const cv::Rect frame(0, 0, mask.cols, mask.rows);  // the window, in its own pixels

  // The largest blobs first, at most a few hundred: a frame full of red
  // specks (sun glitter through a cast) must not cost a moment fit each, but
  // a shore full of red roofs must not crowd out a small boat either.
  std::vector<int> &order = scratch.order;
  order.clear();
  for (int i = 1; i < n; ++i)
    if (stats.at<int>(i, cv::CC_STAT_AREA) >= min_area) order.push_back(i);
  constexpr size_t kMaxBlobs = 400;
  if (capped) *capped = order.size() > kMaxBlobs;
  if (order.size() > kMaxBlobs) {
    std::partial_sort(order.begin(), order.begin() + kMaxBlobs, order.end(), [&](int a, int b) {
      return stats.at<int>(a, cv::CC_STAT_AREA) > stats.at<int>(b, cv::CC_STAT_AREA);
    });
    order.resize(kMaxBlobs);
  }

  std::vector<Candidate> hulls;
  std::vector<int> &label_of = scratch.label_of, &grows = scratch.grows;  // each hull's core label and growth
  std::vector<cv::Rect> &grown_of = scratch.grown_of;  // how far it may grow, and a pixel more
  label_of.clear();
  grows.clear();
  grown_of.clear();
  for (int i : order) {
    Candidate c;
    const cv::Rect core(stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP),
                        stats.at<int>(i, cv::CC_STAT_WIDTH), stats.at<int>(i, cv::CC_STAT_HEIGHT));
    // The hull around the strong core: weak pixels (its shaded side, the
    // motor) connected to the core, no farther out than kHullReach of its
    // size, so that a dark wake or shadow does not become part of the boat.
    const int size = std::max(core.width, core.height);
    const int grow = std::max(2, int(std::lround(kMergeGrowth * size)));
    const cv::Rect grown = grow_rect(core, std::max(grow, int(std::lround(kHullReach * size))));
    const cv::Rect reach = grown & frame;
    c.core = core + origin;
    // The region a hull may take: its core (the seed), the weak pixels and,
    // below, what is darker than the water around it; the hull is the part
    // of it 8-connected to the seed.
    cv::Mat seed = usvpose::grown(scratch.seed, reach.size(), CV_8UC1);
    cv::Mat region = usvpose::grown(scratch.region, reach.size(), CV_8UC1);
    cv::Mat parts = usvpose::grown(scratch.parts, reach.size(), CV_32S);
    cv::compare(labels(reach), i, seed, cv::CMP_EQ);
    cv::compare(mask(reach), kWeak, region, cv::CMP_EQ);
    cv::bitwise_or(region, seed, region);
    // ...and what is darker than the water around it: a grey motor in a
    // bright scene is well above the frame's dark level.
    c.dark = gate.dark_max;
    const double local = darker_than_water(mask(reach), hsv(reach));
    if (local > c.dark) {
      c.dark = local;
      for (int y = 0; y < reach.height; ++y) {
        const uchar *mk = mask.ptr<uchar>(reach.y + y) + reach.x;
        const cv::Vec3b *p = hsv.ptr<cv::Vec3b>(reach.y + y) + reach.x;
        uchar *r = region.ptr<uchar>(y);
        for (int x = 0; x < reach.width; ++x)
          if (!mk[x] && p[x][2] < local) r[x] = 255;
      }
    }
    const int np = cv::connectedComponents(region, parts, 8, CV_32S);
    std::vector<char> &keep = scratch.keep;
    keep.assign(np, 0);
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
    if (inner.empty()) continue;
    c.box = inner + reach.tl() + origin;
    c.pixels = region(inner).clone();
    c.strong = stats.at<int>(i, cv::CC_STAT_AREA);
    label_of.push_back(i);
    grows.push_back(grow);
    grown_of.push_back(grow_rect(grown, 1));
    hulls.push_back(std::move(c));
  }

  // A close boat's hull can fall apart into cores (its bow and stern, split
  // by the deck) whose hulls reach each other: two hulls that overlap or
  // touch, of cores no farther apart than twice the smaller one's growth,
  // are one boat. So that a window gives what the whole frame gives, a
  // hull's reach (what its window must hold) takes in the zone where such a
  // core may lie, the reaches of the hulls there, and any core there that
  // the window cuts.
  const size_t nh = hulls.size();
  std::vector<int> &group = scratch.group;
  group.resize(nh);
  for (size_t k = 0; k < nh; ++k) group[k] = int(k);
  auto root = [&](int k) {
    while (group[k] != k) k = group[k] = group[group[k]];
    return k;
  };
  std::vector<cv::Rect> &zone = scratch.zone;
  zone.resize(nh);
  for (size_t k = 0; k < nh; ++k) {
    zone[k] = grow_rect(hulls[k].core - origin, 2 * grows[k] + 3);
    hulls[k].reach = grown_of[k] + origin;
  }
  for (size_t i = 0; i < nh; ++i) {
    Candidate &a = hulls[i];
    for (size_t j = i + 1; j < nh; ++j) {
      Candidate &b = hulls[j];
      const cv::Rect ca = a.core - origin, cb = b.core - origin;
      const int gap = std::max({0, cb.x - (ca.x + ca.width), ca.x - (cb.x + cb.width),
                                cb.y - (ca.y + ca.height), ca.y - (cb.y + cb.height)});
      const int limit = 2 * std::min(grows[i], grows[j]) + 2;
      // The rectangles first, then the cores' own pixels: each must have
      // one within the limit of the other's rectangle (a diagonal hull's
      // rectangle comes near what its pixels do not).
      if (gap > limit || !has_label(labels, label_of[j], grow_rect(ca, limit + 1)) ||
          !has_label(labels, label_of[i], grow_rect(cb, limit + 1)))
        continue;
      a.reach |= grown_of[j] + origin;
      b.reach |= grown_of[i] + origin;
      if (root(int(i)) != root(int(j)) && touching(a, b)) group[root(int(j))] = root(int(i));
    }
  }
  // Cores that the window's sides cut, in a hull's zone: each may be a
  // part of a larger one beyond, which the whole frame may find a partner
  // where the window finds none.
  const cv::Rect edges = sides ? *sides : cv::Rect(cv::Point(0, 0), frame_size);
  const cv::Rect interior = inside_of(frame + origin, edges, kClosingReach) - origin;
  for (int l = 1; l < n; ++l) {
    const cv::Rect o(stats.at<int>(l, cv::CC_STAT_LEFT), stats.at<int>(l, cv::CC_STAT_TOP),
                     stats.at<int>(l, cv::CC_STAT_WIDTH), stats.at<int>(l, cv::CC_STAT_HEIGHT));
    if (contains(interior, o)) continue;
    for (size_t k = 0; k < nh; ++k)
      if (!(o & zone[k]).empty()) hulls[k].reach |= grow_rect(o, kClosingReach + 1) + origin;
  }
  for (size_t k = 0; k < nh; ++k) hulls[k].reach |= grow_rect(zone[k], kClosingReach) + origin;
  // Each group as one candidate: its pixels, cores and reaches together.
  std::vector<Candidate> merged;
  std::vector<int> &slot = scratch.slot;
  slot.assign(hulls.size(), -1);
  for (size_t k = 0; k < hulls.size(); ++k) {
    const int r = root(int(k));
    if (slot[r] < 0) {
      slot[r] = int(merged.size());
      merged.push_back(std::move(hulls[k]));
      continue;
    }
    Candidate &m = merged[slot[r]];
    const Candidate &o = hulls[k];
    const cv::Rect u = m.box | o.box;
    cv::Mat both(u.size(), CV_8UC1, cv::Scalar(0));
    m.pixels.copyTo(both(m.box - u.tl()), m.pixels);
    o.pixels.copyTo(both(o.box - u.tl()), o.pixels);
    m.pixels = both;
    m.box = u;
    m.core |= o.core;
    m.reach |= o.reach;
    m.strong += o.strong;
    m.dark = std::max(m.dark, o.dark);  // each hull's dark pixels are dark
  }

  std::vector<Candidate> out;
  for (Candidate &c : merged) {
    const cv::Mat &blob = c.pixels;
    const cv::Moments m = cv::moments(blob, true);
    if (m.m00 <= 0) continue;
    c.area = m.m00;
    // The centre is the whole boat's, the pixels it encloses included; the
    // rest describes the hull colour's own pixels.
    cv::Mat holes = grown(scratch.holes, cv::Size(blob.cols + 2, blob.rows + 2), CV_8UC1);
    cv::Mat filled = grown(scratch.filled, blob.size(), CV_8UC1);
    fill_holes(blob, holes, filled);
    const cv::Moments mf = cv::moments(filled, true);
    c.centre = cv::Point2d(c.box.x + mf.m10 / mf.m00, c.box.y + mf.m01 / mf.m00);
    const Extents e = extents_of(m);
    c.length = e.length;
    c.breadth = e.breadth;
    c.theta = e.theta;

    double chroma_sum = 0.0;
    int chroma_n = 0;
    int saturation[256] = {};
    const cv::Point at = c.box.tl() - origin;  // in the window
    for (int y = 0; y < c.box.height; ++y) {
      const uchar *b = blob.ptr<uchar>(y);
      const uchar *mk = mask.ptr<uchar>(at.y + y) + at.x;
      const cv::Vec3b *p = hsv.ptr<cv::Vec3b>(at.y + y) + at.x;
      const uchar *q = raw.ptr<uchar>(at.y + y) + 3 * at.x;
      for (int x = 0; x < c.box.width; ++x)
        if (b[x] && mk[x] == kStrong) {
          chroma_sum += p[x][1] * p[x][2] / 255.0;
          ++chroma_n;
          ++saturation[std::min<int>(p[x][1], saturation_of(q + 3 * x))];
        }
    }
    c.chroma = chroma_n ? chroma_sum / chroma_n / std::max(1.0, gate.chroma_min) : 0.0;
    // The saturation the most saturated tenth of the strong pixels reach,
    // before the balance as well as after it (the balance can make it).
    for (int v = 255, above = 0; v >= 0 && chroma_n; --v) {
      above += saturation[v];
      if (10 * above >= chroma_n) {
        c.vivid = v;
        break;
      }
    }

    c.appearance = appearance_of(c, longest, min_area);
    out.push_back(std::move(c));
  }
  std::sort(out.begin(), out.end(),
            [](const Candidate &a, const Candidate &b) { return a.appearance > b.appearance; });
  return out;
}

int Detector::reduction_for(double boat_length) {
  if (boat_length >= 4 * kReducedLength) return 4;
  return boat_length >= 2 * kReducedLength ? 2 : 1;
}

const std::vector<Candidate> &Detector::detect(const FrameView &view, const Settings &s,
                                               double min_area, const std::optional<cv::Rect> &near,
                                               bool exhaustive, double boat_length) {
  const cv::Size frame(view.width, view.height);
  reduction_ = 1;
  if (!frame.empty()) {
    // The gate from a fixed number of pixels: statistics, not detail.
    const int step = std::max(1, int(std::sqrt(double(frame.area()) / kGateSamples)));
    const cv::Size sampled(std::max(1, frame.width / step), std::max(1, frame.height / step));
    sample_seen_ = to_bgr(resized(view, sampled, cv::INTER_NEAREST, sample_), sample_bgr_);
    gate_ = measure_gate(sample_seen_, s);
    dominant_.reset();
    if (near && !exhaustive && !full_resolution_) reduction_ = reduction_for(boat_length);
  }
  close_ = near && !exhaustive && boat_length >= kReducedLength;
  if (reduction_ > 1) find_reduced(view, s, min_area, *near, reduction_);
  else find(view, s, min_area, near, exhaustive);
  return found_;
}

void Detector::begin(const cv::Size &frame) {
  found_.clear();
  // The mask is 0 outside the windows: clear what the last frame wrote.
  if (mask_.size() != frame) {
    mask_.create(frame, CV_8UC1);
    mask_.setTo(0);
  } else {
    for (const cv::Rect &w : windows_) mask_(w).setTo(0);
  }
  windows_.clear();
  hsv_.create(frame, CV_8UC3);
}

void Detector::sort_found() {
  std::stable_sort(found_.begin(), found_.end(), [](const Candidate &a, const Candidate &b) {
    if (a.appearance != b.appearance) return a.appearance > b.appearance;
    return std::make_pair(a.core.y, a.core.x) < std::make_pair(b.core.y, b.core.x);
  });
}

void Detector::find_reduced(const FrameView &view, const Settings &s, double min_area, const cv::Rect &near,
                            int k) {
  const cv::Size frame(view.width, view.height);
  auto at_full_resolution = [&] {
    reduction_ = 1;
    find(view, s, min_area, near, false);
  };
  // What is reduced: the window and a margin (the closing and the
  // conversion read past a window's sides; a blob whose core touches the
  // window may reach past it), from a corner on whole chroma samples, on
  // whole k x k blocks, in steps of kReducedStep blocks (so that the reduced
  // frame keeps its size, and its scratch, while the window moves). Where
  // it reaches the frame's side but stops short of it (by what is left of
  // a block), it ends on the side instead, its start moved on, if that
  // leaves none of the window out and keeps whole chroma samples; else it
  // stays short, and its side is not the frame's (below).
  const int b = 2 * k, m = k * kReducedMargin, grain = k * kReducedStep;
  auto place = [&](int lo, int hi, int side, int &from, int &len) {
    from = std::max(0, (lo - m) / b * b);
    const int end = std::min(from + (std::min(hi + m, side) - from + grain - 1) / grain * grain, side);
    len = std::max(0, (end - from) / k * k);
    const int moved = side - len;
    if (end == side && from + len < side && moved <= std::max(0, lo) && moved % 2 == 0) from = moved;
  };
  int x0 = 0, y0 = 0, w = 0, h = 0;
  place(near.x, near.x + near.width, frame.width, x0, w);
  place(near.y, near.y + near.height, frame.height, y0, h);
  if (w < 2 * m || h < 2 * m) {  // too close to the frame's side to be worth it
    at_full_resolution();
    return;
  }
  cv::Rect region(x0, y0, w, h);
  // Halved until it is 1/k (cv::resize's 2x2 average is some ten times as
  // fast as its 4x4 one).
  FrameView small = crop(view, region);
  for (int f = 1, i = 0; f < k; f *= 2, i ^= 1)
    small = resized(small, cv::Size(w / (2 * f), h / (2 * f)), cv::INTER_AREA, reduced_store_[i]);
  if (!reduced_) {
    reduced_ = std::make_unique<Detector>();
    reduced_->reduced_view_ = true;
  }
  Detector &d = *reduced_;
  d.gate_ = gate_;  // the whole frame's
  d.close_ = true;
  // The sides of the reduced part that are the frame's: a core the others
  // cut may be part of a larger blob beyond, as in a window (find_candidates).
  const bool open_l = x0 > 0, open_t = y0 > 0, open_r = x0 + w < frame.width, open_b = y0 + h < frame.height;
  d.sides_ = cv::Rect(open_l ? -1 : 0, open_t ? -1 : 0, w / k + open_l + open_r, h / k + open_t + open_b);
  // The window in the reduced frame: every block it touches.
  const int nx0 = std::max(0, (near.x - x0) / k), ny0 = std::max(0, (near.y - y0) / k);
  const int nx1 = (near.x + near.width - x0 + k - 1) / k, ny1 = (near.y + near.height - y0 + k - 1) / k;
  const cv::Rect inner(nx0, ny0, std::max(1, nx1 - nx0), std::max(1, ny1 - ny0));
  d.find(small, s, min_area / (k * k), inner, false);
  // A blob that reaches past a side of the reduced part that is not the
  // frame's (its reach is what a window must hold for it to be the whole
  // frame's): cut there. One whose core touches the window: the window at
  // full resolution instead; any other is left out.
  const cv::Size reduced(w / k, h / k);
  auto cut = [&](const Candidate &c) {
    const cv::Rect &r = c.reach;  // (which holds the box)
    return (r.x < 0 && open_l) || (r.y < 0 && open_t) || (r.x + r.width > reduced.width && open_r) ||
           (r.y + r.height > reduced.height && open_b);
  };
  if (std::any_of(d.found_.begin(), d.found_.end(),
                  [&](const Candidate &c) { return cut(c) && !(c.core & inner).empty(); })) {
    at_full_resolution();
    return;
  }
  begin(frame);
  capped_ = d.capped_;
  // Back in the frame's pixels: a block's pixel stands for its k x k
  // pixels, its centre for theirs.
  auto up = [&](const cv::Rect &r) { return cv::Rect(x0 + k * r.x, y0 + k * r.y, k * r.width, k * r.height); };
  const double longest = max_boat_length(frame), half = 0.5 * (k - 1);
  for (const Candidate &c : d.found_) {
    if (cut(c)) continue;
    Candidate f = c;
    f.box = up(c.box);
    f.core = up(c.core);
    f.reach = up(c.reach);
    f.centre = cv::Point2d(x0 + k * c.centre.x + half, y0 + k * c.centre.y + half);
    f.area = c.area * k * k;
    f.strong = c.strong * k * k;
    f.length = c.length * k;
    f.breadth = c.breadth * k;
    f.pixels = cv::Mat();
    cv::resize(c.pixels, f.pixels, f.box.size(), 0, 0, cv::INTER_NEAREST);
    f.appearance = appearance_of(f, longest, min_area);
    // The maps where the tracker reads them: over the candidate's box.
    cv::Mat mask = mask_(f.box), hsv = hsv_(f.box);
    cv::resize(d.mask_(c.box), mask, f.box.size(), 0, 0, cv::INTER_NEAREST);
    cv::resize(d.hsv_(c.box), hsv, f.box.size(), 0, 0, cv::INTER_NEAREST);
    found_.push_back(std::move(f));
  }
  for (const cv::Rect &r : d.windows_) windows_.push_back(up(r));
  dense_ = false;
  sort_found();
}

void Detector::find(const FrameView &view, const Settings &s, double min_area,
                    const std::optional<cv::Rect> &near, bool exhaustive) {
  const cv::Size frame(view.width, view.height);
  const cv::Rect all(0, 0, frame.width, frame.height);
  begin(frame);
  if (frame.empty()) return;
  // What the windows to do cover, in the frame (clipped to it).
  auto todo_area = [&] {
    long area = 0;
    for (Work &w : todo_) {
      w.window &= all;
      area += w.window.area();
    }
    return area;
  };
  todo_.clear();
  dense_ = false;
  bool searching = !exhaustive && !near;
  if (exhaustive) todo_.push_back({all, all});
  else if (near) {
    const cv::Rect window = grow_rect(*near, kClosingReach + 1) & all;
    // Only for 4:2:0 frames, whose colour is at half resolution already: in
    // a frame with a colour for every pixel a speck of a few pixels can
    // fail the half-resolution tests, and a tracking window gives every
    // candidate whose core touches `near`, specks too. (A reduced frame is
    // looked for a boat of kReducedLength px or more: not for specks.)
    if (window.area() >= kCoarseNear && coarse_rest_ == 0 &&
        (reduced_view_ || chroma_subsampling(view.format) == cv::Size(2, 2))) {
      // Only where the hull colour may be. Windows over half of it (they
      // overlap, and cut blobs cost another round): the window, and the
      // next few frames' windows without the coarse look, whose cost was
      // for nothing (a close nadir view, brown water).
      coarse_windows(view, s, false, &window);
      long area = todo_area();
      if (close_ && 2 * area >= long(window.area())) {
        // A close boat's window that the loosened tests mark almost all of
        // (a straight-down view of glittering water, brown water): the
        // strict look, as in a dense search. A speck smaller than a
        // half-resolution sample may be missed there, which a close
        // boat's gate would not take.
        todo_.clear();
        coarse_windows(view, s, true, &window);
        area = todo_area();
      }
      if (2 * area >= long(window.area())) {
        todo_.assign(1, {window, *near});
        coarse_rest_ = kCoarseRest;
      }
    } else {
      if (coarse_rest_ > 0) coarse_rest_--;
      todo_.push_back({window, *near});
    }
  } else {
    coarse_rest_ = 0;  // a search: the next track's windows start afresh
    if (reduced_) reduced_->coarse_rest_ = 0;
    coarse_windows(view, s, false);
  }

  // Each window is worked out exactly; a hull cut by a window's side gets a
  // window of its own in the next round. Overlapping windows find the same
  // blob twice: it is kept once.
  capped_ = false;
  auto whole_frame = [&] {
    found_.clear();
    windows_.clear();
    todo_.assign(1, {all, all});
  };
  for (int round = 0; !todo_.empty(); ++round) {
    long area = todo_area();  // what this round would work out
    // Windows that overlap, cut blobs and further rounds cost more than the
    // frame itself past about a third of it to begin with, or, in a later
    // round, past half of it still to do (what is done is done: the whole
    // frame would cost all of the frame on top). A search whose coarse look
    // found that much (brown water, a sea of glitter, a boat filling the
    // picture) looks again, strictly.
    if (round == 0 && searching && 3 * area > long(frame.area())) {
      searching = false;
      todo_.clear();
      coarse_windows(view, s, true);
      dense_ = true;
      area = todo_area();
    }
    bool whole = todo_.size() == 1 && todo_[0].window == all;
    if (!whole && (round >= 8 ||
                   (round == 0 ? 3 * area > long(frame.area()) : 2 * area > long(frame.area())))) {
      // As much work as the whole frame: do the whole frame.
      whole_frame();
      whole = true;
    }
    cut_.clear();
    for (const Work &w : todo_) {
      work_out(view, s, min_area, w);
      windows_.push_back(w.window);
    }
    todo_.swap(cut_);
    // A window with more cores than find_candidates() describes keeps ones
    // the whole frame's cap would drop: the whole frame.
    if (capped_ && !whole) whole_frame();
  }
  sort_found();
}

const Dominant &Detector::dominant() {
  if (!dominant_) dominant_ = dominant_colour(sample_seen_);
  return *dominant_;
}

Surround Detector::surround(const FrameView &view, const Candidate &c, bool shaped) {
  const double breadth = shaped ? c.breadth : 0.0, theta = shaped ? c.theta : 0.0;
  cv::Rect r = surround_rect(c.centre, c.length);
  const FrameView part = crop(view, r);
  if (r.empty()) return {};
  // A large ring is looked at on a grid, never converted whole.
  const int step = surround_step(c.length, breadth);
  if (step == 1)
    return usvpose::surround(to_bgr(part, ring_bgr_), r.tl(), c.centre, c.length, dominant(), {1.0, 1.0},
                             breadth, theta);
  const cv::Size size((part.width + step - 1) / step, (part.height + step - 1) / step);
  const FrameView small = resized(part, size, cv::INTER_NEAREST, ring_small_);
  // As cv::resize's nearest neighbour computes it (the inverse of the
  // inverse scale): source x = floor(x * that), to the last bit.
  const cv::Size2d scale(1.0 / (double(size.width) / part.width),
                         1.0 / (double(size.height) / part.height));
  return usvpose::surround(to_bgr(small, ring_bgr_), r.tl(), c.centre, c.length, dominant(), scale,
                           breadth, theta);
}

void Detector::work_out(const FrameView &view, const Settings &s, double min_area, const Work &work) {
  const cv::Rect &r = work.window;
  const cv::Size frame(view.width, view.height);
  if (r.empty()) return;
  cv::Rect conv = grow_rect(r, kCropMargin);
  const FrameView part = crop(view, conv);
  bgr_.bgr = grown(bgr_store_, conv.size(), CV_8UC3);  // to_bgr fills it without reallocating
  const cv::Mat bgr = to_bgr(part, bgr_);
  cv::Mat hsv = hsv_(r), mask = mask_(r);
  const cv::Mat raw = bgr(r - conv.tl());
  hull_pixels(raw, gate_, s, hsv, mask, balanced_);
  bool capped = false;
  std::vector<Candidate> cands =
      find_candidates(mask, hsv, raw, gate_, min_area, candidate_scratch_, frame, r.tl(), &capped,
                      reduced_view_ ? &sides_ : nullptr);
  capped_ = capped_ || capped;
  const cv::Rect core_ok = inside(r, frame, kClosingReach);
  const cv::Rect all(0, 0, frame.width, frame.height);
  for (Candidate &c : cands) {
    if (!contains(core_ok, c.core) || !contains(r, c.reach & all)) {
      // Cut by a side: the whole of it, next round.
      const cv::Rect w = grow_rect(c.reach | c.core, kClosingReach + 1) & all;
      // ...if this window is the one to find it: a blob that only reaches
      // into the margin belongs to the window whose own part holds its core.
      if ((c.core & work.owned).empty()) continue;
      // A window of the next round that holds it already finds it: it
      // answers for its core too (else, cut again there, it would be left
      // to a window that is not the one to find it).
      const auto holder =
          std::find_if(cut_.begin(), cut_.end(), [&](const Work &o) { return contains(o.window, w); });
      if (holder == cut_.end()) cut_.push_back({w, c.core});
      else holder->owned |= c.core;
      continue;
    }
    const bool again = std::any_of(found_.begin(), found_.end(), [&](const Candidate &o) {
      return o.core == c.core && o.strong == c.strong && o.area == c.area;
    });
    if (!again) found_.push_back(std::move(c));
  }
}

void Detector::coarse_windows(const FrameView &view, const Settings &s, bool strict, const cv::Rect *within) {
  // Half resolution: a 4:2:0 frame's colour is there, and a 5 px hull is
  // still a few samples. The tests are the strong pixel's, loosened (the
  // luma is averaged over each 2x2 block, and the upsampled chroma between
  // samples can be redder than either): anything that may hold a strong
  // pixel is worked out in full. The saturation is tested after the
  // balance and as it came, as for a strong pixel: the balance of a
  // blue-green scene tints its far water pink, which is not worked out.
  // `strict` takes the strong pixel's tests as they are, for a frame where
  // the loosened ones pass almost everywhere: what is hull colour at half
  // resolution is worked out in full, a speck smaller than a sample may not
  // be. `within` looks only at the tiles that part of the frame touches
  // (with `strict`, the part the last call looked at: its picture is read).
  cv::Rect region(0, 0, view.width, view.height);
  if (within) {
    const int x0 = within->x / kTile * kTile, y0 = within->y / kTile * kTile;
    const int x1 = (within->x + within->width + kTile - 1) / kTile * kTile;
    const int y1 = (within->y + within->height + kTile - 1) / kTile * kTile;
    region &= cv::Rect(x0, y0, x1 - x0, y1 - y0);
  }
  const cv::Size half((region.width + 1) / 2, (region.height + 1) / 2);
  if (!strict) {
    cv::Rect part = region;  // tile corners: whole chroma samples
    small_bgr_ = to_bgr(resized(crop(view, part), half, cv::INTER_AREA, coarse_), small_);
    cv::Mat white = grown(balanced_, small_bgr_.size(), CV_8UC3);
    white_balance(small_bgr_, gate_.gains, white);
    cv::cvtColor(white, small_hsv_, cv::COLOR_BGR2HSV);
  }
  const int slack = strict ? 0 : 6;
  bool near_prior[256];
  for (int h = 0; h < 256; ++h) {
    near_prior[h] = false;
    for (int d = -slack; d <= slack && h < 180 && !near_prior[h]; ++d)
      near_prior[h] = hue_in_prior((h + d + 180) % 180, s);
  }
  // As hull_pixels() tests them, in integers, or loosened.
  const int chroma_sv = 255 * int(std::ceil((strict ? 1.0 : 0.7) * gate_.chroma_min));
  const int value_min = int(std::ceil((strict ? 1.0 : 0.5) * gate_.value_min));
  const int saturation_min = strict ? kPaintSaturation : kPaintSaturation * 3 / 4;
  // Tiles of the frame holding such a sample, or next to one.
  const cv::Size tiles((view.width + kTile - 1) / kTile, (view.height + kTile - 1) / kTile);
  tiles_.create(tiles, CV_8UC1);
  tiles_.setTo(0);
  constexpr int kHalfTile = kTile / 2;
  const int hx = region.x / 2, hy = region.y / 2;  // the picture's place at half resolution
  for (int y = 0; y < half.height; ++y) {
    const cv::Vec3b *p = small_hsv_.ptr<cv::Vec3b>(y);
    const uchar *raw = small_bgr_.ptr<uchar>(y);
    const int ty0 = std::max(0, (hy + y - 1) / kHalfTile);
    const int ty1 = std::min(tiles.height - 1, (hy + y + 1) / kHalfTile);
    for (int x = 0; x < half.width; ++x) {
      if (!near_prior[p[x][0]] || p[x][1] * p[x][2] < chroma_sv || p[x][2] < value_min ||
          p[x][1] < saturation_min || saturation_of(raw + 3 * x) < saturation_min)
        continue;
      const int tx0 = std::max(0, (hx + x - 1) / kHalfTile);
      const int tx1 = std::min(tiles.width - 1, (hx + x + 1) / kHalfTile);
      for (int ty = ty0; ty <= ty1; ++ty)
        for (int tx = tx0; tx <= tx1; ++tx) tiles_.at<uchar>(ty, tx) = 1;
    }
  }
  // A window per group of touching tiles: a hull lies within its group.
  const int n = cv::connectedComponentsWithStats(tiles_, tile_labels_, tile_stats_, tile_centroids_, 8,
                                                 CV_32S);
  for (int i = 1; i < n; ++i) {
    const cv::Rect r(kTile * tile_stats_.at<int>(i, cv::CC_STAT_LEFT),
                     kTile * tile_stats_.at<int>(i, cv::CC_STAT_TOP),
                     kTile * tile_stats_.at<int>(i, cv::CC_STAT_WIDTH),
                     kTile * tile_stats_.at<int>(i, cv::CC_STAT_HEIGHT));
    todo_.push_back({grow_rect(r, kTileMargin), r});
  }
}

}  // namespace usvpose
