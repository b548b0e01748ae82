// Core tests of the detection stage's shortcuts (src/detection.h, src/frame.h):
// each one must give what the straightforward whole-frame computation gives.
// A crop converts like the whole frame, the white balance's table like
// cv::multiply, a window like the whole frame, the coarse search finds what
// the whole frame holds, and a tracker that works in windows reports the
// same poses as one that works out every pixel.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "common.h"
#include "detection.h"
#include "frame.h"
#include "tracker.h"

using namespace usvpose;
using namespace usvpose::test;

namespace {

constexpr int64_t kDt = 33'333'333;  // ns
const cv::Scalar kRed(30, 30, 210);

bool contains_rect(const cv::Rect &outer, const cv::Rect &r) { return (outer & r) == r; }

// Pixels (channels counted apart) where two pictures differ.
int differing(const cv::Mat &a, const cv::Mat &b) {
  cv::Mat d;
  cv::absdiff(a, b, d);
  return cv::countNonZero(d.reshape(1));
}

// Random planes of any YUV layout (odd sizes included), as a view of `store`.
FrameView random_yuv(PixelFormat f, int w, int h, std::mt19937 &rng, std::vector<cv::Mat> &store) {
  const cv::Size sub = chroma_subsampling(f);
  const int cw = (w + sub.width - 1) / sub.width, ch = (h + sub.height - 1) / sub.height;
  store.clear();
  auto plane = [&](int rows, int cols, int type) {
    cv::Mat m(rows, cols, type);
    cv::randu(m, cv::Scalar::all(0), cv::Scalar::all(256));
    (void)rng;
    store.push_back(m);
    return m;
  };
  FrameView v;
  v.format = f;
  v.width = w;
  v.height = h;
  v.planes[0] = plane(h, w, CV_8UC1);
  if (f == PixelFormat::NV12 || f == PixelFormat::NV21) {
    v.planes[1] = plane(ch, cw, CV_8UC2);
  } else {
    v.planes[1] = plane(ch, cw, CV_8UC1);
    v.planes[2] = plane(ch, cw, CV_8UC1);
  }
  return v;
}

// Water with boats of several sizes (each with a grey motor), red buoys and a
// band of red clutter.
cv::Mat busy_scene(const cv::Size &size, uint32_t seed, double shift = 0.0) {
  cv::Mat f = synth::water(size, seed);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(20, size.width - 20), uy(60, size.height - 20);
  const double sizes[] = {5, 9, 16, 30};
  for (double a : sizes) {
    synth::Ellipse e;
    e.cx = ux(rng) + shift;
    e.cy = uy(rng);
    e.a = a;
    e.b = a / 2.5;
    e.angle = ux(rng) * 0.01;
    // A grey motor off the stern: darker than the water, not dark.
    const double off = 1.1 * a;
    cv::circle(f, cv::Point(int(std::lround(e.cx - off * std::cos(e.angle))), int(std::lround(e.cy - off * std::sin(e.angle)))),
               std::max(1, int(a / 4)), cv::Scalar(28, 28, 28), cv::FILLED);
    synth::paint_ellipse(f, e, kRed);
  }
  for (int i = 0; i < 6; ++i) cv::circle(f, cv::Point(int(ux(rng)), int(uy(rng))), 3, kRed, cv::FILLED);
  // A shore of red roofs and specks along the top.
  for (int x = 0; x < size.width; x += 23)
    cv::rectangle(f, cv::Rect(x, 10 + (x / 23) % 3 * 7, 8 + x % 5, 5), cv::Scalar(40, 45, 190), cv::FILLED);
  return f;
}

// The same at dusk: dark grey water (so that the gate's dark level lies below
// its value floor), the red paint lit in some rows and in deep shade in the
// others (weak hull colour below the value floor, detection.h).
cv::Mat dusk_scene(const cv::Size &size, uint32_t seed) {
  const cv::Mat lit = busy_scene(size, seed);
  cv::Mat f = dusk(lit);
  for (int y = 0; y < f.rows; ++y)
    for (int x = 0; x < f.cols; ++x) {
      const cv::Vec3b q = lit.at<cv::Vec3b>(y, x);
      if (q[2] > 150 && q[2] > 3 * q[1]) f.at<cv::Vec3b>(y, x) = y % 8 >= 4 ? cv::Vec3b(14, 14, 25) : q;
    }
  return f;
}

void expect_same(const Candidate &a, const Candidate &b, const std::string &where) {
  SCOPED_TRACE(where);
  EXPECT_EQ(a.box, b.box);
  EXPECT_EQ(a.core, b.core);
  EXPECT_EQ(a.centre, b.centre);
  EXPECT_EQ(a.area, b.area);
  EXPECT_EQ(a.strong, b.strong);
  EXPECT_EQ(a.length, b.length);
  EXPECT_EQ(a.breadth, b.breadth);
  EXPECT_EQ(a.theta, b.theta);
  EXPECT_EQ(a.chroma, b.chroma);
  EXPECT_EQ(a.appearance, b.appearance);
  EXPECT_EQ(a.dark, b.dark);
  EXPECT_EQ(outline_of(a), outline_of(b));
  EXPECT_EQ(differing(a.pixels, b.pixels), 0);
}

// The candidate of `all` with the same core as `c`, or null.
const Candidate *same_core(const std::vector<Candidate> &all, const Candidate &c) {
  for (const Candidate &o : all)
    if (o.core == c.core && o.strong == c.strong) return &o;
  return nullptr;
}

// Every candidate of `got` is one of `all`, the same in every field.
void expect_among(const std::vector<Candidate> &got, const std::vector<Candidate> &all,
                  const std::string &where) {
  for (const Candidate &c : got) {
    const Candidate *w = same_core(all, c);
    ASSERT_NE(w, nullptr) << where << ": a candidate at " << c.core << " the whole frame does not give";
    expect_same(c, *w, where);
  }
}

// The same pose, bit for bit.
void expect_same_pose(const Pose &a, const Pose &b) {
  ASSERT_EQ(a.state, b.state);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.y, b.y);
  EXPECT_EQ(a.theta, b.theta);
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  EXPECT_EQ(a.confidence, b.confidence);
  EXPECT_EQ(a.heading, b.heading);
}

// The area of the windows `d` worked out in its last frame (frame pixels).
long window_area(const Detector &d) {
  long area = 0;
  for (const cv::Rect &w : d.windows()) area += w.area();
  return area;
}

// A close boat crossing busy water at 1080p past four still buoys (at
// `buoys_y`): frame `i` of water seeded from `seed`, the boat moving 9 px
// a frame right and 2.5 down from (`x0`, `y0`), turning `turn` a frame.
cv::Mat close_boat_scene(int i, uint32_t seed, int buoys_y, double x0, double y0, double a, double b,
                         double turn) {
  cv::Mat bgr = synth::water(cv::Size(1920, 1080), seed + uint32_t(i));
  for (int k = 0; k < 4; ++k) cv::circle(bgr, cv::Point(300 + 400 * k, buoys_y), 6, kRed, cv::FILLED);
  synth::paint_ellipse(bgr, synth::Ellipse{x0 + 9.0 * i, y0 + 2.5 * i, a, b, 0.25 + turn * i}, kRed);
  return bgr;
}

}  // namespace

TEST(DetectionCrop, ConvertsLikeTheWholeFrameAwayFromItsSides) {
  std::mt19937 rng(7);
  const PixelFormat formats[] = {PixelFormat::I420, PixelFormat::NV12, PixelFormat::NV21,
                                 PixelFormat::Y42B, PixelFormat::Y444};
  for (PixelFormat f : formats) {
    for (const cv::Size size : {cv::Size(97, 61), cv::Size(128, 72)}) {
      std::vector<cv::Mat> store;
      FrameView v = random_yuv(f, size.width, size.height, rng, store);
      for (bool full : {false, true}) {
        v.matrix.full_range = full;
        cv::Mat whole_scratch, part_scratch;
        const cv::Mat whole = to_bgr(v, whole_scratch).clone();
        std::uniform_int_distribution<int> ux(0, size.width - 1), uy(0, size.height - 1);
        for (int k = 0; k < 40; ++k) {
          const int x0 = ux(rng), y0 = uy(rng);
          cv::Rect r(x0, y0, 1 + ux(rng) % (size.width - x0), 1 + uy(rng) % (size.height - y0));
          const cv::Rect asked = r;
          const FrameView part = crop(v, r);
          ASSERT_TRUE(contains_rect(r, asked));
          const cv::Mat got = to_bgr(part, part_scratch);
          ASSERT_EQ(got.size(), r.size());
          // Exact wherever the upsampling did not read past the crop.
          const int l = r.x > 0 ? kCropMargin : 0, t = r.y > 0 ? kCropMargin : 0;
          const int rr = r.br().x < size.width ? kCropMargin : 0, b = r.br().y < size.height ? kCropMargin : 0;
          const cv::Rect exact(l, t, r.width - l - rr, r.height - t - b);
          if (exact.width <= 0 || exact.height <= 0) continue;
          ASSERT_EQ(differing(got(exact), whole(exact + r.tl())), 0)
              << "format " << int(f) << " size " << size << " crop " << r << " full " << full;
        }
      }
    }
  }
}

TEST(DetectionBalance, TableEqualsMultiply) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> g(0.6, 1.6);
  cv::Mat bgr(333, 517, CV_8UC3);
  cv::randu(bgr, cv::Scalar::all(0), cv::Scalar::all(256));
  for (int k = 0; k < 50; ++k) {
    const cv::Scalar gains(g(rng), g(rng), g(rng));
    cv::Mat want, got;
    cv::multiply(bgr, gains, want);
    white_balance(bgr, gains, got);
    ASSERT_EQ(differing(want, got), 0) << "gains " << gains;
  }
  // The gains grey world gives a neutral scene.
  cv::Mat want, got;
  cv::multiply(bgr, cv::Scalar(1, 1, 1), want);
  white_balance(bgr, cv::Scalar(1, 1, 1), got);
  EXPECT_EQ(differing(want, got), 0);
}

// The gate's chroma from the pixels' hues worked out one by one, in
// doubles: the reference measure_gate()'s integer hues are tested against.
double chroma_gate_by_hand(const cv::Mat &bgr, const cv::Scalar &gains, const Settings &s) {
  int chroma[256] = {}, prior[256] = {};
  long n = 0, n_prior = 0;
  for (int y = 0; y < bgr.rows; ++y)
    for (int x = 0; x < bgr.cols; ++x) {
      const cv::Vec3b p = bgr.at<cv::Vec3b>(y, x);
      int c[3];
      for (int k = 0; k < 3; ++k) c[k] = std::min(255, int(p[k] * gains[k] + 0.5));
      const int mx = std::max({c[0], c[1], c[2]}), mn = std::min({c[0], c[1], c[2]});
      chroma[mx - mn]++;
      ++n;
      if (mx == mn) continue;
      double h;
      if (mx == c[2]) h = 30.0 * (c[1] - c[0]) / (mx - mn);
      else if (mx == c[1]) h = 60.0 + 30.0 * (c[0] - c[2]) / (mx - mn);
      else h = 120.0 + 30.0 * (c[2] - c[1]) / (mx - mn);
      if (h < 0) h += 180.0;
      if (hue_in_prior(int(h + 0.5) % 180, s)) {
        prior[mx - mn]++;
        ++n_prior;
      }
    }
  double cm, cmad;
  median_mad(chroma, n, cm, cmad);
  double gate = std::clamp(cm + 4.0 * 1.4826 * cmad, 20.0, 90.0);
  if (n_prior >= 50) {
    double pm, pmad;
    median_mad(prior, n_prior, pm, pmad);
    gate = std::min(gate, std::clamp(pm + 4.0 * 1.4826 * pmad, 20.0, 90.0));
  }
  return gate;
}

// Every B, G, R triple: the rounded hue in integers is the double's, and a
// prior of that one hue reaches the third of the circle its largest
// channel sets (measure_gate() works out only the thirds the prior
// reaches).
TEST(DetectionGate, RoundedHueOfEveryTripleIsTheDoublesInItsThird) {
  std::array<std::array<bool, 3>, 181> reached;
  for (int h = 0; h <= 180; ++h) {
    Settings s;
    s.hue_min = s.hue_max = h % 180;
    reached[h] = thirds_reached(s);
  }
  long wrong = 0, outside = 0;
  for (int b = 0; b < 256; ++b)
    for (int g = 0; g < 256; ++g)
      for (int r = 0; r < 256; ++r) {
        const int mx = std::max({b, g, r}), mn = std::min({b, g, r});
        const int got = rounded_hue(b, g, r);
        if (mx == mn) {
          wrong += got != -1;
          continue;
        }
        double h;
        if (mx == r) h = 30.0 * (g - b) / (mx - mn);
        else if (mx == g) h = 60.0 + 30.0 * (b - r) / (mx - mn);
        else h = 120.0 + 30.0 * (r - g) / (mx - mn);
        if (h < 0) h += 180.0;
        wrong += got != int(h + 0.5);
        if (got >= 0 && got <= 180) outside += !reached[got][mx == r ? 2 : mx == g ? 1 : 0];
      }
  EXPECT_EQ(wrong, 0);
  EXPECT_EQ(outside, 0);
}

TEST(DetectionGate, HuesInIntegersAreThePixelsOwn) {
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> level(0, 255), spread(4, 120);
  const int priors[][2] = {{160, 10}, {0, 179}, {60, 90}, {100, 130}, {170, 20}, {5, 5}, {29, 31}, {89, 91}, {30, 30}, {90, 90}, {150, 150}};
  for (int k = 0; k < 60; ++k) {
    // A scene of one colour and a spread around it, so that the prior's
    // share and its chroma vary from scene to scene.
    cv::Mat bgr(90, 90, CV_8UC3);
    const int sp = spread(rng);
    const cv::Vec3b base(uchar(level(rng)), uchar(level(rng)), uchar(level(rng)));
    for (int y = 0; y < bgr.rows; ++y)
      for (int x = 0; x < bgr.cols; ++x)
        for (int c = 0; c < 3; ++c)
          bgr.at<cv::Vec3b>(y, x)[c] =
              uchar(std::clamp(int(base[c]) + int(rng() % (2 * sp + 1)) - sp, 0, 255));
    for (const auto &pr : priors) {
      Settings s;
      s.hue_min = pr[0];
      s.hue_max = pr[1];
      const ColourGate g = measure_gate(bgr, s);
      EXPECT_EQ(g.chroma_min, chroma_gate_by_hand(bgr, g.gains, s))
          << "scene " << k << " prior " << pr[0] << "-" << pr[1];
    }
  }
}

TEST(DetectionWindow, NearWindowGivesTheWholeFramesCandidates) {
  // Windows around each candidate, smaller than its blob or larger; and at
  // 1080p the windows of a close boat (256 x 256 px or more), which are
  // looked at at half resolution first, as a search looks at the frame, so
  // that only what may be hull colour in them is worked out: the same
  // candidates, the same maps.
  // And at dusk, where hulls have sides in deep shade.
  struct Case {
    cv::Size size;
    uint32_t seeds;
    std::vector<int> pads;
    bool dusk = false;
  };
  for (const Case &k : {Case{cv::Size(640, 360), 6, {-2, 0, 10}}, Case{cv::Size(1920, 1080), 3, {130, 300}},
                        Case{cv::Size(640, 360), 3, {0, 10}, true}}) {
    for (uint32_t seed = 1; seed <= k.seeds; ++seed) {
      cv::Mat store;
      const FrameView v = i420(k.dusk ? dusk_scene(k.size, seed) : busy_scene(k.size, seed), store);
      Detector whole, near;
      const std::vector<Candidate> all = whole.detect(v, Settings(), 2.0, std::nullopt, true);
      ASSERT_FALSE(all.empty());
      const std::string where = "size " + std::to_string(k.size.width) + " seed " + std::to_string(seed) +
                                (k.dusk ? " dusk" : "");
      if (k.dusk) {  // the shaded sides are there and weak
        const ColourGate &g = whole.gate();
        ASSERT_LT(g.dark_max, g.value_min) << where;
        int shaded = 0;
        for (int y = 0; y < whole.hsv().rows; ++y)
          for (int x = 0; x < whole.hsv().cols; ++x) {
            const cv::Vec3b q = whole.hsv().at<cv::Vec3b>(y, x);
            if (whole.mask().at<uchar>(y, x) == kWeak && q[2] < g.value_min && q[2] >= g.dark_max &&
                q[1] * q[2] < 255 * std::ceil(0.5 * g.chroma_min))
              ++shaded;
          }
        EXPECT_GT(shaded, 20) << where;
      }
      int coarse = 0;
      for (const Candidate &c : all) {
        for (int pad : k.pads) {
          const cv::Rect r(c.core.x - pad, c.core.y - pad, std::max(1, c.core.width + 2 * pad),
                           std::max(1, c.core.height + 2 * pad));
          const std::vector<Candidate> &got = near.detect(v, Settings(), 2.0, r);
          const Candidate *g = same_core(got, c);
          ASSERT_NE(g, nullptr) << where << " candidate at " << c.core << " window " << r;
          expect_same(*g, c, where);
          // Whatever else the window found is the whole frame's too.
          expect_among(got, all, "other");
          // The maps agree inside the windows.
          long area = 0;
          for (const cv::Rect &w : near.windows()) {
            EXPECT_EQ(differing(near.mask()(w), whole.mask()(w)), 0);
            EXPECT_EQ(differing(near.hsv()(w), whole.hsv()(w)), 0);
            area += w.area();
          }
          const cv::Rect window = r & cv::Rect(0, 0, k.size.width, k.size.height);
          if (window.area() >= 256 * 256 && 2 * area < window.area()) coarse++;
        }
      }
      // On open water a large window's windows are a fraction of it.
      if (k.size.width == 1920) {
        EXPECT_GT(coarse, int(all.size())) << where;
      }
    }
  }
}

TEST(DetectionWindow, ACloseBoatAtTheFramesSideIsFoundAtAReducedResolution) {
  // A 300 px boat half out of the frame at each side and in a corner, in
  // I420 and BGR: the reduced window is cut by the frame's side, its
  // candidate is the boat's as the full resolution gives it, in the
  // frame's pixels, within half a pixel and 2 % of its size.
  const cv::Size size(1280, 720);
  const cv::Point2d at[] = {{1240.3, 360.6}, {30.7, 400.2}, {640.5, 15.4}, {1250.2, 700.8}};
  for (const cv::Point2d &p : at) {
    for (bool packed : {false, true}) {
      cv::Mat bgr = synth::water(size, 3);
      synth::paint_ellipse(bgr, synth::Ellipse{p.x, p.y, 150, 50, 0.4}, kRed);
      cv::Mat store;
      const FrameView v = packed ? bgr_view(bgr) : i420(bgr, store);
      const cv::Rect near(int(p.x) - 450, int(p.y) - 450, 900, 900);
      Detector reduced, full;
      const std::vector<Candidate> &got = reduced.detect(v, Settings(), 2.0, near, false, 300.0);
      const std::vector<Candidate> &want = full.detect(v, Settings(), 2.0, near);
      const std::string where = "boat at " + std::to_string(p.x) + "," + std::to_string(p.y) +
                                (packed ? " BGR" : " I420") + ", 1/" + std::to_string(reduced.reduction());
      ASSERT_FALSE(want.empty()) << where;
      ASSERT_FALSE(got.empty()) << where;
      EXPECT_EQ(reduced.reduction(), 2) << where;
      EXPECT_NEAR(got[0].centre.x, want[0].centre.x, 0.5) << where;
      EXPECT_NEAR(got[0].centre.y, want[0].centre.y, 0.5) << where;
      EXPECT_NEAR(got[0].area / want[0].area, 1.0, 0.02) << where;
      EXPECT_NEAR(got[0].length / want[0].length, 1.0, 0.02) << where;
      // The boat's box and pixels are the frame's, inside it.
      EXPECT_EQ(got[0].box & cv::Rect(0, 0, size.width, size.height), got[0].box) << where;
      EXPECT_EQ(got[0].pixels.size(), got[0].box.size()) << where;
      // The maps hold it where it is.
      EXPECT_EQ(reduced.mask().at<uchar>(cvRound(got[0].centre.y), cvRound(got[0].centre.x)), kStrong) << where;
    }
  }
  // Frames whose sides are not on whole blocks: the reduced part ends on
  // the frame's side all the same (its start moved on by what is left of a
  // block), and the boat cut by it is the one the full resolution gives.
  // At an odd side, where that would split a chroma sample, the reduced
  // part stops a pixel short, and the boat reaching past it is found at
  // full resolution.
  struct Odd {
    cv::Size size;
    double length;
    int k;
  };
  for (const Odd &o : {Odd{cv::Size(1366, 768), 460, 4}, Odd{cv::Size(1918, 1078), 300, 2},
                       Odd{cv::Size(1279, 719), 300, 1}}) {
    cv::Mat bgr = synth::water(o.size, 3);
    const cv::Point2d c(o.size.width - 10.3, o.size.height - 12.6);
    synth::paint_ellipse(bgr, synth::Ellipse{c.x, c.y, o.length / 2, o.length / 6, 0.3}, kRed);
    cv::Mat store;
    // (An odd size as BGR: this file's I420 frames are of even sizes.)
    const FrameView v = o.size.width % 2 ? bgr_view(bgr) : i420(bgr, store);
    const int pad = int(1.5 * o.length);
    const cv::Rect near(int(c.x) - pad, int(c.y) - pad, 2 * pad, 2 * pad);
    Detector reduced, full;
    const std::vector<Candidate> got = reduced.detect(v, Settings(), 2.0, near, false, o.length);
    const std::vector<Candidate> &want = full.detect(v, Settings(), 2.0, near);
    const std::string where = std::to_string(o.size.width) + "x" + std::to_string(o.size.height);
    EXPECT_EQ(reduced.reduction(), o.k) << where;
    ASSERT_FALSE(got.empty()) << where;
    ASSERT_FALSE(want.empty()) << where;
    EXPECT_EQ(got[0].box.br(), want[0].box.br()) << where;
    EXPECT_NEAR(got[0].centre.x, want[0].centre.x, 0.5) << where;
    EXPECT_NEAR(got[0].centre.y, want[0].centre.y, 0.5) << where;
    EXPECT_NEAR(got[0].area / want[0].area, 1.0, 0.02) << where;
  }
  // A window that barely reaches into the frame (a boat predicted past its
  // side) is worked out at full resolution.
  cv::Mat bgr = synth::water(size, 4);
  synth::paint_ellipse(bgr, synth::Ellipse{1275.0, 300.0, 150, 50, 0.0}, kRed);
  cv::Mat store;
  const FrameView v = i420(bgr, store);
  Detector reduced, full;
  const cv::Rect near(1270, 100, 900, 400);
  const std::vector<Candidate> got = reduced.detect(v, Settings(), 2.0, near, false, 300.0);
  EXPECT_EQ(reduced.reduction(), 1);
  const std::vector<Candidate> &want = full.detect(v, Settings(), 2.0, near);
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < got.size(); ++i) expect_same(got[i], want[i], "past the side");
}

TEST(DetectionWindow, ABlobReachingPastTheReducedPartIsFoundAtFullResolution) {
  // A window around a 300 px boat's prediction, as the tracker makes it,
  // and a 480 px boat 300 px away in it: its hull reaches past the reduced
  // part's margin, where the reduced frame would cut it. The window is
  // worked out at full resolution instead, and gives the whole boat.
  const cv::Size size(1920, 1080);
  cv::Mat bgr = synth::water(size, 5);
  synth::paint_ellipse(bgr, synth::Ellipse{1000.4, 540.6, 240, 80, 0.0}, kRed);
  cv::Mat store;
  const FrameView v = i420(bgr, store);
  const cv::Rect near(231, 71, 939, 939);  // around (700, 540) for a 300 px boat
  Detector reduced, full;
  const std::vector<Candidate> got = reduced.detect(v, Settings(), 2.0, near, false, 300.0);
  const std::vector<Candidate> &want = full.detect(v, Settings(), 2.0, near);
  EXPECT_EQ(reduced.reduction(), 1);
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < got.size(); ++i) expect_same(got[i], want[i], "cut");
  // A boat split by its dark deck at the reduced part's side: its bow
  // touches the window, its thin stern is cut by the side. Cut, the stern's
  // core is too small to be joined to the bow; whole, it is not. The core
  // the side cuts widens the bow's reach past it, as a window's side
  // would: the window at full resolution, the whole boat.
  for (int stern : {10, 30}) {
    cv::Mat split = synth::water(size, 5);
    cv::rectangle(split, cv::Rect(1086, 510, 80, 60), kRed, cv::FILLED);
    cv::rectangle(split, cv::Rect(1166, 520, 24, 40), cv::Scalar(20, 20, 20), cv::FILLED);
    cv::rectangle(split, cv::Rect(1190, 540 - stern / 2, 210, stern), kRed, cv::FILLED);
    const FrameView sv = i420(split, store);
    const std::vector<Candidate> both = reduced.detect(sv, Settings(), 2.0, near, false, 300.0);
    const std::vector<Candidate> &whole = full.detect(sv, Settings(), 2.0, near);
    const std::string where = "stern " + std::to_string(stern) + " px";
    EXPECT_EQ(reduced.reduction(), 1) << where;
    ASSERT_EQ(both.size(), whole.size()) << where;
    for (size_t i = 0; i < both.size(); ++i) expect_same(both[i], whole[i], where);
  }
  // The boat of the prediction's length, 100 px from it, is within the
  // reduced part.
  cv::Mat nearer = synth::water(size, 5);
  synth::paint_ellipse(nearer, synth::Ellipse{800.4, 540.6, 150, 50, 0.0}, kRed);
  const FrameView w = i420(nearer, store);
  const std::vector<Candidate> &within = reduced.detect(w, Settings(), 2.0, near, false, 300.0);
  EXPECT_EQ(reduced.reduction(), 2);
  ASSERT_FALSE(within.empty());
  EXPECT_NEAR(within[0].length, 300.0, 6.0);
}

TEST(DetectionWindow, ALargeWindowOfAFullColourFrameFindsASpeck) {
  // A frame with a colour for every pixel (BGR) is not looked at coarsely
  // in a tracking window: a red speck of 2 x 2 px at an odd place fails
  // the half-resolution tests, and the window still gives it.
  cv::Mat bgr = synth::water(cv::Size(1280, 720), 1);
  cv::rectangle(bgr, cv::Rect(641, 361, 2, 2), kRed, cv::FILLED);
  const FrameView v = bgr_view(bgr);
  Detector whole, near;
  const std::vector<Candidate> all = whole.detect(v, Settings(), 2.0, std::nullopt, true);
  const cv::Rect r(500, 220, 300, 300);
  const std::vector<Candidate> &got = near.detect(v, Settings(), 2.0, r);
  int touching = 0;
  for (const Candidate &c : all) {
    if ((c.core & r).empty()) continue;
    touching++;
    const Candidate *g = same_core(got, c);
    ASSERT_NE(g, nullptr) << "candidate at " << c.core;
    expect_same(*g, c, "speck");
  }
  EXPECT_GE(touching, 1);
}

TEST(DetectionWindow, AWindowJoinsHullsAsTheWholeFrameDoes) {
  // Two hulls that are one boat in the whole frame, seen from a window
  // around one of them: a long thin core the window cuts (its piece in the
  // window is too short to be joined), and a diagonal hull whose bounding
  // box, not its pixels, comes near a small core in the box's empty corner
  // (not joined in the whole frame). The window gives the whole frame's
  // candidates, and so does the search.
  const cv::Scalar shadow(15, 15, 15);
  for (int scene = 1; scene <= 2; ++scene) {
    SCOPED_TRACE("scene " + std::to_string(scene));
    cv::Mat bgr(720, 1280, CV_8UC3);
    std::mt19937 rng{uint32_t(scene)};
    std::normal_distribution<double> n(0, 3);
    for (int y = 0; y < bgr.rows; ++y)
      for (int x = 0; x < bgr.cols; ++x)
        bgr.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<uchar>(140 + n(rng)),
                                            cv::saturate_cast<uchar>(120 + n(rng)),
                                            cv::saturate_cast<uchar>(70 + n(rng)));
    cv::Rect a;
    if (scene == 1) {
      cv::rectangle(bgr, cv::Rect(390, 195, 80, 15), shadow, cv::FILLED);
      cv::rectangle(bgr, cv::Rect(460, 200, 100, 4), kRed, cv::FILLED);
      a = cv::Rect(400, 200, 40, 40);
    } else {
      cv::rectangle(bgr, cv::Rect(395, 195, 210, 210), shadow, cv::FILLED);
      cv::line(bgr, cv::Point(400, 399), cv::Point(599, 200), kRed, 4);
      a = cv::Rect(405, 205, 6, 6);
    }
    cv::rectangle(bgr, a, kRed, cv::FILLED);
    cv::Mat store;
    const FrameView v = i420(bgr, store);
    Detector whole, near, search;
    const std::vector<Candidate> all = whole.detect(v, Settings(), 2.0, std::nullopt, true);
    ASSERT_FALSE(all.empty());
    const std::vector<Candidate> &got = near.detect(v, Settings(), 2.0, a);
    ASSERT_FALSE(got.empty());
    expect_among(got, all, "near");
    const std::vector<Candidate> &found = search.detect(v, Settings(), 2.0, std::nullopt);
    ASSERT_EQ(found.size(), all.size());
    for (size_t i = 0; i < all.size(); ++i) expect_same(found[i], all[i], "search");
  }
}

TEST(DetectionWindow, AWindowOfMoreCoresThanAreDescribedGivesTheWholeFrames) {
  // 450 red specks of 2x2 px in a window, 100 red squares of 3x3 px outside
  // it: the whole frame describes its 400 largest cores (the 100 squares
  // and 300 of the specks), a window of the specks alone would describe 400
  // specks. The window gives way to the whole frame, so every candidate it
  // gives is one of the whole frame's.
  cv::Mat bgr = synth::water(cv::Size(640, 360), 7);
  const cv::Rect specks(20, 20, 8 * 21, 8 * 22);
  for (int k = 0; k < 450; ++k)
    cv::rectangle(bgr, cv::Rect(specks.x + 8 * (k % 21), specks.y + 8 * (k / 21), 2, 2), kRed, cv::FILLED);
  for (int k = 0; k < 100; ++k)
    cv::rectangle(bgr, cv::Rect(300 + 12 * (k % 20), 40 + 12 * (k / 20), 3, 3), kRed, cv::FILLED);
  cv::Mat store;
  const FrameView v = i420(bgr, store);
  Detector whole, near;
  const std::vector<Candidate> all = whole.detect(v, Settings(), 2.0, std::nullopt, true);
  ASSERT_EQ(all.size(), 400u);
  const std::vector<Candidate> &got = near.detect(v, Settings(), 2.0, specks);
  ASSERT_FALSE(got.empty());
  expect_among(got, all, "near");
}

TEST(DetectionSearch, CoarseLookFindsEveryCandidateOfTheWholeFrame) {
  for (const cv::Size size : {cv::Size(640, 360), cv::Size(1920, 1080)}) {
    for (uint32_t seed = 1; seed <= 4; ++seed) {
      cv::Mat store;
      const FrameView v = i420(busy_scene(size, seed), store);
      Detector whole, coarse;
      const std::vector<Candidate> all = whole.detect(v, Settings(), 2.0, std::nullopt, true);
      const std::vector<Candidate> &got = coarse.detect(v, Settings(), 2.0, std::nullopt);
      ASSERT_EQ(got.size(), all.size()) << "size " << size << " seed " << seed;
      for (size_t i = 0; i < all.size(); ++i) expect_same(got[i], all[i], "seed " + std::to_string(seed));
      const long area = window_area(coarse);
      // On open water with a few red things it looks at a fraction of the frame.
      if (size.width == 1920) {
        EXPECT_LT(area, size.area() / 4) << "seed " << seed;
      }
    }
  }
}

TEST(DetectionSearch, CoarseLookLeavesOutWaterTheBalanceTints) {
  // Blue-green water and, far off, a pale band the grey-world balance
  // (red gain about 1.3) turns into saturated red: after the balance it
  // passes every test of a strong pixel but the saturation as it came
  // (about 23, where paint has 80). The coarse look tests that too, so it
  // does not work out a third of the frame for it; it still finds the
  // boat and every candidate the whole frame gives.
  const cv::Size size(1920, 1080);
  for (uint32_t seed = 1; seed <= 3; ++seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> noise(0.0, 4.0);
    cv::Mat bgr(size, CV_8UC3);
    for (int y = 0; y < size.height; ++y)
      for (int x = 0; x < size.width; ++x) {
        const bool far = y < size.height / 3;
        const double b = far ? 150 : 110, g = far ? 150 : 100, r = far ? 165 : 45;
        bgr.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<uchar>(b + noise(rng)),
                                            cv::saturate_cast<uchar>(g + noise(rng)),
                                            cv::saturate_cast<uchar>(r + noise(rng)));
      }
    synth::Ellipse e;
    e.cx = 700.4 + 50 * seed;
    e.cy = 700.7;
    e.a = 12;
    e.b = 5;
    e.angle = 0.3;
    synth::paint_ellipse(bgr, e, kRed);
    cv::Mat store;
    const FrameView v = i420(bgr, store);
    Detector whole, coarse;
    const std::vector<Candidate> all = whole.detect(v, Settings(), 2.0, std::nullopt, true);
    // The band is strong after the balance alone: the raw floor is what
    // keeps it out of the whole frame's candidates as well.
    ASSERT_GT(whole.gate().gains[2], 1.2) << "seed " << seed;
    const std::vector<Candidate> &got = coarse.detect(v, Settings(), 2.0, std::nullopt);
    EXPECT_FALSE(coarse.dense()) << "seed " << seed;
    ASSERT_EQ(got.size(), all.size()) << "seed " << seed;
    ASSERT_FALSE(got.empty());
    EXPECT_NEAR(got[0].centre.x, e.cx, 1.0);
    EXPECT_NEAR(got[0].centre.y, e.cy, 1.0);
    for (size_t i = 0; i < all.size(); ++i) expect_same(got[i], all[i], "seed " + std::to_string(seed));
    EXPECT_LT(window_area(coarse), size.area() / 50) << "seed " << seed;
  }
}

TEST(DetectionSearch, NothingRedMeansAlmostNothingWorkedOut) {
  cv::Mat store;
  const FrameView v = i420(synth::water(cv::Size(1280, 720), 5), store);
  Detector d;
  EXPECT_TRUE(d.detect(v, Settings(), 2.0, std::nullopt).empty());
  EXPECT_LT(window_area(d), 1280 * 720 / 20);
}

namespace {

// Runs a tracker that works in windows and one that works out every pixel
// over `n` frames of `scene` and checks that they report the same pose in
// every frame, bit for bit. Returns, for each frame, whether the fast one
// was tracking and the area of the windows it worked out. Both work at the
// frame's resolution (a close boat's reduced one is checked below).
std::vector<std::pair<bool, long>> same_as_every_pixel(int n, const std::function<cv::Mat(int)> &scene) {
  HybridTracker fast, full;
  fast.set_full_resolution(true);
  full.set_exhaustive(true);
  std::vector<std::pair<bool, long>> out;
  for (int i = 0; i < n; ++i) {
    cv::Mat store;
    const FrameView v = i420(scene(i), store);
    const Pose a = fast.step(v, i * kDt, Settings(), std::nullopt);
    const Pose b = full.step(v, i * kDt, Settings(), std::nullopt);
    SCOPED_TRACE("frame " + std::to_string(i));
    expect_same_pose(a, b);
    EXPECT_EQ(fast.reason(), full.reason());
    out.emplace_back(a.state == State::Tracking, window_area(fast.detector()));
  }
  return out;
}

}  // namespace

TEST(DetectionTracker, WindowsGiveTheSamePosesAsEveryPixel) {
  // A boat crossing busy water, lost behind nothing and found again.
  const cv::Size size(640, 360);
  const auto frames = same_as_every_pixel(60, [&](int i) {
    cv::Mat bgr = synth::water(size, uint32_t(100 + i));
    for (int k = 0; k < 5; ++k)
      cv::circle(bgr, cv::Point(60 + 120 * k, 300), 3, kRed, cv::FILLED);  // still buoys
    const synth::Ellipse e{100.3 + 6.0 * i, 150.6 + 1.5 * i, 16, 6, 0.25};
    if (i < 35 || i > 40) synth::paint_ellipse(bgr, e, kRed);  // hidden for six frames
    return bgr;
  });
  for (int i = 11; i < int(frames.size()); ++i)
    if (frames[i].first) {
      EXPECT_LT(frames[i].second, size.area() / 4) << "frame " << i;  // a window, not the frame
    }
}

TEST(DetectionTracker, ACloseBoatGivesTheSamePosesAsEveryPixel) {
  // A boat 240 px long at 1080p, crossing busy water: its tracking window
  // is looked at coarsely first.
  const auto frames = same_as_every_pixel(
      30, [&](int i) { return close_boat_scene(i, 300, 900, 600.3, 450.6, 120, 40, 0.0); });
  // The window around a 240 px boat is about 750 px across (560 000 px);
  // what is worked out of it is the boat's own tiles, then the boat's
  // whole reach (they cut it).
  int coarse = 0;
  for (const auto &f : frames)
    if (f.first && f.second < 300 * 1000) coarse++;
  EXPECT_GE(coarse, 20);
}

TEST(DetectionTracker, ACloseBoatAtAReducedResolutionIsWhereItIsAtFullResolution) {
  // Boats 240 and 440 px long at 1080p, crossing busy water past still
  // buoys: tracked at half and at a quarter of the resolution, the pose
  // stays within a quarter of a percent of the boat's length (measured:
  // 0.12 px at half, 0.6 px at a quarter), a hundredth of a radian (0.003,
  // 0.004) and 2 % of the size (1.0 %, 0.8 %) of the pose at full
  // resolution, and less is worked out.
  struct Case {
    double a, b;
    int k;
  };
  for (const Case &k : {Case{120, 40, 2}, Case{220, 70, 4}}) {
    HybridTracker reduced, full;
    full.set_full_resolution(true);
    double worst_x = 0, worst_theta = 0, worst_size = 0;
    int at_k = 0;
    long area_reduced = 0, area_full = 0;
    for (int i = 0; i < 30; ++i) {
      const cv::Mat bgr = close_boat_scene(i, 500, 950, 700.3, 480.6, k.a, k.b, 0.01);
      cv::Mat store;
      const FrameView v = i420(bgr, store);
      const Pose a = reduced.step(v, i * kDt, Settings(), std::nullopt);
      const Pose b = full.step(v, i * kDt, Settings(), std::nullopt);
      SCOPED_TRACE("boat " + std::to_string(int(2 * k.a)) + " px, frame " + std::to_string(i));
      ASSERT_EQ(a.state, b.state);
      EXPECT_EQ(reduced.reason(), full.reason());
      if (!a.tracking()) continue;
      worst_x = std::max(worst_x, std::hypot(a.x - b.x, a.y - b.y));
      worst_theta = std::max(worst_theta, std::abs(fold_axis(a.theta - b.theta)));
      worst_size = std::max({worst_size, std::abs(a.width / b.width - 1), std::abs(a.height / b.height - 1)});
      EXPECT_NEAR(a.confidence, b.confidence, 0.02);
      if (reduced.detector().reduction() == k.k) {
        ++at_k;
        area_reduced += window_area(reduced.detector());
        area_full += window_area(full.detector());
      }
    }
    EXPECT_GE(at_k, 25);
    // The windows are given in the frame's pixels; each pixel worked out
    // stands for k x k of them.
    EXPECT_LT(area_reduced / (k.k * k.k), area_full / 2);
    EXPECT_LT(worst_x, 0.0025 * 2 * k.a);
    EXPECT_LT(worst_theta, 0.01);
    EXPECT_LT(worst_size, 0.02);
    std::printf("boat %d px at 1/%d: worst %.3f px, %.5f rad, %.4f of the size; %d frames\n", int(2 * k.a), k.k,
                worst_x, worst_theta, worst_size, at_k);
  }
}
