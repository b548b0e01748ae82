#include "color.h"

#include <algorithm>

#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>

namespace usvpose {

void to_hsv(const cv::Mat &bgr, const Settings &s, cv::Mat &blurred, cv::Mat &hsv) {
  if (s.blur > 0) {
    cv::GaussianBlur(bgr, blurred, cv::Size(s.blur, s.blur), 0);
    cv::cvtColor(blurred, hsv, cv::COLOR_BGR2HSV);
  } else {
    cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
  }
}

void to_equalized_hsv(const cv::Mat &bgr, const Settings &s, cv::Mat &hsv) {
  cv::Mat blurred;
  to_hsv(bgr, s, blurred, hsv);
  if (s.equalize) {
    cv::Mat planes[3];
    cv::split(hsv, planes);
    cv::equalizeHist(planes[2], planes[2]);
    cv::merge(planes, 3, hsv);
  }
}

namespace {

// cv::inRange's reading of integer bounds for 8-bit data: saturated to
// 0..255, and an empty range (lo > hi, or wholly outside 0..255) as 1..0.
ValueRange bounds(int lo, int hi) {
  if (lo > hi || lo > 255 || hi < 0) return {1, 0};
  return {std::max(lo, 0), std::min(hi, 255)};
}

// Pixels of `hsv` whose H lies in `h0` or `h1`, S in `sat` and V in `val`
// (each already as bounds() gives them), as 255, others 0: what
// cv::inRange over h0 OR'ed with cv::inRange over h1 gives, in one pass.
void in_box(const cv::Mat &hsv, const ValueRange &h0, const ValueRange &h1, const ValueRange &sat,
            const ValueRange &val, cv::Mat &mask) {
  CV_Assert(hsv.type() == CV_8UC3);
  mask.create(hsv.size(), CV_8UC1);
  for (int r = 0; r < hsv.rows; ++r) {
    const uchar *p = hsv.ptr(r);
    uchar *m = mask.ptr(r);
    int x = 0;
#if CV_SIMD128
    using namespace cv;  // the universal intrinsics
    const v_uint8x16 h0lo = v_setall_u8(uchar(h0.lo)), h0hi = v_setall_u8(uchar(h0.hi));
    const v_uint8x16 h1lo = v_setall_u8(uchar(h1.lo)), h1hi = v_setall_u8(uchar(h1.hi));
    const v_uint8x16 slo = v_setall_u8(uchar(sat.lo)), shi = v_setall_u8(uchar(sat.hi));
    const v_uint8x16 vlo = v_setall_u8(uchar(val.lo)), vhi = v_setall_u8(uchar(val.hi));
    for (; x <= hsv.cols - 16; x += 16) {
      v_uint8x16 h, s, v;
      v_load_deinterleave(p + 3 * x, h, s, v);
      const v_uint8x16 hue = ((h >= h0lo) & (h <= h0hi)) | ((h >= h1lo) & (h <= h1hi));
      v_store(m + x, hue & (s >= slo) & (s <= shi) & (v >= vlo) & (v <= vhi));
    }
#endif
    for (; x < hsv.cols; ++x) {
      const int h = p[3 * x], s = p[3 * x + 1], v = p[3 * x + 2];
      const bool hue = (h >= h0.lo && h <= h0.hi) || (h >= h1.lo && h <= h1.hi);
      m[x] = hue && s >= sat.lo && s <= sat.hi && v >= val.lo && v <= val.hi ? 255 : 0;
    }
  }
}

}  // namespace

ValueRange gated_values(const cv::Mat &hsv, const Settings &s) {
  const ValueRange gate = bounds(s.value_min, s.value_max);
  if (!s.equalize || hsv.empty() || gate.lo > gate.hi) return gate;
  // The histogram of V, counted in four tables so that consecutive pixels
  // of one value do not wait on each other (cv::calcHist of one channel of
  // three takes twice as long).
  CV_Assert(hsv.type() == CV_8UC3);
  int counts[4][256] = {};
  for (int r = 0; r < hsv.rows; ++r) {
    const uchar *v = hsv.ptr(r) + 2;
    int x = 0;
    for (; x <= hsv.cols - 4; x += 4) {
      ++counts[0][v[3 * x]];
      ++counts[1][v[3 * x + 3]];
      ++counts[2][v[3 * x + 6]];
      ++counts[3][v[3 * x + 9]];
    }
    for (; x < hsv.cols; ++x) ++counts[0][v[3 * x]];
  }
  int hist[256];
  for (int k = 0; k < 256; ++k) hist[k] = counts[0][k] + counts[1][k] + counts[2][k] + counts[3][k];
  // cv::equalizeHist's table: 0 for the lowest value present, then the
  // cumulative count above it scaled to 0..255 (all pixels alike: that value).
  const int total = int(hsv.total());
  int i = 0;
  while (hist[i] == 0) ++i;
  const int first = i;
  if (hist[i] == total)
    return first >= gate.lo && first <= gate.hi ? ValueRange{first, first} : ValueRange{1, 0};
  uchar lut[256] = {};
  const float scale = (256 - 1.f) / float(total - hist[i]);
  int sum = 0;
  for (lut[i++] = 0; i < 256; ++i) {
    sum += hist[i];
    lut[i] = cv::saturate_cast<uchar>(sum * scale);
  }
  // The table does not decrease from `first` on (no pixel is below it).
  ValueRange out{1, 0};
  int v = first;
  while (v < 256 && lut[v] < gate.lo) ++v;
  if (v == 256 || lut[v] > gate.hi) return out;
  out.lo = v;
  while (v < 256 && lut[v] <= gate.hi) ++v;
  out.hi = v - 1;
  return out;
}

void hsv_threshold(const cv::Mat &hsv, const Settings &s, const ValueRange &value, cv::Mat &mask) {
  const ValueRange sat = bounds(s.saturation_min, s.saturation_max);
  const ValueRange val = bounds(value.lo, value.hi);
  if (s.hue_min <= s.hue_max)
    in_box(hsv, bounds(s.hue_min, s.hue_max), {1, 0}, sat, val, mask);
  else
    in_box(hsv, bounds(s.hue_min, 179), bounds(0, s.hue_max), sat, val, mask);
}

void hsv_threshold(const cv::Mat &hsv, const Settings &s, cv::Mat &mask) {
  hsv_threshold(hsv, s, ValueRange{s.value_min, s.value_max}, mask);
}

void sv_gate(const cv::Mat &hsv, const Settings &s, const ValueRange &value, cv::Mat &mask) {
  in_box(hsv, bounds(0, 179), {1, 0}, bounds(s.saturation_min, s.saturation_max),
         bounds(value.lo, value.hi), mask);
}

void sv_gate(const cv::Mat &hsv, const Settings &s, cv::Mat &mask) {
  sv_gate(hsv, s, ValueRange{s.value_min, s.value_max}, mask);
}

}  // namespace usvpose
