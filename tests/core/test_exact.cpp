// The fast paths of the paper's colour front end against the plain OpenCV
// calls they stand for, bit for bit:
// - to_bgr() of YUV frames (converting into kept buffers, one BgrScratch
//   through changing sizes and formats) against the chroma scaled up with
//   cv::resize, merged with Y and converted with cv::transform afresh;
// - the gates on V as it is (gated_values, hsv_threshold, sv_gate) against
//   cv::equalizeHist of the V channel followed by cv::inRange (two of them,
//   OR'ed, for a hue range through 0);
// - thresholding's morphology on the box around the thresholded pixels
//   against morphology of the whole frame (the map, and the centre from
//   the largest contour).
// On random planes and frames of every YUV format and matrix, odd sizes,
// padded rows, and structured content (flat, extreme, a scene).
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "color.h"
#include "estimator.h"
#include "frame.h"
#include "settings.h"
#include "synth.h"

using namespace usvpose;

namespace {

// --- what to_bgr() of a YUV frame must equal --------------------------------

cv::Matx34d yuv_to_bgr_matrix(const YuvMatrix &m) {
  const double luma = m.full_range ? 1.0 : 255.0 / 219.0;
  const double chroma = m.full_range ? 1.0 : 255.0 / 224.0;
  const double offset = m.full_range ? 0.0 : 16.0;
  const double kg = 1.0 - m.kr - m.kb;
  const double bu = 2.0 * (1.0 - m.kb) * chroma;
  const double rv = 2.0 * (1.0 - m.kr) * chroma;
  const double gu = -2.0 * m.kb * (1.0 - m.kb) / kg * chroma;
  const double gv = -2.0 * m.kr * (1.0 - m.kr) / kg * chroma;
  const double y0 = -offset * luma;
  return cv::Matx34d(luma, bu, 0.0, y0 - 128.0 * bu, luma, gu, gv, y0 - 128.0 * (gu + gv), luma,
                     0.0, rv, y0 - 128.0 * rv);
}

// Each chroma plane scaled up by exactly the subsampling with cv::resize
// and cropped, merged with Y, converted with cv::transform.
cv::Mat plain_to_bgr(const FrameView &view) {
  const cv::Size size(view.width, view.height);
  cv::Mat u, v;
  if (view.format == PixelFormat::NV12 || view.format == PixelFormat::NV21) {
    cv::Mat uv[2];
    cv::split(view.planes[1], uv);
    const bool vu = view.format == PixelFormat::NV21;
    u = uv[vu ? 1 : 0];
    v = uv[vu ? 0 : 1];
  } else {
    u = view.planes[1];
    v = view.planes[2];
  }
  cv::Mat full_u = u, full_v = v;
  const cv::Size sub = chroma_subsampling(view.format);
  if (sub != cv::Size(1, 1)) {
    const cv::Size up(sub.width * u.cols, sub.height * u.rows);
    cv::resize(u, full_u, up, 0, 0, cv::INTER_LINEAR);
    cv::resize(v, full_v, up, 0, 0, cv::INTER_LINEAR);
    full_u = full_u(cv::Rect(cv::Point(0, 0), size));
    full_v = full_v(cv::Rect(cv::Point(0, 0), size));
  }
  const cv::Mat planes[] = {view.planes[0], full_u, full_v};
  cv::Mat yuv, bgr;
  cv::merge(planes, 3, yuv);
  cv::transform(yuv, bgr, yuv_to_bgr_matrix(view.matrix));
  return bgr;
}

enum class Content { Random, Extreme, Smooth, Flat };

std::string content_name(Content c) {
  switch (c) {
    case Content::Random: return "random";
    case Content::Extreme: return "extreme";
    case Content::Smooth: return "smooth";
    case Content::Flat: return "flat";
  }
  return "?";
}

const char *format_name(PixelFormat f) {
  switch (f) {
    case PixelFormat::I420: return "I420";
    case PixelFormat::NV12: return "NV12";
    case PixelFormat::NV21: return "NV21";
    case PixelFormat::Y42B: return "Y42B";
    case PixelFormat::Y444: return "Y444";
    default: return "other";
  }
}

void fill(cv::Mat &m, Content c, cv::RNG &rng) {
  switch (c) {
    case Content::Random: rng.fill(m, cv::RNG::UNIFORM, 0, 256); break;
    case Content::Extreme: {
      // The code values where clipping and rounding turn.
      const uchar values[] = {0, 1, 15, 16, 17, 127, 128, 129, 234, 235, 236, 239, 240, 241, 254, 255};
      uchar *p = m.data;
      for (int r = 0; r < m.rows; ++r) {
        p = m.ptr(r);
        for (size_t i = 0; i < m.cols * m.elemSize(); ++i) p[i] = values[rng.uniform(0, 16)];
      }
      break;
    }
    case Content::Smooth: {
      for (int r = 0; r < m.rows; ++r) {
        uchar *p = m.ptr(r);
        for (size_t i = 0; i < m.cols * m.elemSize(); ++i)
          p[i] = cv::saturate_cast<uchar>(128 + 100 * std::sin(0.05 * double(i) + 0.07 * r) +
                                          rng.uniform(-3, 4));
      }
      break;
    }
    case Content::Flat: m.setTo(cv::Scalar::all(rng.uniform(0, 256))); break;
  }
}

// `m` copied into the middle of a larger buffer: rows padded, not continuous.
cv::Mat padded(const cv::Mat &m) {
  cv::Mat big(m.rows + 3, m.cols + 11, m.type(), cv::Scalar::all(0xA5));
  cv::Mat roi = big(cv::Rect(7, 1, m.cols, m.rows));
  m.copyTo(roi);
  return roi;
}

FrameView yuv_frame(PixelFormat f, cv::Size size, const YuvMatrix &matrix, Content c,
                    cv::RNG &rng, bool pad) {
  FrameView view;
  view.format = f;
  view.width = size.width;
  view.height = size.height;
  view.matrix = matrix;
  const cv::Size sub = chroma_subsampling(f);
  const cv::Size chroma((size.width + sub.width - 1) / sub.width,
                        (size.height + sub.height - 1) / sub.height);
  const bool packed = f == PixelFormat::NV12 || f == PixelFormat::NV21;
  cv::Mat planes[3] = {cv::Mat(size, CV_8UC1), cv::Mat(chroma, packed ? CV_8UC2 : CV_8UC1),
                       packed ? cv::Mat() : cv::Mat(chroma, CV_8UC1)};
  for (int i = 0; i < 3; ++i) {
    if (planes[i].empty()) continue;
    fill(planes[i], c, rng);
    view.planes[i] = pad ? padded(planes[i]) : planes[i];
  }
  return view;
}

const YuvMatrix kMatrices[] = {
    {0.299, 0.114, false}, {0.299, 0.114, true},   {0.2126, 0.0722, false},
    {0.2126, 0.0722, true}, {0.2627, 0.0593, false}, {0.2627, 0.0593, true},
};

const PixelFormat kYuv[] = {PixelFormat::I420, PixelFormat::NV12, PixelFormat::NV21,
                            PixelFormat::Y42B, PixelFormat::Y444};

void expect_same_bgr(const FrameView &view, BgrScratch &scratch) {
  const cv::Mat want = plain_to_bgr(view);
  const cv::Mat got = to_bgr(view, scratch);
  ASSERT_EQ(got.type(), CV_8UC3);
  ASSERT_EQ(got.size(), want.size());
  EXPECT_EQ(cv::norm(got, want, cv::NORM_INF), 0.0);
  // The cv::Mat overload converts the same way.
  cv::Mat plain_scratch;
  EXPECT_EQ(cv::norm(to_bgr(view, plain_scratch), want, cv::NORM_INF), 0.0);
}

TEST(Exact, YuvToBgrEqualsResizeMergeTransform) {
  const cv::Size sizes[] = {{1, 1},   {2, 2},   {3, 1},   {1, 3},   {2, 5},    {5, 7},
                            {16, 2},  {17, 9},  {31, 33}, {33, 34}, {64, 48},  {97, 61},
                            {35, 70}, {130, 3}, {3, 130}, {640, 480}, {641, 481}};
  cv::RNG rng(11);
  BgrScratch scratch;  // one for everything: sizes and formats change under it
  for (PixelFormat f : kYuv) {
    for (const cv::Size &size : sizes) {
      for (const YuvMatrix &m : kMatrices) {
        for (Content c : {Content::Random, Content::Extreme, Content::Smooth, Content::Flat}) {
          for (bool pad : {false, true}) {
            SCOPED_TRACE(std::string(format_name(f)) + " " + std::to_string(size.width) + "x" +
                         std::to_string(size.height) + " kr " + std::to_string(m.kr) +
                         (m.full_range ? " full" : " limited") + " " + content_name(c) +
                         (pad ? " padded" : ""));
            expect_same_bgr(yuv_frame(f, size, m, c, rng, pad), scratch);
            if (HasFailure()) return;
          }
        }
      }
    }
  }
}

// Scratch of a changing size over one store: the store grows to the largest
// size asked for and is not reallocated for a smaller one.
TEST(Exact, GrownScratchReusesItsStore) {
  cv::Mat store;
  const cv::Mat a = grown(store, cv::Size(40, 30), CV_8UC3);
  EXPECT_EQ(a.size(), cv::Size(40, 30));
  EXPECT_EQ(a.type(), CV_8UC3);
  EXPECT_TRUE(a.isContinuous());
  EXPECT_EQ(a.data, store.data);
  const uchar *first = store.data;
  const cv::Mat b = grown(store, cv::Size(7, 90), CV_32S);  // 2520 bytes of 3600
  EXPECT_EQ(b.size(), cv::Size(7, 90));
  EXPECT_EQ(b.type(), CV_32S);
  EXPECT_EQ(store.data, first);
  EXPECT_EQ(store.total() * store.elemSize(), size_t(40 * 30 * 3));
  const cv::Mat c = grown(store, cv::Size(41, 30), CV_8UC3);  // more than the store holds
  EXPECT_EQ(store.total() * store.elemSize(), size_t(41 * 30 * 3));
  EXPECT_EQ(c.data, store.data);
  const cv::Mat d = grown(store, cv::Size(0, 0), CV_8UC1);
  EXPECT_EQ(d.data, store.data);
  EXPECT_EQ(store.total() * store.elemSize(), size_t(41 * 30 * 3));
}

TEST(Exact, YuvToBgrEqualsOnFullHd) {
  cv::RNG rng(12);
  BgrScratch scratch;
  for (PixelFormat f : kYuv) {
    SCOPED_TRACE(format_name(f));
    for (Content c : {Content::Random, Content::Smooth})
      expect_same_bgr(yuv_frame(f, {1920, 1080}, kMatrices[0], c, rng, false), scratch);
    expect_same_bgr(yuv_frame(f, {1921, 1081}, kMatrices[3], Content::Random, rng, true), scratch);
  }
}

// A scene as a decoder would give it: cv::cvtColor's I420 of a painted frame.
TEST(Exact, YuvToBgrEqualsOnAScene) {
  for (const cv::Size &size : {cv::Size(640, 480), cv::Size(639, 479)}) {
    cv::Mat bgr = synth::water(size + cv::Size(size.width % 2, size.height % 2), 5);
    synth::paint_ellipse(bgr, synth::Ellipse{300.4, 200.7, 40.0, 16.0, 0.4},
                         cv::Scalar(30, 20, 200));
    cv::Mat i420;
    cv::cvtColor(bgr, i420, cv::COLOR_BGR2YUV_I420);
    const int w = bgr.cols, h = bgr.rows;
    FrameView view;
    view.format = PixelFormat::I420;
    view.width = size.width;
    view.height = size.height;
    view.planes[0] = i420(cv::Rect(0, 0, size.width, size.height));
    view.planes[1] = cv::Mat(h / 2, w / 2, CV_8UC1, i420.ptr(h));
    view.planes[2] = cv::Mat(h / 2, w / 2, CV_8UC1, i420.ptr(h) + (w / 2) * (h / 2));
    BgrScratch scratch;
    expect_same_bgr(view, scratch);
  }
}

// A matrix too large for cv::transform's fixed point (it converts in float
// then) converts the same too.
TEST(Exact, YuvToBgrOutsideFixedPoint) {
  cv::RNG rng(13);
  BgrScratch scratch;
  const YuvMatrix odd{0.5, 0.499, false};  // green coefficients in the hundreds
  for (PixelFormat f : kYuv) expect_same_bgr(yuv_frame(f, {37, 21}, odd, Content::Random, rng, true), scratch);
}

// --- what the gates must equal ---------------------------------------------

// Equalization and the gates as the paper's pipeline writes them.
cv::Mat plain_equalized(const cv::Mat &hsv, bool equalize) {
  cv::Mat out = hsv.clone();
  if (!equalize) return out;
  cv::Mat planes[3];
  cv::split(out, planes);
  cv::equalizeHist(planes[2], planes[2]);
  cv::merge(planes, 3, out);
  return out;
}

cv::Mat plain_threshold(const cv::Mat &hsv, const Settings &s) {
  const auto range = [&](int h0, int h1) {
    cv::Mat out;
    cv::inRange(hsv, cv::Scalar(h0, s.saturation_min, s.value_min),
                cv::Scalar(h1, s.saturation_max, s.value_max), out);
    return out;
  };
  if (s.hue_min <= s.hue_max) return range(s.hue_min, s.hue_max);
  cv::Mat mask;
  cv::bitwise_or(range(s.hue_min, 179), range(0, s.hue_max), mask);
  return mask;
}

cv::Mat plain_gate(const cv::Mat &hsv, const Settings &s) {
  cv::Mat out;
  cv::inRange(hsv, cv::Scalar(0, s.saturation_min, s.value_min),
              cv::Scalar(179, s.saturation_max, s.value_max), out);
  return out;
}

// HSV images to gate: random bytes (hue beyond 179 too), a blurred scene's,
// and V distributions that corner equalization (one value, two, the ends).
std::vector<cv::Mat> hsv_images() {
  std::vector<cv::Mat> out;
  cv::RNG rng(21);
  for (const cv::Size &size : {cv::Size(1, 1), cv::Size(15, 1), cv::Size(37, 23), cv::Size(640, 480)}) {
    cv::Mat m(size, CV_8UC3);
    rng.fill(m, cv::RNG::UNIFORM, 0, 256);
    out.push_back(m);
  }
  {
    cv::Mat bgr = synth::water(cv::Size(641, 479), 3), hsv, blurred;
    synth::paint_ellipse(bgr, synth::Ellipse{320.4, 240.7, 40.0, 16.0, 0.4}, cv::Scalar(30, 20, 200));
    to_hsv(bgr, Settings(), blurred, hsv);
    out.push_back(hsv);
    out.push_back(padded(hsv));
  }
  for (int kind = 0; kind < 6; ++kind) {
    cv::Mat m(cv::Size(99, 31), CV_8UC3);
    rng.fill(m, cv::RNG::UNIFORM, 0, 256);
    cv::Mat planes[3];
    cv::split(m, planes);
    cv::Mat &v = planes[2];
    switch (kind) {
      case 0: v.setTo(200); break;                      // one value
      case 1: v.setTo(0); break;                        // one value, the lowest
      case 2: v = (v > 128) & 255; break;               // 0 and 255
      case 3: v = v / 64 + 100; break;                  // four values
      case 4: v.setTo(255); v.at<uchar>(3, 3) = 7; break;  // one pixel apart
      case 5: v = 255 - v / 200; break;                 // 254 and 255
    }
    cv::merge(planes, 3, m);
    out.push_back(m);
  }
  return out;
}

struct Bounds {
  int lo, hi;
};

TEST(Exact, GatesOnRawValueEqualEqualizedInRange) {
  const Bounds hues[] = {{160, 10}, {0, 179}, {10, 10}, {170, 5}, {179, 0}, {20, 40}, {0, 0},
                         {200, 10}, {-5, 300}, {178, 179}};
  const Bounds sats[] = {{58, 255}, {0, 255}, {0, 0}, {255, 255}, {100, 99}, {-3, 256}};
  const Bounds values[] = {{81, 255}, {0, 255}, {0, 0},   {255, 255}, {128, 127},
                           {-5, 300}, {100, 150}, {254, 255}, {1, 254}, {300, 400}};
  int images = 0;
  for (const cv::Mat &hsv : hsv_images()) {
    SCOPED_TRACE("image " + std::to_string(images++));
    for (bool equalize : {true, false}) {
      const cv::Mat eq = plain_equalized(hsv, equalize);
      for (const Bounds &v : values) {
        for (const Bounds &sat : sats) {
          Settings s;
          s.equalize = equalize;
          s.value_min = v.lo;
          s.value_max = v.hi;
          s.saturation_min = sat.lo;
          s.saturation_max = sat.hi;
          const ValueRange range = gated_values(hsv, s);
          cv::Mat got;
          sv_gate(hsv, s, range, got);
          ASSERT_EQ(cv::norm(got, plain_gate(eq, s), cv::NORM_INF), 0.0)
              << "sv_gate, V " << v.lo << ".." << v.hi << " S " << sat.lo << ".." << sat.hi
              << (equalize ? " equalized" : "");
          for (const Bounds &h : hues) {
            s.hue_min = h.lo;
            s.hue_max = h.hi;
            hsv_threshold(hsv, s, range, got);
            ASSERT_EQ(cv::norm(got, plain_threshold(eq, s), cv::NORM_INF), 0.0)
                << "hsv_threshold, H " << h.lo << ".." << h.hi << " V " << v.lo << ".." << v.hi
                << " S " << sat.lo << ".." << sat.hi << (equalize ? " equalized" : "");
          }
        }
      }
    }
  }
}

// The overloads without a range gate V on [value_min, value_max] as it is,
// and to_equalized_hsv() is to_hsv() then cv::equalizeHist of V.
TEST(Exact, GatesWithoutRangeAndEqualizedHsv) {
  cv::RNG rng(22);
  cv::Mat bgr(cv::Size(123, 45), CV_8UC3);
  rng.fill(bgr, cv::RNG::UNIFORM, 0, 256);
  for (bool equalize : {true, false}) {
    Settings s;
    s.equalize = equalize;
    cv::Mat hsv, blurred, eq;
    to_hsv(bgr, s, blurred, hsv);
    to_equalized_hsv(bgr, s, eq);
    EXPECT_EQ(cv::norm(eq, plain_equalized(hsv, equalize), cv::NORM_INF), 0.0);
    cv::Mat got;
    hsv_threshold(eq, s, got);
    EXPECT_EQ(cv::norm(got, plain_threshold(eq, s), cv::NORM_INF), 0.0);
    sv_gate(eq, s, got);
    EXPECT_EQ(cv::norm(got, plain_gate(eq, s), cv::NORM_INF), 0.0);
  }
}

// --- thresholding's map and centre -----------------------------------------

// The morphology and contour steps of thresholding on the whole frame.
double plain_morph(int op, cv::Mat &map, int size, int iterations) {
  if (iterations <= 0 || size <= 1) return 0.0;
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(size, size));
  double shift = 0.0;
  for (int i = 0; i < iterations; ++i) {
    int anchor = size / 2;
    if (size % 2 == 0 && i % 2 == 1) anchor -= 1;
    cv::morphologyEx(map, map, op, kernel, cv::Point(anchor, anchor));
    shift += anchor - (size - 1) / 2.0;
  }
  return shift;
}

// Red blobs of several sizes, two of the same size (the first found must
// win), some cut by the frame's edges, and red speckle.
cv::Mat blobs_scene(const cv::Size &size, uint32_t seed) {
  cv::Mat bgr = synth::water(size, seed);
  const cv::Scalar red(30, 30, 210);
  synth::paint_ellipse(bgr, synth::Ellipse{0.3 * size.width, 0.4 * size.height, 30, 12, 0.3}, red);
  synth::paint_ellipse(bgr, synth::Ellipse{0.7 * size.width, 0.4 * size.height, 30, 12, 0.3}, red);
  synth::paint_ellipse(bgr, synth::Ellipse{2.0, 3.0, 20, 9, 1.0}, red);
  synth::paint_ellipse(bgr, synth::Ellipse{size.width - 4.0, size.height - 2.0, 25, 10, -0.5}, red);
  cv::RNG rng(seed);
  for (int k = 0; k < 60; ++k)
    cv::circle(bgr, cv::Point(rng.uniform(0, size.width), rng.uniform(0, size.height)),
               rng.uniform(0, 3), red, cv::FILLED);
  return bgr;
}

TEST(Exact, ThresholdingMapEqualsWholeFrameMorphology) {
  struct Morph {
    int erode_size, erode_iterations, dilate_size, dilate_iterations, blur;
  };
  const Morph morphs[] = {{2, 2, 16, 2, 21}, {2, 2, 16, 2, 0}, {3, 1, 5, 3, 0},
                          {1, 2, 16, 0, 0},  {4, 3, 2, 1, 5},  {2, 0, 7, 1, 0}};
  for (const cv::Size &size : {cv::Size(640, 480), cv::Size(333, 201)}) {
    for (uint32_t seed : {1u, 2u}) {
      const cv::Mat bgr = blobs_scene(size, seed);
      for (const Morph &m : morphs) {
        SCOPED_TRACE(std::to_string(size.width) + "x" + std::to_string(size.height) + " seed " +
                     std::to_string(seed) + " erode " + std::to_string(m.erode_size) + "x" +
                     std::to_string(m.erode_iterations) + " dilate " +
                     std::to_string(m.dilate_size) + "x" + std::to_string(m.dilate_iterations));
        Settings s;
        s.algorithm = Algorithm::Thresholding;
        s.erode_size = m.erode_size;
        s.erode_iterations = m.erode_iterations;
        s.dilate_size = m.dilate_size;
        s.dilate_iterations = m.dilate_iterations;
        s.blur = m.blur;
        cv::Mat hsv;
        to_equalized_hsv(bgr, s, hsv);
        cv::Mat map = plain_threshold(hsv, s);
        double shift = plain_morph(cv::MORPH_ERODE, map, s.erode_size, s.erode_iterations);
        shift += plain_morph(cv::MORPH_DILATE, map, s.dilate_size, s.dilate_iterations);
        std::vector<std::vector<cv::Point>> contours;
        cv::findContours(map, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
        int best = -1;
        double best_area = 0.0;
        for (size_t i = 0; i < contours.size(); ++i) {
          const double a = cv::contourArea(contours[i]);
          if (a > best_area) best_area = a, best = int(i);
        }

        FrameView view;
        view.width = bgr.cols;
        view.height = bgr.rows;
        view.planes[0] = bgr;
        PoseEstimator est;
        const Pose p = est.process(view, s);
        EXPECT_EQ(cv::norm(est.mask(), map, cv::NORM_INF), 0.0);
        ASSERT_GE(best, 0);
        if (!p.tracking()) continue;  // the outline may be too small to fit
        const cv::Moments mo = cv::moments(contours[best]);
        EXPECT_EQ(p.x, mo.m10 / mo.m00 - shift);
        EXPECT_EQ(p.y, mo.m01 / mo.m00 - shift);
      }
    }
  }
}

// mean_inside() against cv::moments and cv::mean over the blob, each on a
// mask and evidence made afresh, bit for bit: blobs of every size up to the
// whole frame, at and across the frame's sides, on evidence with zeros and
// 255s, through one scratch whose sizes go up and down.
TEST(Exact, MeanInsideEqualsMomentsAndMean) {
  cv::RNG rng(11);
  BlobScratch scratch;
  int blobs = 0;
  for (const cv::Size &size : {cv::Size(1920, 1080), cv::Size(333, 201), cv::Size(64, 48),
                               cv::Size(1280, 720), cv::Size(7, 5)}) {
    for (int k = 0; k < 6; ++k) {
      cv::Mat evidence(size, CV_8UC1);
      rng.fill(evidence, cv::RNG::UNIFORM, 0, 256);
      evidence.setTo(0, evidence < 40);
      evidence.setTo(255, evidence > 230);
      // A blob with a hole, from a quarter of the frame to past its sides.
      cv::Mat map = cv::Mat::zeros(size, CV_8UC1);
      const cv::Point c(rng.uniform(-size.width / 4, size.width + size.width / 4),
                        rng.uniform(-size.height / 4, size.height + size.height / 4));
      const cv::Size axes(std::max(1, rng.uniform(1, size.width)),
                          std::max(1, rng.uniform(1, size.height)));
      cv::ellipse(map, c, axes, rng.uniform(0, 180), 0, 360, cv::Scalar(255), cv::FILLED);
      cv::circle(map, c, std::min(axes.width, axes.height) / 3, cv::Scalar(0), cv::FILLED);
      if (k == 0) map.setTo(255);  // the whole frame
      std::vector<std::vector<cv::Point>> contours;
      cv::findContours(map, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
      for (const std::vector<cv::Point> &contour : contours) {
        SCOPED_TRACE(std::to_string(size.width) + "x" + std::to_string(size.height) + " blob " +
                     std::to_string(k));
        const cv::Rect box = cv::boundingRect(contour) & cv::Rect(cv::Point(0, 0), size);
        cv::Mat mask = cv::Mat::zeros(box.size(), CV_8UC1);
        cv::drawContours(mask, std::vector<std::vector<cv::Point>>{contour}, 0, cv::Scalar(255),
                         cv::FILLED, cv::LINE_8, cv::noArray(), 0, -box.tl());
        cv::Mat weights;
        evidence(box).copyTo(weights, mask);
        const cv::Moments m = cv::moments(weights);
        const double mean = std::clamp(cv::mean(evidence(box), mask)[0] / 255.0, 0.0, 1.0);

        cv::Point2d centroid;
        EXPECT_EQ(mean_inside(evidence, contour, scratch, &centroid), mean);
        EXPECT_EQ(mean_inside(evidence, contour, scratch), mean);
        if (m.m00 > 0) {
          EXPECT_EQ(centroid.x, box.x + m.m10 / m.m00);
          EXPECT_EQ(centroid.y, box.y + m.m01 / m.m00);
        } else {
          EXPECT_TRUE(std::isnan(centroid.x) && std::isnan(centroid.y));
        }
        ++blobs;
      }
    }
  }
  EXPECT_GE(blobs, 30);
}

// The paper algorithms keep their per-blob images from frame to frame
// (filled blob, evidence over it, histogramming's support). An estimator
// that has worked through frames of another size, with blobs of other
// sizes, gives on a clip the poses a new one gives, bit for bit.
std::vector<cv::Mat> moving_boat(const cv::Size &size, double length, uint32_t seed) {
  std::vector<cv::Mat> frames;
  for (int k = 0; k < 8; ++k) {
    cv::Mat bgr = synth::water(size, seed + k);
    synth::paint_ellipse(bgr,
                         synth::Ellipse{0.3 * size.width + 9.0 * k, 0.5 * size.height + 3.0 * k,
                                        length, length / 3, 0.2 + 0.05 * k},
                         cv::Scalar(30, 30, 210));
    frames.push_back(bgr);
  }
  return frames;
}

std::vector<Pose> run(PoseEstimator &est, const std::vector<cv::Mat> &frames, const Settings &s) {
  std::vector<Pose> poses;
  for (size_t k = 0; k < frames.size(); ++k) {
    if (k == 0 && s.algorithm == Algorithm::Histogramming) {
      // A selection strictly inside the hull of the first frame.
      const cv::Point c(int(0.3 * frames[0].cols), int(0.5 * frames[0].rows));
      est.select(cv::Rect(c.x - 4, c.y - 3, 8, 6));
    }
    FrameView view;
    view.width = frames[k].cols;
    view.height = frames[k].rows;
    view.planes[0] = frames[k];
    poses.push_back(est.process(view, s));
  }
  return poses;
}

TEST(Exact, PaperPosesDoNotDependOnEarlierFrames) {
  const std::vector<cv::Mat> big = moving_boat(cv::Size(640, 480), 60, 3);
  const std::vector<cv::Mat> small = moving_boat(cv::Size(333, 201), 14, 7);
  for (Algorithm a : {Algorithm::Thresholding, Algorithm::Histogramming}) {
    Settings s;
    s.algorithm = a;
    for (int order = 0; order < 2; ++order) {
      const std::vector<cv::Mat> &before = order == 0 ? big : small;
      const std::vector<cv::Mat> &clip = order == 0 ? small : big;
      SCOPED_TRACE(std::string(a == Algorithm::Thresholding ? "thresholding" : "histogramming") +
                   (order == 0 ? ", small after big" : ", big after small"));
      PoseEstimator fresh, used;
      run(used, before, s);
      const std::vector<Pose> want = run(fresh, clip, s);
      const std::vector<Pose> got = run(used, clip, s);
      int tracked = 0;
      for (size_t k = 0; k < clip.size(); ++k) {
        SCOPED_TRACE("frame " + std::to_string(k));
        ASSERT_EQ(got[k].tracking(), want[k].tracking());
        if (!want[k].tracking()) continue;
        ++tracked;
        EXPECT_EQ(got[k].x, want[k].x);
        EXPECT_EQ(got[k].y, want[k].y);
        EXPECT_EQ(got[k].theta, want[k].theta);
        EXPECT_EQ(got[k].width, want[k].width);
        EXPECT_EQ(got[k].confidence, want[k].confidence);
      }
      EXPECT_GE(tracked, 6);
    }
  }
}

}  // namespace
