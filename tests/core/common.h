// Helpers shared by the core tests and the limits program: wrapping synthetic
// frames as FrameViews, the sweep geometry, and angle errors.
#pragma once

#include <cmath>
#include <ostream>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "estimator.h"
#include "frame.h"
#include "pose.h"
#include "settings.h"
#include "synth.h"

namespace usvpose::test {

inline const cv::Size kFrame(640, 480);
constexpr double kAspect = 2.5;  // a : b of every swept ellipse
constexpr int kAngles = 12;      // angles over [-pi/2, pi/2)

// Targets (the brief's): centre within 1 px, ellipse theta within 0.05 rad.
constexpr double kCentreTol = 1.0;
constexpr double kThetaTol = 0.05;

// A picture at dusk: grey, at 0.35 of its brightness (dark water, so that
// the gate's dark level lies below its value floor).
inline cv::Mat dusk(const cv::Mat &bgr) {
  cv::Mat grey, out;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  cv::cvtColor(grey, grey, cv::COLOR_GRAY2BGR);
  cv::multiply(grey, cv::Scalar(0.35, 0.35, 0.35), out, 1.0, CV_8UC3);
  return out;
}

inline FrameView bgr_view(const cv::Mat &bgr) {
  FrameView v;
  v.format = PixelFormat::BGR;
  v.width = bgr.cols;
  v.height = bgr.rows;
  v.planes[0] = bgr;
  return v;
}

// A BGR picture as an I420 frame (OpenCV's BT.601 conversion), kept alive
// in `store`.
inline FrameView i420(const cv::Mat &bgr, cv::Mat &store) {
  CV_Assert(bgr.cols % 2 == 0 && bgr.rows % 2 == 0);
  cv::cvtColor(bgr, store, cv::COLOR_BGR2YUV_I420);
  const int w = bgr.cols, h = bgr.rows;
  FrameView v;
  v.format = PixelFormat::I420;
  v.width = w;
  v.height = h;
  uchar *d = store.data;
  v.planes[0] = cv::Mat(h, w, CV_8UC1, d);
  v.planes[1] = cv::Mat(h / 2, w / 2, CV_8UC1, d + w * h);
  v.planes[2] = cv::Mat(h / 2, w / 2, CV_8UC1, d + w * h + (w / 2) * (h / 2));
  return v;
}

// Error between two axes (direction-less angles): |a - b| folded by pi, in
// [0, pi/2].
inline double axis_error(double a, double b) {
  const double d = std::fmod(std::fabs(a - b), M_PI);
  return M_PI / 2 - std::fabs(d - M_PI / 2);
}

inline double angle_of(int k) { return -M_PI / 2 + k * M_PI / kAngles; }

// The ellipse of sweep index k (0..kAngles-1) with semi-major axis `a`: a
// different non-integer centre for every angle, near the frame centre.
inline synth::Ellipse sweep_ellipse(double a, int k) {
  synth::Ellipse e;
  e.cx = 320.0 + 0.37 + 0.173 * k;
  e.cy = 240.0 + 0.61 - 0.131 * k;
  e.a = a;
  e.b = a / kAspect;
  e.angle = angle_of(k);
  return e;
}

// The histogramming selection: a small box well inside the ellipse, centred
// on the pixel nearest its centre, half-size 40% of the semi-minor axis (at
// least 1 px, so the box is never smaller than 3x3).
inline cv::Rect inner_box(const synth::Ellipse &e) {
  const int h = std::max(1, int(std::floor(0.4 * e.b)));
  const int x = int(std::lround(e.cx)), y = int(std::lround(e.cy));
  return cv::Rect(x - h, y - h, 2 * h + 1, 2 * h + 1);
}

inline Settings with(Algorithm alg, Orientation o = Orientation::Ellipse) {
  Settings s;
  s.algorithm = alg;
  s.orientation = o;
  return s;
}

// One measurement: the frame holds `e` (water seed `seed`); for
// histogramming, a fresh estimator is given inner_box(e) first, and the pose
// reported is that of the second frame (same ellipse, water seed + 1), so both
// the frame the model is built on and a following frame are tracked. Both
// poses are returned.
struct SweepRun {
  Pose first, second;
};

// The two frames of a sweep run for ellipse `e`.
struct SweepFrames {
  cv::Mat first, second;
};

inline SweepFrames sweep_frames(const synth::Ellipse &e, uint32_t seed = 1) {
  return {synth::scene(kFrame, e, seed), synth::scene(kFrame, e, seed + 1)};
}

// `est` must be fresh (or reset and without a model).
inline SweepRun run_on(PoseEstimator &est, const SweepFrames &f, const synth::Ellipse &e,
                  const Settings &s) {
  if (s.algorithm == Algorithm::Histogramming) est.select(inner_box(e));
  SweepRun r;
  r.first = est.process(bgr_view(f.first), s);
  r.second = est.process(bgr_view(f.second), s);
  return r;
}

inline SweepRun run_on(const SweepFrames &f, const synth::Ellipse &e, const Settings &s) {
  PoseEstimator est;
  return run_on(est, f, e, s);
}

inline SweepRun run_sweep(const synth::Ellipse &e, const Settings &s, uint32_t seed = 1) {
  return run_on(sweep_frames(e, seed), e, s);
}

inline double centre_error(const Pose &p, const synth::Ellipse &e) {
  return std::hypot(p.x - e.cx, p.y - e.cy);
}

inline const char *format_name(PixelFormat f) {
  switch (f) {
    case PixelFormat::I420: return "I420";
    case PixelFormat::NV12: return "NV12";
    case PixelFormat::BGR: return "BGR";
    case PixelFormat::RGB: return "RGB";
    case PixelFormat::BGRx: return "BGRx";
    case PixelFormat::RGBx: return "RGBx";
    case PixelFormat::xBGR: return "xBGR";
    case PixelFormat::xRGB: return "xRGB";
    case PixelFormat::BGRA: return "BGRA";
    case PixelFormat::RGBA: return "RGBA";
    case PixelFormat::Y444: return "Y444";
    case PixelFormat::Y42B: return "Y42B";
    case PixelFormat::NV21: return "NV21";
    case PixelFormat::GRAY8: return "GRAY8";
  }
  return "?";
}

inline const char *algorithm_name(Algorithm a) {
  switch (a) {
    case Algorithm::Thresholding: return "thresholding";
    case Algorithm::Histogramming: return "histogramming";
    case Algorithm::Hybrid: return "hybrid";
  }
  return "?";
}

inline const char *orientation_name(Orientation o) {
  switch (o) {
    case Orientation::Ellipse: return "ellipse";
    case Orientation::Rectangle: return "rectangle";
    case Orientation::Line: return "line";
    case Orientation::Pca: return "pca";
  }
  return "?";
}

}  // namespace usvpose::test

namespace usvpose {
// Readable GoogleTest parameter values (found by argument-dependent lookup).
inline void PrintTo(Algorithm a, std::ostream *os) { *os << test::algorithm_name(a); }
inline void PrintTo(Orientation o, std::ostream *os) { *os << test::orientation_name(o); }
inline void PrintTo(PixelFormat f, std::ostream *os) { *os << test::format_name(f); }
}  // namespace usvpose
