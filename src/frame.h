// A non-owning, stride-aware view of one video frame in its own pixel format,
// and its conversion to the BGR image the algorithms work on.
#pragma once

#include <opencv2/core.hpp>

namespace usvpose {

enum class PixelFormat {
  I420, NV12, BGR, RGB, BGRx, RGBx, xBGR, xRGB, BGRA, RGBA,
  Y444, Y42B, NV21,  // what decoders give besides I420/NV12 (x264 picks Y444 for RGB input)
  GRAY8              // luma only: no colour to find the boat by
};

// How YUV maps to RGB: luma coefficients Kr and Kb (BT.601: 0.299/0.114,
// BT.709: 0.2126/0.0722) and whether Y/UV use the full 0..255 range.
struct YuvMatrix {
  double kr = 0.299, kb = 0.114;
  bool full_range = false;
};

struct FrameView {
  PixelFormat format = PixelFormat::BGR;
  int width = 0, height = 0;
  // Planes wrap the caller's memory with its strides: one plane for packed
  // formats (CV_8UC3/CV_8UC4) and GRAY8 (CV_8UC1), Y + UV (CV_8UC2) for NV12,
  // Y + VU for NV21, Y + U + V for I420, Y42B and Y444.
  cv::Mat planes[3];
  YuvMatrix matrix;
};

bool is_yuv(PixelFormat f);   // Y and chroma planes (not GRAY8)
int channels(PixelFormat f);  // bytes per pixel of a packed format (1 for planar ones)
// Luma pixels per chroma sample across and down: 2x2 for I420, NV12 and
// NV21, 2x1 for Y42B, 1x1 for Y444 (and for formats without chroma planes).
cv::Size chroma_subsampling(PixelFormat f);

// A continuous matrix of `size` and `type` over `store`'s memory, which is
// grown as needed and never shrunk: scratch whose size changes from call to
// call (windows, blobs) is not reallocated each time. What was in it is
// kept only while the size and type stay the same. The matrix is a view of
// the store's memory, not a reference to it: it is valid until the store
// next grows.
cv::Mat grown(cv::Mat &store, const cv::Size &size, int type);

// What to_bgr() converts into: the BGR image and the intermediate images of
// a YUV frame. Keep one from frame to frame and conversion allocates nothing
// once the largest size has been seen.
struct BgrScratch {
  cv::Mat bgr;
  // Stores (grown()) of NV12/NV21's U and V split, U and V scaled up, and
  // Y, U, V at full resolution merged.
  cv::Mat stores[5];
};

// `view` as an 8-bit BGR image. A BGR view is returned as it is (its own
// memory, no copy); any other format is converted into `scratch.bgr`, which
// is (re)allocated as needed and never shares a view's memory.
cv::Mat to_bgr(const FrameView &view, BgrScratch &scratch);
// The same, converting into `scratch` (the other images are made per call).
cv::Mat to_bgr(const FrameView &view, cv::Mat &scratch);

// RGB (0..255) to the Y, U, V code values of `m`; used to draw in YUV frames.
cv::Vec3d rgb_to_yuv(const cv::Vec3d &rgb, const YuvMatrix &m);

// The part of `view` inside `r` (luma pixels; clipped to the frame), as a
// view of the same memory. `r` is widened to start and end on whole chroma
// samples, and receives the rectangle the view covers. Converted with
// to_bgr, the crop equals the whole frame's conversion at every pixel
// farther than kCropMargin from a side of `r` that is not the frame's (the
// chroma upsampling reads one sample beyond).
FrameView crop(const FrameView &view, cv::Rect &r);
constexpr int kCropMargin = 2;

// The luma of `view` inside `r` (clipped to the frame) copied into `out`
// (kept from call to call): a YUV or GRAY8 frame's Y plane as it is, a packed
// one converted (cv::COLOR_BGR2GRAY's weights). Empty when `r` misses the
// frame.
void luma(const FrameView &view, const cv::Rect &r, cv::Mat &out);

// `view` scaled to `size` with `interpolation` (cv::resize), as a view of
// `scratch` (kept from call to call, nothing is reallocated once the size
// settles; the fourth holds NV12's scaled chroma pairs): a YUV frame becomes
// Y444 (every plane at `size`), a packed one stays in its format. For
// statistics and coarse looks at the frame.
FrameView resized(const FrameView &view, const cv::Size &size, int interpolation,
                  cv::Mat scratch[4]);

}  // namespace usvpose
