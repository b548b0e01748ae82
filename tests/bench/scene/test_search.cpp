// The hybrid search's coarse look (src/detection.h) on the benchmark's own
// renders at 1920x1080, against the whole frame worked out pixel by pixel:
// on open water with a shore it finds every candidate the whole frame
// gives; on brown flood water and in a close nadir view, where near-hull
// colour is almost everywhere, it looks strictly, works out a small part of
// the frame and still finds every candidate that could be taken as the boat.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "detection.h"
#include "frame.h"
#include "render.h"
#include "settings.h"
#include "suite.h"
#include "tracker.h"

using namespace usvpose;

namespace {

constexpr double kMinArea = 2.0;    // the tracker's (src/tracker.cpp)
constexpr double kTakeable = 128;   // a hypothesis's paint (vivid) to be taken
constexpr double kMinSeedArea = 3;  // strong pixels a hypothesis needs
const cv::Size kSize(1920, 1080);

struct Rendered {
  cv::Mat store;  // I420
  FrameView view;
  scene::Truth truth;
};

Rendered render(const std::string &name, uint32_t seed, int index) {
  const std::optional<scene::Scene> sc = scene::make_scene(name, seed);
  EXPECT_TRUE(sc.has_value()) << name;
  const scene::Renderer renderer(*sc, kSize, seed);
  const scene::Frame f = renderer.render(index);
  Rendered r;
  r.truth = f.truth;
  cv::cvtColor(f.bgr, r.store, cv::COLOR_BGR2YUV_I420);
  const int w = kSize.width, h = kSize.height;
  r.view.format = PixelFormat::I420;
  r.view.width = w;
  r.view.height = h;
  r.view.planes[0] = cv::Mat(h, w, CV_8UC1, r.store.data);
  r.view.planes[1] = cv::Mat(h / 2, w / 2, CV_8UC1, r.store.data + w * h);
  r.view.planes[2] = cv::Mat(h / 2, w / 2, CV_8UC1, r.store.data + w * h * 5 / 4);
  return r;
}

const Candidate *same(const std::vector<Candidate> &in, const Candidate &c) {
  for (const Candidate &o : in)
    if (o.core == c.core && o.strong == c.strong && o.area == c.area && o.centre == c.centre &&
        o.length == c.length && o.theta == c.theta && o.vivid == c.vivid &&
        o.appearance == c.appearance)
      return &o;
  return nullptr;
}

long window_area(const Detector &d) {
  long a = 0;
  for (const cv::Rect &w : d.windows()) a += w.area();
  return a;
}

// The whole frame's candidates, and the coarse look's.
struct Both {
  std::vector<Candidate> all, got;
  bool dense = false;
  long area = 0;
};

Both detect_both(const FrameView &v) {
  Detector whole, coarse;
  Both b;
  b.all = whole.detect(v, Settings(), kMinArea, std::nullopt, true);
  b.got = coarse.detect(v, Settings(), kMinArea, std::nullopt);
  b.dense = coarse.dense();
  b.area = window_area(coarse);
  return b;
}

// The boat's candidate: the largest whose centre lies in the truth's box.
const Candidate *boat(const std::vector<Candidate> &cands, const scene::Truth &t) {
  const Candidate *b = nullptr;
  for (const Candidate &c : cands)
    if (t.bbox.contains(cv::Point(int(c.centre.x), int(c.centre.y))) && (!b || c.area > b->area)) b = &c;
  return b;
}

}  // namespace

TEST(CoarseLook, OpenWaterWithAShoreFindsEveryCandidate) {
  // trial3: the shore's roofs and the far water the balance tints pink
  // (unencoded, the render's grain makes this frame dense too).
  const Rendered r = render("trial3", 1, 0);
  const Both b = detect_both(r.view);
  ASSERT_EQ(b.got.size(), b.all.size());
  for (const Candidate &c : b.all) EXPECT_NE(same(b.got, c), nullptr) << "at " << c.core;
  const Candidate *c = boat(b.all, r.truth);
  ASSERT_NE(c, nullptr);
  EXPECT_LT(std::hypot(c->centre.x - r.truth.x, c->centre.y - r.truth.y), 2.0);
}

TEST(CoarseLook, NearHullColourEverywhereLooksStrictly) {
  for (const char *name : {"exit", "nadir"}) {
    SCOPED_TRACE(name);
    const Rendered r = render(name, 2, 0);
    ASSERT_TRUE(r.truth.visible);
    const Both b = detect_both(r.view);
    // The loosened tests pass over most of the frame; the strict look
    // works out a small part of it.
    EXPECT_TRUE(b.dense);
    EXPECT_LT(b.area, kSize.area() / 6);
    const Candidate *c = boat(b.all, r.truth);
    ASSERT_NE(c, nullptr);
    EXPECT_NE(same(b.got, *c), nullptr);
    // Every candidate that could be taken is found, as the whole frame
    // gives it; what is missed is a speck smaller than a half-resolution
    // sample.
    int takeable = 0;
    for (const Candidate &c : b.all) {
      if (c.vivid < kTakeable || c.strong < kMinSeedArea) continue;
      ++takeable;
      EXPECT_NE(same(b.got, c), nullptr) << "at " << c.core << " strong " << c.strong;
    }
    EXPECT_GT(takeable, 0);
    for (const Candidate &c : b.got) EXPECT_NE(same(b.all, c), nullptr) << "at " << c.core;
  }
}

TEST(CoarseLook, ACloseBoatsWindowOnNearHullColourLooksStrictly) {
  // A close boat's tracking window (a boat of 100-200 px, looked for at
  // full resolution) where the loosened tests pass almost everywhere: the
  // strict look, as a dense search's; the boat's candidate and every one
  // that could be taken are the whole frame's, and less than half of the
  // window is worked out (most of it the boat's own reach). Looking for
  // any blob (no boat length), the window is worked out as it is.
  for (int index : {55, 60}) {
    SCOPED_TRACE("nadir frame " + std::to_string(index));
    const Rendered r = render("nadir", 2, index);
    ASSERT_TRUE(r.truth.visible);
    const cv::Rect b = r.truth.bbox;
    // As large as the tracker's (a boat length and a half around the boat).
    const int pad = int(1.5 * std::max(b.width, b.height));
    const cv::Rect near(b.x - pad, b.y - pad, b.width + 2 * pad, b.height + 2 * pad);
    const cv::Rect window = near & cv::Rect(cv::Point(0, 0), kSize);
    Detector whole, close, any;
    const std::vector<Candidate> all = whole.detect(r.view, Settings(), kMinArea, std::nullopt, true);
    const std::vector<Candidate> got = close.detect(r.view, Settings(), kMinArea, near, false, 150.0);
    ASSERT_EQ(close.reduction(), 1);
    any.detect(r.view, Settings(), kMinArea, near);
    EXPECT_GE(2 * window_area(any), window.area());
    EXPECT_LT(2 * window_area(close), window.area());
    std::printf("%d x %d px boat: window %d px, worked out %ld, looking for any blob %ld\n", b.width, b.height,
                window.area(), window_area(close), window_area(any));
    const Candidate *c = boat(all, r.truth);
    ASSERT_NE(c, nullptr);
    EXPECT_NE(same(got, *c), nullptr);
    for (const Candidate &o : all) {
      if (o.vivid < kTakeable || o.strong < kMinSeedArea || (o.core & near).empty()) continue;
      EXPECT_NE(same(got, o), nullptr) << "at " << o.core << " strong " << o.strong;
    }
    for (const Candidate &o : got) EXPECT_NE(same(all, o), nullptr) << "at " << o.core;
  }
}

TEST(CoarseLook, ACloseBoatTrackedOnNearHullColourIsTrackedAsByEveryPixel) {
  // nadir's close boat (200-290 px) on glittering water, tracked at full
  // resolution: where its window's loosened look marks most of it, the
  // strict look decides what is worked out. The poses are those of a
  // tracker that works out every pixel, bit for bit, and most tracked
  // frames work out less than a fifth of the frame (the window is about a
  // third of it).
  HybridTracker fast, every;
  fast.set_full_resolution(true);
  every.set_exhaustive(true);
  int tracked = 0, small = 0;
  for (int i = 40; i < 62; ++i) {
    const Rendered r = render("nadir", 2, i);
    const int64_t t = int64_t(i) * 33'333'333;
    const Pose a = fast.step(r.view, t, Settings(), std::nullopt);
    const Pose b = every.step(r.view, t, Settings(), std::nullopt);
    SCOPED_TRACE("frame " + std::to_string(i));
    ASSERT_EQ(a.state, b.state);
    EXPECT_EQ(a.x, b.x);
    EXPECT_EQ(a.y, b.y);
    EXPECT_EQ(a.theta, b.theta);
    EXPECT_EQ(a.width, b.width);
    EXPECT_EQ(a.confidence, b.confidence);
    if (!a.tracking()) continue;
    ++tracked;
    if (5 * window_area(fast.detector()) < kSize.area()) ++small;
  }
  std::printf("%d tracked frames, %d of them working out less than a fifth of the frame\n", tracked, small);
  EXPECT_GE(tracked, 18);
  EXPECT_GE(2 * small, tracked);
}
