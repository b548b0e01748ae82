#include "frame.h"

#include <cmath>
#include <cstdint>
#include <optional>
#include <stdexcept>

#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>

namespace usvpose {

bool is_yuv(PixelFormat f) {
  switch (f) {
    case PixelFormat::I420:
    case PixelFormat::NV12:
    case PixelFormat::NV21:
    case PixelFormat::Y42B:
    case PixelFormat::Y444: return true;
    default: return false;
  }
}

int channels(PixelFormat f) {
  if (is_yuv(f) || f == PixelFormat::GRAY8) return 1;
  if (f == PixelFormat::BGR || f == PixelFormat::RGB) return 3;
  return 4;
}

cv::Size chroma_subsampling(PixelFormat f) {
  switch (f) {
    case PixelFormat::I420:
    case PixelFormat::NV12:
    case PixelFormat::NV21: return {2, 2};
    case PixelFormat::Y42B: return {2, 1};
    default: return {1, 1};
  }
}

namespace {

struct YuvScale {
  double luma, chroma, offset;  // code value -> 0..255 scale
};

YuvScale scale_of(const YuvMatrix &m) {
  if (m.full_range) return {1.0, 1.0, 0.0};
  return {255.0 / 219.0, 255.0 / 224.0, 16.0};
}

// Rows give B, G, R from (Y, U, V, 1).
cv::Matx34d yuv_to_bgr_matrix(const YuvMatrix &m) {
  const YuvScale s = scale_of(m);
  const double kg = 1.0 - m.kr - m.kb;
  const double bu = 2.0 * (1.0 - m.kb) * s.chroma;
  const double rv = 2.0 * (1.0 - m.kr) * s.chroma;
  const double gu = -2.0 * m.kb * (1.0 - m.kb) / kg * s.chroma;
  const double gv = -2.0 * m.kr * (1.0 - m.kr) / kg * s.chroma;
  const double y0 = -s.offset * s.luma;
  return cv::Matx34d(s.luma, bu, 0.0, y0 - 128.0 * bu,
                     s.luma, gu, gv, y0 - 128.0 * (gu + gv),
                     s.luma, 0.0, rv, y0 - 128.0 * rv);
}

}  // namespace

cv::Vec3d rgb_to_yuv(const cv::Vec3d &rgb, const YuvMatrix &m) {
  const YuvScale s = scale_of(m);
  const double kg = 1.0 - m.kr - m.kb;
  const double y = m.kr * rgb[0] + kg * rgb[1] + m.kb * rgb[2];
  const double cb = (rgb[2] - y) / (2.0 * (1.0 - m.kb));
  const double cr = (rgb[0] - y) / (2.0 * (1.0 - m.kr));
  return {y / s.luma + s.offset, cb / s.chroma + 128.0, cr / s.chroma + 128.0};
}

namespace {

// cv::transform's arithmetic for an 8-bit 3 -> 3 channel matrix (OpenCV's
// transform_8u): the float matrix's coefficients times 1024, rounded; the
// offset times 1024, rounded, plus 512 (round to nearest); the sum shifted
// right by 10 and saturated. It takes that path only when the coefficients
// are small enough, and its last few pixels (the remainder after its vector
// loop) add (offset + 0.5f) * 1024 rounded instead, the same unless float
// rounding makes them differ; either way there is no fixed-point path here.
struct FixedMatrix {
  int c[3][4];  // rows B, G, R; columns Y, U, V, offset (rounding included)
};

std::optional<FixedMatrix> fixed_point(const cv::Matx34d &m) {
  FixedMatrix f;
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) {
      const float v = float(m(r, k));
      if (!(std::abs(v) < 32.f)) return std::nullopt;
      f.c[r][k] = cvRound(v * 1024);
    }
    const float o = float(m(r, 3));
    if (!(std::abs(o) < 32.f * 256)) return std::nullopt;
    f.c[r][3] = cvRound(o * 1024) + 512;
    if (cvRound((o + 0.5f) * 1024) != f.c[r][3]) return std::nullopt;
  }
  return f;
}

// One row of full-resolution Y, U, V to BGR, as cv::transform of the merged
// Y, U, V with `f`'s matrix would give it.
void yuv_row_to_bgr(const uchar *y, const uchar *u, const uchar *v, uchar *bgr, int n,
                    const FixedMatrix &f) {
  int x = 0;
#if CV_SIMD128
  using namespace cv;  // the universal intrinsics
  // (Y, U) pairs and (V, 0) pairs by (coefficient, coefficient) pairs: a
  // 16-bit multiply-add per pair, as transform_8u's own vector loop.
  v_int16x8 yu[3], v0[3];
  v_int32x4 offset[3];
  for (int r = 0; r < 3; ++r) {
    yu[r] = v_reinterpret_as_s16(v_setall_s32(int((uint32_t(uint16_t(f.c[r][1])) << 16) |
                                                   uint16_t(f.c[r][0]))));
    v0[r] = v_reinterpret_as_s16(v_setall_s32(int(uint16_t(f.c[r][2]))));
    offset[r] = v_setall_s32(f.c[r][3]);
  }
  for (; x <= n - 16; x += 16) {
    v_uint8x16 pairs_lo, pairs_hi;
    v_zip(v_load(y + x), v_load(u + x), pairs_lo, pairs_hi);
    v_uint16x8 p[4], vv[2];
    v_expand(pairs_lo, p[0], p[1]);
    v_expand(pairs_hi, p[2], p[3]);
    v_expand(v_load(v + x), vv[0], vv[1]);
    v_uint32x4 q[4];
    v_expand(vv[0], q[0], q[1]);
    v_expand(vv[1], q[2], q[3]);
    v_uint8x16 out[3];
    for (int r = 0; r < 3; ++r) {
      v_int32x4 sum[4];
      for (int i = 0; i < 4; ++i)
        sum[i] = (v_dotprod(v_reinterpret_as_s16(p[i]), yu[r]) +
                  v_dotprod(v_reinterpret_as_s16(q[i]), v0[r]) + offset[r]) >> 10;
      out[r] = v_pack_u(v_pack(sum[0], sum[1]), v_pack(sum[2], sum[3]));
    }
    v_store_interleave(bgr + 3 * x, out[0], out[1], out[2]);
  }
#endif
  for (; x < n; ++x)
    for (int r = 0; r < 3; ++r)
      bgr[3 * x + r] = cv::saturate_cast<uchar>(
          (f.c[r][0] * y[x] + f.c[r][1] * u[x] + f.c[r][2] * v[x] + f.c[r][3]) >> 10);
}

// The whole frame at once: chroma planes scaled up with cv::resize, merged
// with Y and converted with cv::transform. What yuv_to_bgr_banded() must
// equal, and what it leaves the cases it does not take to.
void yuv_to_bgr_whole(const FrameView &view, BgrScratch &scratch) {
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
  cv::Mat full_u = u, full_v = v, yuv;
  const cv::Size sub = chroma_subsampling(view.format);
  if (sub != cv::Size(1, 1)) {
    // Chroma sample i covers luma pixels 2i and 2i+1: scale by exactly
    // the subsampling and crop, since an odd size has (w+1)/2 samples and
    // scaling those straight to w would shift the chroma by up to a pixel.
    const cv::Size up(sub.width * u.cols, sub.height * u.rows);
    const bool crop = up.width >= size.width && up.height >= size.height;
    cv::resize(u, full_u, crop ? up : size, 0, 0, cv::INTER_LINEAR);
    cv::resize(v, full_v, crop ? up : size, 0, 0, cv::INTER_LINEAR);
    if (crop) {
      full_u = full_u(cv::Rect(cv::Point(0, 0), size));
      full_v = full_v(cv::Rect(cv::Point(0, 0), size));
    }
  }
  const cv::Mat planes[] = {view.planes[0], full_u, full_v};
  cv::merge(planes, 3, yuv);
  cv::transform(yuv, scratch.bgr, yuv_to_bgr_matrix(view.matrix));
}

// The same a band of chroma rows at a time, into small buffers that stay in
// cache: each band is scaled up with cv::resize with one more chroma row
// above and below than it covers, so every row kept was interpolated from
// the same two chroma rows, with the same weights, as in the whole plane
// (cv::resize computes each output row from its two source rows alone);
// rows are then converted straight from the three planes. Returns false,
// doing nothing, where it cannot be the same (chroma planes too small to
// scale by exactly the subsampling, U and V of different sizes, or a
// matrix cv::transform does not convert in fixed point).
bool yuv_to_bgr_banded(const FrameView &view, BgrScratch &scratch) {
  const int w = view.width, h = view.height;
  const bool packed = view.format == PixelFormat::NV12 || view.format == PixelFormat::NV21;
  const cv::Mat &luma = view.planes[0];
  const cv::Mat &c1 = view.planes[1];
  const cv::Size sub = chroma_subsampling(view.format);
  const cv::Size chroma = c1.size();
  if (luma.size() != cv::Size(w, h) || c1.depth() != CV_8U || c1.channels() != (packed ? 2 : 1))
    return false;
  if (!packed && (view.planes[2].size() != chroma || view.planes[2].type() != CV_8UC1))
    return false;
  if (sub.width * chroma.width < w || sub.height * chroma.height < h) return false;
  const std::optional<FixedMatrix> f = fixed_point(yuv_to_bgr_matrix(view.matrix));
  if (!f) return false;

  scratch.bgr.create(h, w, CV_8UC3);
  if (sub == cv::Size(1, 1)) {
    for (int r = 0; r < h; ++r)
      yuv_row_to_bgr(luma.ptr(r), c1.ptr(r), view.planes[2].ptr(r), scratch.bgr.ptr(r), w, *f);
    return true;
  }
  constexpr int kBand = 16;  // chroma rows converted per band
  const int band_rows = std::min(kBand + 2, chroma.height);
  const cv::Size up_band(sub.width * chroma.width, sub.height * band_rows);
  if (packed) {
    scratch.chroma[0].create(band_rows, chroma.width, CV_8UC1);
    scratch.chroma[1].create(band_rows, chroma.width, CV_8UC1);
  }
  scratch.chroma[2].create(up_band, CV_8UC1);
  scratch.chroma[3].create(up_band, CV_8UC1);
  const bool vu = view.format == PixelFormat::NV21;
  for (int r0 = 0; r0 * sub.height < h; r0 += kBand) {
    const int r1 = std::min(r0 + kBand, chroma.height);
    const int b0 = std::max(r0 - 1, 0), b1 = std::min(r1 + 1, chroma.height);
    const cv::Range rows(b0, b1);
    cv::Mat u, v;
    if (packed) {
      cv::Mat uv[] = {scratch.chroma[0].rowRange(0, b1 - b0), scratch.chroma[1].rowRange(0, b1 - b0)};
      cv::split(c1.rowRange(rows), uv);
      u = uv[vu ? 1 : 0];
      v = uv[vu ? 0 : 1];
    } else {
      u = c1.rowRange(rows);
      v = view.planes[2].rowRange(rows);
    }
    cv::Mat up_u = scratch.chroma[2].rowRange(0, sub.height * (b1 - b0));
    cv::Mat up_v = scratch.chroma[3].rowRange(0, sub.height * (b1 - b0));
    cv::resize(u, up_u, up_u.size(), 0, 0, cv::INTER_LINEAR);
    cv::resize(v, up_v, up_v.size(), 0, 0, cv::INTER_LINEAR);
    const int end = std::min(sub.height * r1, h);
    for (int r = sub.height * r0; r < end; ++r) {
      const int k = r - sub.height * b0;
      yuv_row_to_bgr(luma.ptr(r), up_u.ptr(k), up_v.ptr(k), scratch.bgr.ptr(r), w, *f);
    }
  }
  return true;
}

}  // namespace

cv::Mat to_bgr(const FrameView &view, BgrScratch &scratch) {
  const cv::Mat &p = view.planes[0];
  cv::Mat &out = scratch.bgr;
  switch (view.format) {
    case PixelFormat::BGR: return p;
    case PixelFormat::RGB: cv::cvtColor(p, out, cv::COLOR_RGB2BGR); return out;
    case PixelFormat::BGRx:
    case PixelFormat::BGRA: cv::cvtColor(p, out, cv::COLOR_BGRA2BGR); return out;
    case PixelFormat::RGBx:
    case PixelFormat::RGBA: cv::cvtColor(p, out, cv::COLOR_RGBA2BGR); return out;
    case PixelFormat::xRGB:
    case PixelFormat::xBGR: {
      out.create(p.size(), CV_8UC3);
      const int rgb[] = {3, 0, 2, 1, 1, 2};  // x R G B -> B G R
      const int bgr[] = {1, 0, 2, 1, 3, 2};  // x B G R -> B G R
      cv::mixChannels(&p, 1, &out, 1, view.format == PixelFormat::xRGB ? rgb : bgr, 3);
      return out;
    }
    case PixelFormat::GRAY8: cv::cvtColor(p, out, cv::COLOR_GRAY2BGR); return out;
    case PixelFormat::I420:
    case PixelFormat::NV12:
    case PixelFormat::NV21:
    case PixelFormat::Y42B:
    case PixelFormat::Y444:
      if (!yuv_to_bgr_banded(view, scratch)) yuv_to_bgr_whole(view, scratch);
      return out;
  }
  throw std::invalid_argument("unsupported pixel format");
}

cv::Mat to_bgr(const FrameView &view, cv::Mat &scratch) {
  BgrScratch s;
  s.bgr = scratch;
  const cv::Mat out = to_bgr(view, s);
  scratch = s.bgr;
  return out;
}

}  // namespace usvpose
