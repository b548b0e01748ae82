// Colour steps shared by both algorithms (paper section 3.1): blur, HSV,
// value equalization, and the hue / saturation / value gates.
#pragma once

#include <opencv2/core.hpp>

#include "settings.h"

namespace usvpose {

// Blur (kernel `s.blur`, 0 = off) -> HSV -> optional V-channel equalization.
void to_equalized_hsv(const cv::Mat &bgr, const Settings &s, cv::Mat &hsv);

// Blur -> HSV alone, V as it is; `blurred` holds the blurred frame (kept so
// it can be reused from frame to frame; untouched when s.blur is 0).
void to_hsv(const cv::Mat &bgr, const Settings &s, cv::Mat &blurred, cv::Mat &hsv);

// An inclusive range of V code values; lo > hi when it holds none.
struct ValueRange {
  int lo = 0, hi = 255;
};

// The V values of `hsv` (from to_hsv()) that pass the value gate: those whose
// value after equalization (cv::equalizeHist of the V channel, when
// s.equalize) lies in [value_min, value_max]. Equalization maps V through a
// non-decreasing table, so they are one range, and gating V on it is the
// same, pixel for pixel, as gating the equalized V on [value_min, value_max].
ValueRange gated_values(const cv::Mat &hsv, const Settings &s);

// Pixels whose hue lies in [hue_min, hue_max] (wrapping through 0 when
// hue_min > hue_max) and whose S and V lie in their ranges. The same as
// cv::inRange over the range (or the two ranges, OR'ed, when it wraps).
void hsv_threshold(const cv::Mat &hsv, const Settings &s, cv::Mat &mask);
// The same with V gated on `value` instead of [value_min, value_max].
void hsv_threshold(const cv::Mat &hsv, const Settings &s, const ValueRange &value, cv::Mat &mask);

// Pixels whose S and V lie in their ranges, any hue (0..179).
void sv_gate(const cv::Mat &hsv, const Settings &s, cv::Mat &mask);
void sv_gate(const cv::Mat &hsv, const Settings &s, const ValueRange &value, cv::Mat &mask);

}  // namespace usvpose
