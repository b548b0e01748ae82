#include "frame.h"

#include <algorithm>
#include <stdexcept>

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

cv::Mat grown(cv::Mat &store, const cv::Size &size, int type) {
  const size_t need = std::max<size_t>(1, size_t(size.area()) * CV_ELEM_SIZE(type));
  if (store.empty() || store.total() * store.elemSize() < need) store.create(1, int(need), CV_8UC1);
  return cv::Mat(size, type, store.data);
}

namespace {

// Each chroma plane scaled up by exactly the subsampling (cv::resize,
// INTER_LINEAR) and cropped, merged with Y and converted with cv::transform,
// every intermediate image in `scratch.stores`.
void yuv_to_bgr(const FrameView &view, BgrScratch &scratch) {
  const cv::Size size(view.width, view.height);
  cv::Mat u, v;
  if (view.format == PixelFormat::NV12 || view.format == PixelFormat::NV21) {
    cv::Mat split[2];
    for (int i = 0; i < 2; ++i) split[i] = grown(scratch.stores[i], view.planes[1].size(), CV_8UC1);
    cv::split(view.planes[1], split);
    const bool vu = view.format == PixelFormat::NV21;
    u = split[vu ? 1 : 0];
    v = split[vu ? 0 : 1];
  } else {
    u = view.planes[1];
    v = view.planes[2];
  }
  cv::Mat full_u = u, full_v = v;
  const cv::Size sub = chroma_subsampling(view.format);
  if (sub != cv::Size(1, 1)) {
    // Chroma sample i covers luma pixels 2i and 2i+1: scale by exactly
    // the subsampling and crop, since an odd size has (w+1)/2 samples and
    // scaling those straight to w would shift the chroma by up to a pixel.
    const cv::Size up(sub.width * u.cols, sub.height * u.rows);
    const bool crop = up.width >= size.width && up.height >= size.height;
    full_u = grown(scratch.stores[2], crop ? up : size, CV_8UC1);
    full_v = grown(scratch.stores[3], crop ? up : size, CV_8UC1);
    cv::resize(u, full_u, crop ? up : size, 0, 0, cv::INTER_LINEAR);
    cv::resize(v, full_v, crop ? up : size, 0, 0, cv::INTER_LINEAR);
    if (crop) {
      full_u = full_u(cv::Rect(cv::Point(0, 0), size));
      full_v = full_v(cv::Rect(cv::Point(0, 0), size));
    }
  }
  const cv::Mat planes[] = {view.planes[0], full_u, full_v};
  cv::Mat yuv = grown(scratch.stores[4], size, CV_8UC3);
  cv::merge(planes, 3, yuv);
  cv::transform(yuv, scratch.bgr, yuv_to_bgr_matrix(view.matrix));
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
      yuv_to_bgr(view, scratch);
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

FrameView crop(const FrameView &view, cv::Rect &r) {
  const cv::Size sub = chroma_subsampling(view.format);
  const cv::Rect frame(0, 0, view.width, view.height);
  r &= frame;
  // Whole chroma samples: the start down to a multiple of the subsampling,
  // the end up to one (or to the frame's end).
  const int x0 = r.x / sub.width * sub.width, y0 = r.y / sub.height * sub.height;
  const int x1 = std::min(view.width, (r.x + r.width + sub.width - 1) / sub.width * sub.width);
  const int y1 = std::min(view.height, (r.y + r.height + sub.height - 1) / sub.height * sub.height);
  r = cv::Rect(x0, y0, std::max(0, x1 - x0), std::max(0, y1 - y0));
  FrameView out = view;
  out.width = r.width;
  out.height = r.height;
  if (r.empty()) {
    for (cv::Mat &p : out.planes) p = cv::Mat();
    return out;
  }
  out.planes[0] = view.planes[0](r);
  if (is_yuv(view.format)) {
    const int n = view.format == PixelFormat::NV12 || view.format == PixelFormat::NV21 ? 2 : 3;
    for (int i = 1; i < n; ++i) {
      const cv::Mat &c = view.planes[i];
      const int cx1 = std::min(c.cols, (x1 + sub.width - 1) / sub.width);
      const int cy1 = std::min(c.rows, (y1 + sub.height - 1) / sub.height);
      out.planes[i] = c(cv::Rect(x0 / sub.width, y0 / sub.height, cx1 - x0 / sub.width,
                                 cy1 - y0 / sub.height));
    }
  }
  return out;
}

void luma(const FrameView &view, const cv::Rect &r, cv::Mat &out) {
  const cv::Rect part = r & cv::Rect(0, 0, view.width, view.height);
  if (part.empty()) {
    out.release();
    return;
  }
  if (is_yuv(view.format) || view.format == PixelFormat::GRAY8) {
    view.planes[0](part).copyTo(out);
    return;
  }
  cv::Rect whole = part;  // a packed format has no chroma samples to widen to
  cv::Mat bgr;
  cv::cvtColor(to_bgr(crop(view, whole), bgr), out, cv::COLOR_BGR2GRAY);
}

FrameView resized(const FrameView &view, const cv::Size &size, int interpolation,
                  cv::Mat scratch[4]) {
  FrameView out;
  out.width = size.width;
  out.height = size.height;
  out.matrix = view.matrix;
  if (!is_yuv(view.format)) {
    out.format = view.format;
    cv::resize(view.planes[0], scratch[0], size, 0, 0, interpolation);
    out.planes[0] = scratch[0];
    return out;
  }
  out.format = PixelFormat::Y444;
  cv::resize(view.planes[0], scratch[0], size, 0, 0, interpolation);
  if (view.format == PixelFormat::NV12 || view.format == PixelFormat::NV21) {
    cv::resize(view.planes[1], scratch[3], size, 0, 0, interpolation);  // UV (or VU) pairs
    const bool vu = view.format == PixelFormat::NV21;
    const int from_to[] = {vu ? 1 : 0, 0, vu ? 0 : 1, 1};
    scratch[1].create(size, CV_8UC1);
    scratch[2].create(size, CV_8UC1);
    cv::Mat dst[] = {scratch[1], scratch[2]};
    cv::mixChannels(&scratch[3], 1, dst, 2, from_to, 2);
  } else {
    cv::resize(view.planes[1], scratch[1], size, 0, 0, interpolation);
    cv::resize(view.planes[2], scratch[2], size, 0, 0, interpolation);
  }
  for (int i = 0; i < 3; ++i) out.planes[i] = scratch[i];
  return out;
}

}  // namespace usvpose
