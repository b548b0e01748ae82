// Core unit tests: hue wrap-around, pixel formats, degenerate inputs, angle
// folding and the YUV matrices.
#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "color.h"
#include "common.h"
#include "orientation.h"

using namespace usvpose;
using namespace usvpose::test;

namespace {

// A copy of `m` in a Mat whose rows are padded: a ROI of a wider buffer, so
// step > cols * elemSize and the data is not continuous.
cv::Mat padded(const cv::Mat &m) {
  cv::Mat big(m.rows + 3, m.cols + 13, m.type(), cv::Scalar::all(0xA5));
  cv::Mat roi = big(cv::Rect(5, 2, m.cols, m.rows));
  m.copyTo(roi);
  return roi;
}

bool all_finite(const Pose &p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.theta) &&
         std::isfinite(p.confidence) && std::isfinite(p.width) && std::isfinite(p.height) &&
         (!p.heading || std::isfinite(*p.heading));
}

cv::Vec3b bgr_of_hsv(int h, int s, int v) {
  cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(h, s, v)), bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  return bgr.at<cv::Vec3b>(0, 0);
}

cv::Mat scene_in(const synth::Ellipse &e, const cv::Vec3b &colour, const cv::Size &size = kFrame) {
  cv::Mat f = synth::water(size, 7);
  synth::paint_ellipse(f, e, cv::Scalar(colour[0], colour[1], colour[2]));
  return f;
}

const synth::Ellipse kBig{321.37, 238.61, 40.0, 16.0, 0.4};

Pose track(const cv::Mat &bgr, const Settings &s, const synth::Ellipse &e = kBig) {
  PoseEstimator est;
  if (s.algorithm == Algorithm::Histogramming) est.select(inner_box(e));
  return est.process(bgr_view(bgr), s);
}

// ---------------------------------------------------------------------------
// 2. Hue wrap-around

TEST(HueWrap, ThresholdFunctionWrapsThroughZero) {
  const int hues[] = {0, 5, 10, 11, 30, 159, 160, 175, 179};
  cv::Mat hsv(1, int(std::size(hues)), CV_8UC3);
  for (size_t i = 0; i < std::size(hues); ++i) hsv.at<cv::Vec3b>(0, int(i)) = cv::Vec3b(hues[i], 200, 200);
  Settings s;  // 160..10
  cv::Mat mask;
  hsv_threshold(hsv, s, mask);
  const int want_red[] = {255, 255, 255, 0, 0, 0, 255, 255, 255};
  for (size_t i = 0; i < std::size(hues); ++i)
    EXPECT_EQ(mask.at<uchar>(0, int(i)), want_red[i]) << "hue " << hues[i] << " with 160..10";

  s.hue_min = 20;
  s.hue_max = 40;
  hsv_threshold(hsv, s, mask);
  for (size_t i = 0; i < std::size(hues); ++i)
    EXPECT_EQ(mask.at<uchar>(0, int(i)), hues[i] == 30 ? 255 : 0) << "hue " << hues[i] << " with 20..40";

  // The S/V gate still applies inside the hue range.
  hsv.at<cv::Vec3b>(0, 1) = cv::Vec3b(5, 57, 200);  // S just under 58
  hsv.at<cv::Vec3b>(0, 2) = cv::Vec3b(10, 200, 80);  // V just under 81
  s = Settings();
  hsv_threshold(hsv, s, mask);
  EXPECT_EQ(mask.at<uchar>(0, 1), 0);
  EXPECT_EQ(mask.at<uchar>(0, 2), 0);
}

struct HueCase {
  int hue;
  int range_min, range_max;
  bool found;
};

void PrintTo(const HueCase &c, std::ostream *os) {
  *os << "hue " << c.hue << " in " << c.range_min << ".." << c.range_max;
}

class HueWrapScene : public ::testing::TestWithParam<HueCase> {};

TEST_P(HueWrapScene, ThresholdingFindsItOnlyInItsRange) {
  const HueCase c = GetParam();
  const cv::Mat f = scene_in(kBig, bgr_of_hsv(c.hue, 220, 220));
  Settings s = with(Algorithm::Thresholding);  // not the default (hybrid)
  s.hue_min = c.range_min;
  s.hue_max = c.range_max;
  // The object really has that hue where the estimator looks at it.
  cv::Mat hsv;
  to_equalized_hsv(f, s, hsv);
  const int seen = hsv.at<cv::Vec3b>(int(std::lround(kBig.cy)), int(std::lround(kBig.cx)))[0];
  EXPECT_LE(std::abs(seen - c.hue), 2) << "painted hue " << c.hue << " reads " << seen;

  const Pose p = track(f, s);
  if (!c.found) {
    EXPECT_EQ(p.state, State::Searching);
    return;
  }
  ASSERT_TRUE(p.tracking()) << state_name(p.state);
  EXPECT_LE(centre_error(p, kBig), kCentreTol);
  EXPECT_LE(axis_error(p.theta, kBig.angle), kThetaTol);
}

INSTANTIATE_TEST_SUITE_P(Core, HueWrapScene,
                         ::testing::Values(HueCase{175, 160, 10, true}, HueCase{5, 160, 10, true},
                                           HueCase{175, 20, 40, false}, HueCase{5, 20, 40, false},
                                           HueCase{60, 50, 70, true}, HueCase{60, 160, 10, false}),
                         [](const auto &info) {
                           const HueCase &c = info.param;
                           return "hue" + std::to_string(c.hue) + "_in_" +
                                  std::to_string(c.range_min) + "_" + std::to_string(c.range_max);
                         });

// Histogramming has no hue range: its model is the selection's hue, so it
// finds an object of any hue, with the same pose whatever hue-min/max say.
TEST(HueWrap, HistogrammingIgnoresTheHueRange) {
  for (int hue : {175, 5, 60}) {
    SCOPED_TRACE(::testing::Message() << "hue " << hue);
    const cv::Mat f = scene_in(kBig, bgr_of_hsv(hue, 220, 220));
    Settings s = with(Algorithm::Histogramming);
    const Pose ref = track(f, s);
    ASSERT_TRUE(ref.tracking()) << state_name(ref.state);
    EXPECT_LE(centre_error(ref, kBig), kCentreTol);
    EXPECT_LE(axis_error(ref.theta, kBig.angle), kThetaTol);
    s.hue_min = 20;
    s.hue_max = 40;
    const Pose p = track(f, s);
    ASSERT_TRUE(p.tracking());
    EXPECT_EQ(p.x, ref.x);
    EXPECT_EQ(p.y, ref.y);
    EXPECT_EQ(p.theta, ref.theta);
  }
}

// ---------------------------------------------------------------------------
// 3. Pixel formats

const PixelFormat kAllFormats[] = {PixelFormat::BGR,  PixelFormat::I420, PixelFormat::NV12,
                                   PixelFormat::RGB,  PixelFormat::BGRx, PixelFormat::RGBx,
                                   PixelFormat::xBGR, PixelFormat::xRGB, PixelFormat::BGRA,
                                   PixelFormat::RGBA};

// How the test frames' chroma is subsampled. to_bgr() upsamples each chroma
// plane by exactly 2 with linear interpolation, i.e. it takes chroma sample i
// to sit at the centre of luma pixels 2i and 2i+1 (JPEG / MPEG-1 siting).
enum class Chroma {
  Centred,  // the mean of each 2x2 block: what to_bgr() assumes
  Point,    // cv::cvtColor's own I420: the top-left pixel of each 2x2 block
};

// Y, U, V planes of `bgr` in BT.601 limited range as cv::cvtColor's
// COLOR_BGR2YUV_I420 computes them. Odd sizes are padded by replicating the
// last row/column, so the chroma planes are ((w+1)/2, (h+1)/2) and the luma
// plane is the original size.
void i420_planes(const cv::Mat &bgr, Chroma chroma, cv::Mat &y, cv::Mat &u, cv::Mat &v) {
  const int w = bgr.cols, h = bgr.rows, we = w + (w & 1), he = h + (h & 1);
  const int cw = we / 2, ch = he / 2;
  cv::Mat even;
  cv::copyMakeBorder(bgr, even, 0, he - h, 0, we - w, cv::BORDER_REPLICATE);
  cv::Mat yuv;
  cv::cvtColor(even, yuv, cv::COLOR_BGR2YUV_I420);
  ASSERT_EQ(yuv.rows, he * 3 / 2);
  ASSERT_TRUE(yuv.isContinuous());
  y = yuv(cv::Rect(0, 0, w, h)).clone();
  if (chroma == Chroma::Point) {
    u = cv::Mat(ch, cw, CV_8UC1, yuv.ptr(he)).clone();
    v = cv::Mat(ch, cw, CV_8UC1, yuv.ptr(he) + cw * ch).clone();
    return;
  }
  // cvtColor of the frame scaled up 2x (nearest) gives every pixel's own U
  // and V; their 2x2 means are the centred samples.
  cv::Mat big, big_yuv;
  cv::resize(even, big, cv::Size(2 * we, 2 * he), 0, 0, cv::INTER_NEAREST);
  cv::cvtColor(big, big_yuv, cv::COLOR_BGR2YUV_I420);
  const cv::Mat full_u(he, we, CV_8UC1, big_yuv.ptr(2 * he));
  const cv::Mat full_v(he, we, CV_8UC1, big_yuv.ptr(2 * he) + we * he);
  cv::resize(full_u, u, cv::Size(cw, ch), 0, 0, cv::INTER_AREA);
  cv::resize(full_v, v, cv::Size(cw, ch), 0, 0, cv::INTER_AREA);
}

// `bgr` in format `f`, every plane with padded rows.
FrameView view_as(const cv::Mat &bgr, PixelFormat f, Chroma chroma = Chroma::Centred) {
  FrameView view;
  view.format = f;
  view.width = bgr.cols;
  view.height = bgr.rows;
  switch (f) {
    case PixelFormat::BGR: view.planes[0] = padded(bgr); break;
    case PixelFormat::RGB: {
      cv::Mat rgb;
      cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
      view.planes[0] = padded(rgb);
      break;
    }
    case PixelFormat::I420:
    case PixelFormat::NV12: {
      cv::Mat y, u, v;
      i420_planes(bgr, chroma, y, u, v);
      view.planes[0] = padded(y);
      if (f == PixelFormat::I420) {
        view.planes[1] = padded(u);
        view.planes[2] = padded(v);
      } else {
        cv::Mat uv;
        const cv::Mat ch[] = {u, v};
        cv::merge(ch, 2, uv);
        view.planes[1] = padded(uv);
      }
      break;
    }
    default: {
      // Source channels: 0 B, 1 G, 2 R of `bgr`, 3 the filler (x = junk
      // that must be ignored, A = opaque).
      const bool alpha = f == PixelFormat::BGRA || f == PixelFormat::RGBA;
      const cv::Mat filler(bgr.size(), CV_8UC1, cv::Scalar(alpha ? 255 : 0x5A));
      const cv::Mat src[] = {bgr, filler};
      cv::Mat out(bgr.size(), CV_8UC4);
      std::vector<int> pairs;
      switch (f) {
        case PixelFormat::BGRx:
        case PixelFormat::BGRA: pairs = {0, 0, 1, 1, 2, 2, 3, 3}; break;
        case PixelFormat::RGBx:
        case PixelFormat::RGBA: pairs = {2, 0, 1, 1, 0, 2, 3, 3}; break;
        case PixelFormat::xBGR: pairs = {3, 0, 0, 1, 1, 2, 2, 3}; break;
        case PixelFormat::xRGB: pairs = {3, 0, 2, 1, 1, 2, 0, 3}; break;
        default: ADD_FAILURE() << "unhandled format";
      }
      cv::mixChannels(src, 2, &out, 1, pairs.data(), pairs.size() / 2);
      view.planes[0] = padded(out);
      break;
    }
  }
  for (const cv::Mat &p : view.planes) {
    if (p.empty()) continue;
    EXPECT_GT(p.step[0], size_t(p.cols) * p.elemSize()) << "plane rows are not padded";
  }
  return view;
}

TEST(PixelFormats, PackedRgbConvertsExactly) {
  const cv::Mat bgr = synth::scene(kFrame, kBig, 3);
  for (PixelFormat f : kAllFormats) {
    if (is_yuv(f)) continue;
    SCOPED_TRACE(format_name(f));
    const FrameView view = view_as(bgr, f);
    EXPECT_EQ(view.planes[0].channels(), channels(f));
    cv::Mat scratch;
    const cv::Mat out = to_bgr(view, scratch);
    ASSERT_EQ(out.type(), CV_8UC3);
    ASSERT_EQ(out.size(), bgr.size());
    EXPECT_EQ(cv::norm(out, bgr, cv::NORM_INF), 0.0);
  }
}

// A BGR frame is used in place; the next frame of another format is
// converted into the estimator's own scratch image, never into the memory of
// the BGR frame before it (which a GStreamer pipeline may still be showing).
TEST(PixelFormats, ConversionNeverWritesIntoAnEarlierBgrFrame) {
  const cv::Mat bgr = synth::scene(kFrame, kBig, 3);
  for (PixelFormat f : kAllFormats) {
    if (f == PixelFormat::BGR) continue;
    SCOPED_TRACE(format_name(f));
    const FrameView first = view_as(bgr, PixelFormat::BGR);
    const cv::Mat before = first.planes[0].clone();
    PoseEstimator est;
    const Settings s = with(Algorithm::Thresholding);  // as before hybrid became the default
    est.process(first, s);
    est.process(view_as(synth::water(kFrame, 9), f), s);
    EXPECT_EQ(cv::norm(first.planes[0], before, cv::NORM_INF), 0.0);
    cv::Mat scratch;
    EXPECT_EQ(to_bgr(first, scratch).data, first.planes[0].data);  // no copy
    EXPECT_TRUE(scratch.empty());
  }
}

TEST(PixelFormats, YuvConvertsCloseToTheSource) {
  // Flat areas (away from chroma edges) come back within a few code values.
  const cv::Mat bgr = synth::scene(kFrame, kBig, 3);
  for (PixelFormat f : {PixelFormat::I420, PixelFormat::NV12}) {
    SCOPED_TRACE(format_name(f));
    cv::Mat scratch;
    const cv::Mat out = to_bgr(view_as(bgr, f), scratch);
    ASSERT_EQ(out.type(), CV_8UC3);
    ASSERT_EQ(out.size(), bgr.size());
    const cv::Rect inside(int(kBig.cx) - 5, int(kBig.cy) - 3, 10, 6);
    EXPECT_LE(cv::norm(out(inside), bgr(inside), cv::NORM_INF), 4.0);
    cv::Mat diff;
    cv::absdiff(out, bgr, diff);
    EXPECT_LE(cv::mean(diff)[0], 3.0);
  }
}

// Several placements: centre, near each edge, various angles and sizes.
const synth::Ellipse kPlacements[] = {kBig,
                                      {150.62, 120.21, 30, 12, -1.2},
                                      {500.33, 380.84, 25, 10, 0.9},
                                      {321.5, 60.3, 50, 20, 1.5},
                                      {70.8, 400.45, 20, 8, -0.35}};

class FormatPose : public ::testing::TestWithParam<std::tuple<PixelFormat, Algorithm>> {};

TEST_P(FormatPose, SameAsBgr) {
  const auto [f, alg] = GetParam();
  const Settings s = with(alg);
  for (const synth::Ellipse &e : kPlacements) {
    SCOPED_TRACE(::testing::Message() << "ellipse at " << e.cx << "," << e.cy << " angle " << e.angle);
    const cv::Mat bgr = synth::scene(kFrame, e, 3);
    const Pose ref = track(bgr, s, e);
    ASSERT_TRUE(ref.tracking());
    ASSERT_LE(centre_error(ref, e), kCentreTol);

    PoseEstimator est;
    if (alg == Algorithm::Histogramming) est.select(inner_box(e));
    const Pose p = est.process(view_as(bgr, f), s);
    ASSERT_TRUE(p.tracking()) << state_name(p.state);
    EXPECT_LE(std::fabs(p.x - ref.x), 0.5);
    EXPECT_LE(std::fabs(p.y - ref.y), 0.5);
    EXPECT_LE(axis_error(p.theta, ref.theta), 0.02);
  }
}

INSTANTIATE_TEST_SUITE_P(Core, FormatPose,
                         ::testing::Combine(::testing::ValuesIn(kAllFormats),
                                            ::testing::Values(Algorithm::Thresholding,
                                                              Algorithm::Histogramming)),
                         [](const auto &info) {
                           return std::string(format_name(std::get<0>(info.param))) + "_" +
                                  algorithm_name(std::get<1>(info.param));
                         });

// cv::cvtColor's own I420 takes each chroma sample from the top-left pixel
// of its 2x2 block, half a pixel up and left of where to_bgr() puts it, and
// aliased: the red edge moves in the chroma by up to a pixel. The pose then
// differs from the BGR one by up to ~0.95 px (measured on 40 random
// placements), so the 0.5 px agreement above needs centred chroma; what
// still holds with point-sampled chroma is the 1 px centre target itself.
TEST(PixelFormats, PointSampledChromaStillMeetsTheCentreTarget) {
  double worst = 0.0;
  for (PixelFormat f : {PixelFormat::I420, PixelFormat::NV12}) {
    for (Algorithm alg : {Algorithm::Thresholding, Algorithm::Histogramming}) {
      for (const synth::Ellipse &e : kPlacements) {
        SCOPED_TRACE(::testing::Message() << format_name(f) << " " << algorithm_name(alg)
                                          << " ellipse at " << e.cx << "," << e.cy);
        const cv::Mat bgr = synth::scene(kFrame, e, 3);
        PoseEstimator est;
        if (alg == Algorithm::Histogramming) est.select(inner_box(e));
        const Pose p = est.process(view_as(bgr, f, Chroma::Point), with(alg));
        ASSERT_TRUE(p.tracking()) << state_name(p.state);
        EXPECT_LE(centre_error(p, e), kCentreTol);
        EXPECT_LE(axis_error(p.theta, e.angle), kThetaTol);
        worst = std::max(worst, centre_error(p, e));
      }
    }
  }
  RecordProperty("worst_centre_error_px", std::to_string(worst));
}

// An odd-sized frame converts exactly like the even frame one pixel larger
// (its chroma planes are the same), cropped: chroma sample i always covers
// luma pixels 2i and 2i+1, whatever the width.
TEST(PixelFormats, OddYuvIsTheCropOfTheEvenFrame) {
  const cv::Size odd(641, 481), even(642, 482);
  const cv::Mat bgr = synth::scene(even, {400.3, 300.7, 40, 16, 0.6}, 9);
  for (PixelFormat f : {PixelFormat::I420, PixelFormat::NV12}) {
    SCOPED_TRACE(format_name(f));
    FrameView big = view_as(bgr, f);
    FrameView small = big;
    small.width = odd.width;
    small.height = odd.height;
    small.planes[0] = big.planes[0](cv::Rect(cv::Point(0, 0), odd));
    cv::Mat scratch_a, scratch_b;
    const cv::Mat a = to_bgr(big, scratch_a), b = to_bgr(small, scratch_b);
    ASSERT_EQ(b.size(), odd);
    EXPECT_EQ(cv::norm(a(cv::Rect(cv::Point(0, 0), odd)), b, cv::NORM_INF), 0.0);
  }
}

// Odd frame sizes: chroma planes of ((w+1)/2, (h+1)/2). The object is placed
// both at the centre and near the far corner, where a chroma plane scaled
// by (w+1)/2 -> w instead of exactly 2 is most misaligned (up to 1.3 px of
// pose error before to_bgr() scaled by exactly 2 and cropped).
struct OddCase {
  cv::Size size;
  synth::Ellipse e;
};

void PrintTo(const OddCase &c, std::ostream *os) {
  *os << c.size.width << "x" << c.size.height << ", ellipse at " << c.e.cx << "," << c.e.cy;
}

class OddSizeYuv : public ::testing::TestWithParam<std::tuple<OddCase, PixelFormat>> {};

TEST_P(OddSizeYuv, SameAsBgr) {
  const auto [c, f] = GetParam();
  for (Algorithm alg : {Algorithm::Thresholding, Algorithm::Histogramming}) {
    SCOPED_TRACE(algorithm_name(alg));
    const Settings s = with(alg);
    cv::Mat bgr = synth::water(c.size, 5);
    synth::paint_ellipse(bgr, c.e, cv::Scalar(30, 30, 210));
    const Pose ref = track(bgr, s, c.e);
    ASSERT_TRUE(ref.tracking());
    ASSERT_LE(centre_error(ref, c.e), kCentreTol);

    const FrameView view = view_as(bgr, f);
    ASSERT_EQ(view.planes[1].cols, (c.size.width + 1) / 2);
    ASSERT_EQ(view.planes[1].rows, (c.size.height + 1) / 2);
    if (f == PixelFormat::I420) {
      ASSERT_EQ(view.planes[2].size(), view.planes[1].size());
    }
    cv::Mat scratch;
    const cv::Mat out = to_bgr(view, scratch);
    ASSERT_EQ(out.size(), c.size);
    PoseEstimator est;
    if (alg == Algorithm::Histogramming) est.select(inner_box(c.e));
    const Pose p = est.process(view, s);
    ASSERT_TRUE(p.tracking()) << state_name(p.state);
    EXPECT_LE(std::fabs(p.x - ref.x), 0.5);
    EXPECT_LE(std::fabs(p.y - ref.y), 0.5);
    EXPECT_LE(axis_error(p.theta, ref.theta), 0.02);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Core, OddSizeYuv,
    ::testing::Combine(
        ::testing::Values(OddCase{{641, 481}, {320.3, 240.6, 40, 16, -0.7}},
                          OddCase{{641, 481}, {585.4, 440.3, 30, 12, 0.5}},
                          OddCase{{319, 241}, {290.2, 205.7, 20, 8, 1.1}},
                          OddCase{{640, 481}, {560.7, 430.1, 30, 12, -0.3}},
                          OddCase{{641, 480}, {590.6, 60.2, 30, 12, 0.2}}),
        ::testing::Values(PixelFormat::I420, PixelFormat::NV12)),
    [](const auto &info) {
      const OddCase &c = std::get<0>(info.param);
      return std::string(format_name(std::get<1>(info.param))) + "_" +
             std::to_string(c.size.width) + "x" + std::to_string(c.size.height) + "_at_" +
             std::to_string(int(c.e.cx)) + "_" + std::to_string(int(c.e.cy));
    });

// ---------------------------------------------------------------------------
// 4. Degenerate cases


// After a track, two empty frames are both `lost` (with finite numbers);
// after est.reset() the next empty frame is `searching`.
void expect_lost_then_searching_after_reset(PoseEstimator &est, const cv::Mat &empty,
                                            const Settings &s) {
  for (int i = 0; i < 2; ++i) {
    const Pose p = est.process(bgr_view(empty), s);
    EXPECT_EQ(p.state, State::Lost);
    EXPECT_TRUE(all_finite(p));
  }
  est.reset();
  const Pose p = est.process(bgr_view(empty), s);
  EXPECT_EQ(p.state, State::Searching);
  EXPECT_TRUE(all_finite(p));
}

TEST(Degenerate, EmptyFrameSearchingThenLostAfterTracking) {
  const cv::Mat empty = synth::water(kFrame, 11);
  const cv::Mat boat = synth::scene(kFrame, kBig, 11);
  for (Orientation o : {Orientation::Ellipse, Orientation::Rectangle, Orientation::Line,
                        Orientation::Pca}) {
    SCOPED_TRACE(orientation_name(o));
    const Settings s = with(Algorithm::Thresholding, o);
    PoseEstimator est;
    Pose p = est.process(bgr_view(empty), s);
    EXPECT_EQ(p.state, State::Searching);
    EXPECT_TRUE(all_finite(p));
    p = est.process(bgr_view(boat), s);
    ASSERT_TRUE(p.tracking());
    EXPECT_TRUE(all_finite(p));
    EXPECT_GT(p.confidence, 0.0);
    EXPECT_LE(p.confidence, 1.0);
    // reset() forgets that the object was seen.
    expect_lost_then_searching_after_reset(est, empty, s);
  }
}

TEST(Degenerate, HistogrammingEmptyFrameSearchingThenLost) {
  const cv::Mat empty = synth::water(kFrame, 11);
  const cv::Mat boat = synth::scene(kFrame, kBig, 11);
  const Settings s = with(Algorithm::Histogramming);
  PoseEstimator est;
  est.select(inner_box(kBig));
  Pose p = est.process(bgr_view(boat), s);
  ASSERT_TRUE(p.tracking());
  ASSERT_TRUE(est.has_model());
  // reset() keeps the model: the object is searched for, not idle...
  expect_lost_then_searching_after_reset(est, empty, s);
  EXPECT_TRUE(est.has_model());
  // ...and is found again.
  p = est.process(bgr_view(boat), s);
  ASSERT_TRUE(p.tracking());
  EXPECT_LE(centre_error(p, kBig), kCentreTol);
}

// Once lost, the next frame searches the whole frame: the object is found
// again wherever it reappears, without a reset.
TEST(Degenerate, FoundAgainElsewhereAfterLost) {
  const synth::Ellipse there{120.4, 380.7, 30, 12, -0.8};
  const cv::Mat empty = synth::water(kFrame, 11);
  const cv::Mat here_frame = synth::scene(kFrame, kBig, 11);
  const cv::Mat there_frame = synth::scene(kFrame, there, 12);
  for (Algorithm alg : {Algorithm::Thresholding, Algorithm::Histogramming}) {
    SCOPED_TRACE(algorithm_name(alg));
    const Settings s = with(alg);
    PoseEstimator est;
    if (alg == Algorithm::Histogramming) est.select(inner_box(kBig));
    ASSERT_TRUE(est.process(bgr_view(here_frame), s).tracking());
    EXPECT_EQ(est.process(bgr_view(empty), s).state, State::Lost);
    const Pose p = est.process(bgr_view(there_frame), s);
    ASSERT_TRUE(p.tracking()) << state_name(p.state);
    EXPECT_LE(centre_error(p, there), kCentreTol);
    EXPECT_LE(axis_error(p.theta, there.angle), kThetaTol);
  }
}

TEST(Degenerate, HistogrammingWithoutSelectionIsIdle) {
  const cv::Mat boat = synth::scene(kFrame, kBig, 11);
  const Settings s = with(Algorithm::Histogramming);
  PoseEstimator est;
  for (int i = 0; i < 2; ++i) {
    const Pose p = est.process(bgr_view(boat), s);
    EXPECT_EQ(p.state, State::Idle);
    EXPECT_TRUE(all_finite(p));
  }
  EXPECT_FALSE(est.has_model());

  // clear_selection() goes back to idle.
  est.select(inner_box(kBig));
  ASSERT_TRUE(est.process(bgr_view(boat), s).tracking());
  est.clear_selection();
  EXPECT_FALSE(est.has_model());
  EXPECT_EQ(est.process(bgr_view(boat), s).state, State::Idle);
}

TEST(Degenerate, SelectionOnWaterWithoutGatedPixelsHasNoModel) {
  const cv::Mat boat = synth::scene(kFrame, kBig, 11);
  Settings s = with(Algorithm::Histogramming);
  s.saturation_min = 250;  // the water's saturation is ~195: nothing passes
  PoseEstimator est;
  est.select(cv::Rect(40, 40, 60, 40));  // water only
  Pose p = est.process(bgr_view(boat), s);
  EXPECT_FALSE(est.has_model());
  EXPECT_EQ(p.state, State::Idle);
  EXPECT_TRUE(all_finite(p));
  p = est.process(bgr_view(boat), s);
  EXPECT_EQ(p.state, State::Idle);
}

TEST(Degenerate, SelectionOutsideTheFrameHasNoModel) {
  const cv::Mat boat = synth::scene(kFrame, kBig, 11);
  const Settings s = with(Algorithm::Histogramming);
  PoseEstimator est;
  est.select(cv::Rect(700, 500, 20, 20));
  EXPECT_EQ(est.process(bgr_view(boat), s).state, State::Idle);
  EXPECT_FALSE(est.has_model());
}

// A few red pixels: too few outline points for an ellipse (a 2x2 block has a
// 4-point outline), so orientation=ellipse must not report tracking, while a
// technique that can fit them (pca) does, at the right place.
TEST(Degenerate, BlobTooSmallForAnEllipseIsNotTracking) {
  cv::Mat f = synth::water(kFrame, 13);
  f(cv::Rect(300, 200, 2, 2)).setTo(cv::Scalar(30, 30, 210));
  for (Algorithm alg : {Algorithm::Thresholding, Algorithm::Histogramming}) {
    SCOPED_TRACE(algorithm_name(alg));
    Settings s = with(alg, Orientation::Ellipse);
    s.blur = 0;              // keep the block sharp
    s.erode_iterations = 0;  // and let it through thresholding
    PoseEstimator est;
    if (alg == Algorithm::Histogramming) est.select(cv::Rect(300, 200, 2, 2));
    Pose p = est.process(bgr_view(f), s);
    EXPECT_FALSE(p.tracking());
    EXPECT_EQ(p.state, State::Searching);
    EXPECT_TRUE(all_finite(p));

    s.orientation = Orientation::Pca;
    p = est.process(bgr_view(f), s);
    ASSERT_TRUE(p.tracking()) << state_name(p.state);
    EXPECT_NEAR(p.x, 300.5, 0.5);
    EXPECT_NEAR(p.y, 200.5, 0.5);
  }
}

TEST(Degenerate, FitAxisRejectsWhatItCannotFit) {
  const std::vector<cv::Point> four{{0, 0}, {3, 0}, {3, 1}, {0, 1}};
  EXPECT_FALSE(fit_axis(four, Orientation::Ellipse));
  EXPECT_FALSE(fit_axis({}, Orientation::Rectangle));
  EXPECT_FALSE(fit_axis({{4, 4}}, Orientation::Line));
  EXPECT_FALSE(fit_axis({{4, 4}}, Orientation::Rectangle));  // zero-size box
  const auto r = fit_axis(four, Orientation::Rectangle);
  ASSERT_TRUE(r);
  EXPECT_NEAR(r->theta, 0.0, 1e-6);
  EXPECT_NEAR(r->length, 3.0, 1e-4);
  EXPECT_NEAR(r->breadth, 1.0, 1e-4);
}

TEST(Degenerate, ClipSelection) {
  const cv::Size frame(640, 480);
  EXPECT_EQ(clip_selection({10, 20, 30, 40}, frame), cv::Rect(10, 20, 30, 40));
  EXPECT_EQ(clip_selection({-10, -20, 30, 40}, frame), cv::Rect(0, 0, 20, 20));
  EXPECT_EQ(clip_selection({600, 450, 100, 100}, frame), cv::Rect(600, 450, 40, 30));
  EXPECT_EQ(clip_selection({-5, -5, 700, 600}, frame), cv::Rect(0, 0, 640, 480));
  EXPECT_FALSE(clip_selection({640, 0, 10, 10}, frame));  // just right of the frame
  EXPECT_FALSE(clip_selection({0, 480, 10, 10}, frame));  // just below
  EXPECT_FALSE(clip_selection({-10, -10, 10, 10}, frame));  // touches the corner only
  EXPECT_FALSE(clip_selection({1000, 1000, 5, 5}, frame));
  EXPECT_FALSE(clip_selection({10, 10, 0, 5}, frame));
  EXPECT_EQ(clip_selection({639, 479, 5, 5}, frame), cv::Rect(639, 479, 1, 1));
}

// ---------------------------------------------------------------------------
// 5. Angle folding

TEST(Fold, AxisBoundaries) {
  EXPECT_EQ(fold_axis(M_PI / 2), M_PI / 2);
  EXPECT_EQ(fold_axis(-M_PI / 2), M_PI / 2);
  EXPECT_EQ(fold_axis(0.0), 0.0);
  EXPECT_NEAR(fold_axis(M_PI), 0.0, 1e-12);
  EXPECT_NEAR(fold_axis(-M_PI), 0.0, 1e-12);
  EXPECT_NEAR(fold_axis(0.3 + M_PI), 0.3, 1e-12);
  EXPECT_NEAR(fold_axis(0.3 - M_PI), 0.3, 1e-12);
  EXPECT_NEAR(fold_axis(-1.2 + 5 * M_PI), -1.2, 1e-12);
  EXPECT_NEAR(fold_axis(M_PI / 2 + 0.1), -M_PI / 2 + 0.1, 1e-12);
  EXPECT_NEAR(fold_axis(-M_PI / 2 - 0.1), M_PI / 2 - 0.1, 1e-12);
  EXPECT_NEAR(fold_axis(3 * M_PI / 2), M_PI / 2, 1e-12);
  EXPECT_GT(fold_axis(3 * M_PI / 2), -M_PI / 2);
  EXPECT_GT(fold_axis(-3 * M_PI / 2), -M_PI / 2);
}

TEST(Fold, DirectionBoundaries) {
  EXPECT_EQ(fold_direction(M_PI), M_PI);
  EXPECT_EQ(fold_direction(-M_PI), M_PI);
  EXPECT_EQ(fold_direction(0.0), 0.0);
  EXPECT_NEAR(fold_direction(2 * M_PI), 0.0, 1e-12);
  EXPECT_NEAR(fold_direction(-2 * M_PI), 0.0, 1e-12);
  EXPECT_NEAR(fold_direction(3 * M_PI), M_PI, 1e-12);
  EXPECT_GT(fold_direction(-3 * M_PI), -M_PI);
  EXPECT_NEAR(fold_direction(M_PI + 0.2), -M_PI + 0.2, 1e-12);
  EXPECT_NEAR(fold_direction(-M_PI - 0.2), M_PI - 0.2, 1e-12);
  EXPECT_NEAR(fold_direction(M_PI / 2), M_PI / 2, 0.0);
  EXPECT_NEAR(fold_direction(-M_PI / 2), -M_PI / 2, 0.0);
}

TEST(Fold, RangesAndCongruence) {
  cv::RNG rng(42);
  for (int i = 0; i < 20000; ++i) {
    const double a = i < 100 ? (i - 50) * M_PI / 4 : rng.uniform(-40.0, 40.0);
    const double f = fold_axis(a);
    EXPECT_GT(f, -M_PI / 2) << a;
    EXPECT_LE(f, M_PI / 2) << a;
    EXPECT_LT(axis_error(f, a), 1e-9) << a;  // same axis
    const double d = fold_direction(a);
    EXPECT_GT(d, -M_PI) << a;
    EXPECT_LE(d, M_PI) << a;
    EXPECT_LT(std::fabs(std::remainder(d - a, 2 * M_PI)), 1e-9) << a;  // same direction
    if (HasFailure()) break;
  }
}

TEST(Fold, AxisError) {
  EXPECT_NEAR(axis_error(M_PI / 2, -M_PI / 2), 0.0, 1e-12);
  EXPECT_NEAR(axis_error(1.5, -1.5), M_PI - 3.0, 1e-12);
  EXPECT_NEAR(axis_error(0.0, M_PI / 2), M_PI / 2, 1e-12);
  EXPECT_NEAR(axis_error(0.1, 0.3), 0.2, 1e-12);
}

// ---------------------------------------------------------------------------
// 6. YUV matrices

struct Matrix {
  const char *name;
  YuvMatrix m;
};
const Matrix kMatrices[] = {{"BT.601 limited", {0.299, 0.114, false}},
                            {"BT.709 full", {0.2126, 0.0722, true}}};

const cv::Vec3d kColours[] = {  // RGB
    {0, 0, 0},       {255, 255, 255}, {128, 128, 128}, {255, 0, 0},   {0, 255, 0},
    {0, 0, 255},     {255, 255, 0},   {0, 255, 255},   {255, 0, 255}, {210, 30, 30},
    {35, 95, 150},   {12, 200, 77},   {250, 3, 128},   {1, 2, 254}};

// A w x h I420 (or NV12) frame of one colour, with padded rows.
FrameView flat_yuv(const cv::Vec3d &yuv, const YuvMatrix &m, PixelFormat f, int w, int h) {
  FrameView v;
  v.format = f;
  v.width = w;
  v.height = h;
  v.matrix = m;
  const auto code = [](double c) { return cv::Scalar(cv::saturate_cast<uchar>(std::lround(c))); };
  const cv::Size cs((w + 1) / 2, (h + 1) / 2);
  v.planes[0] = padded(cv::Mat(h, w, CV_8UC1, code(yuv[0])));
  if (f == PixelFormat::I420) {
    v.planes[1] = padded(cv::Mat(cs, CV_8UC1, code(yuv[1])));
    v.planes[2] = padded(cv::Mat(cs, CV_8UC1, code(yuv[2])));
  } else {
    v.planes[1] = padded(cv::Mat(cs, CV_8UC2, cv::Scalar(std::lround(yuv[1]), std::lround(yuv[2]))));
  }
  return v;
}

// Consistency of the two directions on more colours (both are ours: the
// published values above and check_colour.cpp's videoconvert are the truth).
TEST(Yuv, RgbToYuvRoundTripsThroughToBgr) {
  for (const Matrix &mx : kMatrices) {
    for (PixelFormat f : {PixelFormat::I420, PixelFormat::NV12}) {
      for (const cv::Vec3d &rgb : kColours) {
        SCOPED_TRACE(::testing::Message() << mx.name << " " << format_name(f) << " RGB " << rgb);
        const cv::Vec3d yuv = rgb_to_yuv(rgb, mx.m);
        for (int c = 0; c < 3; ++c) {
          EXPECT_GE(yuv[c], -0.5);
          EXPECT_LE(yuv[c], 255.5);
        }
        cv::Mat scratch;
        const cv::Mat out = to_bgr(flat_yuv(yuv, mx.m, f, 7, 5), scratch);
        ASSERT_EQ(out.size(), cv::Size(7, 5));
        ASSERT_EQ(out.type(), CV_8UC3);
        for (int y = 0; y < out.rows; ++y)
          for (int x = 0; x < out.cols; ++x) {
            const cv::Vec3b p = out.at<cv::Vec3b>(y, x);
            EXPECT_NEAR(p[2], rgb[0], 2.0) << "R at " << x << "," << y;
            EXPECT_NEAR(p[1], rgb[1], 2.0) << "G at " << x << "," << y;
            EXPECT_NEAR(p[0], rgb[2], 2.0) << "B at " << x << "," << y;
          }
      }
    }
  }
}

// Colour bars and their 8-bit code values as the standards publish them:
// 100% bars (R', G', B' each 0 or 1) and 75% bars (0 or 0.75: no channel
// clips, so a wrong gain shows in every one). BT.601 limited range as in
// ITU-R BT.601 and the EBU/SMPTE bar signals, BT.709 limited as in SMPTE RP
// 219; full range from the standards' own equations: BT.601 full as
// JPEG/JFIF (ITU-T T.871: Y = 0.299 R + 0.587 G + 0.114 B, Cb = 128 -
// 0.168736 R - 0.331264 G + 0.5 B, Cr = 128 + 0.5 R - 0.418688 G - 0.081312
// B), BT.709 full as ITU-T H.273 (video_full_range_flag = 1: Y = round(255
// E'Y), Cb = round(255 E'PB + 128), clipped to 0..255).
const char *const kBarNames[8] = {"white", "yellow", "cyan", "green",
                                  "magenta", "red", "blue", "black"};
const cv::Vec3d kBarRgb[8] = {{1, 1, 1}, {1, 1, 0}, {0, 1, 1}, {0, 1, 0},
                              {1, 0, 1}, {1, 0, 0}, {0, 0, 1}, {0, 0, 0}};
struct PublishedTable {
  const char *name;
  YuvMatrix m;
  double level;  // R', G', B' of a lit channel, 0..255
  int yuv[8][3];
};
const PublishedTable kPublished[] = {
    {"BT.601 limited, 100% bars", {0.299, 0.114, false}, 255,
     {{235, 128, 128}, {210, 16, 146}, {170, 166, 16}, {145, 54, 34},
      {106, 202, 222}, {81, 90, 240}, {41, 240, 110}, {16, 128, 128}}},
    {"BT.601 limited, 75% bars", {0.299, 0.114, false}, 191.25,
     {{180, 128, 128}, {162, 44, 142}, {131, 156, 44}, {112, 72, 58},
      {84, 184, 198}, {65, 100, 212}, {35, 212, 114}, {16, 128, 128}}},
    {"BT.709 limited, 100% bars", {0.2126, 0.0722, false}, 255,
     {{235, 128, 128}, {219, 16, 138}, {188, 154, 16}, {173, 42, 26},
      {78, 214, 230}, {63, 102, 240}, {32, 240, 118}, {16, 128, 128}}},
    {"BT.709 limited, 75% bars", {0.2126, 0.0722, false}, 191.25,
     {{180, 128, 128}, {168, 44, 136}, {145, 147, 44}, {133, 63, 52},
      {63, 193, 204}, {51, 109, 212}, {28, 212, 120}, {16, 128, 128}}},
    {"BT.601 full, 100% bars", {0.299, 0.114, true}, 255,
     {{255, 128, 128}, {226, 1, 149}, {179, 171, 1}, {150, 44, 21},
      {105, 212, 235}, {76, 85, 255}, {29, 255, 107}, {0, 128, 128}}},
    {"BT.601 full, 75% bars", {0.299, 0.114, true}, 191.25,
     {{191, 128, 128}, {169, 32, 144}, {134, 160, 32}, {112, 65, 48},
      {79, 191, 208}, {57, 96, 224}, {22, 224, 112}, {0, 128, 128}}},
    {"BT.709 full, 100% bars", {0.2126, 0.0722, true}, 255,
     {{255, 128, 128}, {237, 1, 140}, {201, 157, 1}, {182, 30, 12},
      {73, 226, 244}, {54, 99, 255}, {18, 255, 116}, {0, 128, 128}}},
    {"BT.709 full, 75% bars", {0.2126, 0.0722, true}, 191.25,
     {{191, 128, 128}, {177, 32, 137}, {151, 150, 32}, {137, 54, 41},
      {54, 202, 215}, {41, 106, 224}, {14, 224, 119}, {0, 128, 128}}},
};

// rgb_to_yuv (what the overlay draws into YUV frames) gives the published
// code values, luma and both chroma, to within their rounding (a value of
// x.5 may round either way; 255.5 clips to 255).
TEST(Yuv, RgbToYuvGivesThePublishedCodeValues) {
  for (const PublishedTable &t : kPublished) {
    for (int i = 0; i < 8; ++i) {
      SCOPED_TRACE(::testing::Message() << t.name << ", " << kBarNames[i]);
      const cv::Vec3d yuv = rgb_to_yuv(kBarRgb[i] * t.level, t.m);
      for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(std::clamp(yuv[c], 0.0, 255.0), t.yuv[i][c], 0.5 + 1e-9) << "YUV"[c];
    }
  }
}

// to_bgr (what every algorithm sees of a YUV frame) turns the published code
// values back into the bars: within 1.5 per channel, the error that the
// tables' rounding to whole code values allows.
TEST(Yuv, ToBgrDecodesThePublishedCodeValues) {
  for (const PublishedTable &t : kPublished) {
    for (PixelFormat f : {PixelFormat::I420, PixelFormat::NV12}) {
      for (int i = 0; i < 8; ++i) {
        SCOPED_TRACE(::testing::Message() << t.name << ", " << format_name(f) << " "
                                          << kBarNames[i]);
        const cv::Vec3d code(t.yuv[i][0], t.yuv[i][1], t.yuv[i][2]);
        const cv::Vec3d rgb = kBarRgb[i] * t.level;
        cv::Mat scratch;
        const cv::Mat out = to_bgr(flat_yuv(code, t.m, f, 6, 4), scratch);
        ASSERT_EQ(out.type(), CV_8UC3);
        for (int y = 0; y < out.rows; ++y)
          for (int x = 0; x < out.cols; ++x) {
            const cv::Vec3b p = out.at<cv::Vec3b>(y, x);
            EXPECT_NEAR(p[2], rgb[0], 1.5) << "R at " << x << "," << y;
            EXPECT_NEAR(p[1], rgb[1], 1.5) << "G at " << x << "," << y;
            EXPECT_NEAR(p[0], rgb[2], 1.5) << "B at " << x << "," << y;
          }
      }
    }
  }
}

// The default matrix is what cv::cvtColor's I420 conversion produces.
TEST(Yuv, DefaultMatrixMatchesOpenCvI420) {
  for (const cv::Vec3d &rgb : kColours) {
    SCOPED_TRACE(::testing::Message() << "RGB " << rgb);
    const cv::Mat bgr(4, 4, CV_8UC3, cv::Scalar(rgb[2], rgb[1], rgb[0]));
    cv::Mat yuv;
    cv::cvtColor(bgr, yuv, cv::COLOR_BGR2YUV_I420);
    const cv::Vec3d want = rgb_to_yuv(rgb, YuvMatrix());
    EXPECT_NEAR(yuv.at<uchar>(0, 0), want[0], 1.0);
    EXPECT_NEAR(yuv.at<uchar>(4, 0), want[1], 1.0);  // first U sample
    EXPECT_NEAR(yuv.at<uchar>(5, 0), want[2], 1.0);  // first V sample (after 4 U)
  }
}

}  // namespace
