#include "overlay.h"

#include <cmath>
#include <cstdio>
#include <functional>
#include <vector>

#include <opencv2/imgproc.hpp>

namespace usvpose {

namespace {

// One plane to draw into: its pixels, its subsampling and the colour's code
// values in its channel order.
struct Plane {
  cv::Mat mat;
  cv::Size sub;  // luma pixels per sample across and down
  cv::Scalar colour;
};

std::vector<Plane> planes_for(const FrameView &v, const cv::Vec3d &rgb) {
  const double r = rgb[0], g = rgb[1], b = rgb[2];
  const cv::Size one(1, 1), sub = chroma_subsampling(v.format);
  switch (v.format) {
    case PixelFormat::I420:
    case PixelFormat::Y42B:
    case PixelFormat::Y444: {
      const cv::Vec3d yuv = rgb_to_yuv(rgb, v.matrix);
      return {{v.planes[0], one, cv::Scalar(yuv[0])},
              {v.planes[1], sub, cv::Scalar(yuv[1])},
              {v.planes[2], sub, cv::Scalar(yuv[2])}};
    }
    case PixelFormat::NV12:
    case PixelFormat::NV21: {
      const cv::Vec3d yuv = rgb_to_yuv(rgb, v.matrix);
      const bool vu = v.format == PixelFormat::NV21;
      return {{v.planes[0], one, cv::Scalar(yuv[0])},
              {v.planes[1], sub, vu ? cv::Scalar(yuv[2], yuv[1]) : cv::Scalar(yuv[1], yuv[2])}};
    }
    case PixelFormat::GRAY8: return {{v.planes[0], one, cv::Scalar(rgb_to_yuv(rgb, v.matrix)[0])}};
    case PixelFormat::BGR: return {{v.planes[0], one, cv::Scalar(b, g, r)}};
    case PixelFormat::RGB: return {{v.planes[0], one, cv::Scalar(r, g, b)}};
    case PixelFormat::BGRx:
    case PixelFormat::BGRA: return {{v.planes[0], one, cv::Scalar(b, g, r, 255)}};
    case PixelFormat::RGBx:
    case PixelFormat::RGBA: return {{v.planes[0], one, cv::Scalar(r, g, b, 255)}};
    case PixelFormat::xRGB: return {{v.planes[0], one, cv::Scalar(255, r, g, b)}};
    case PixelFormat::xBGR: return {{v.planes[0], one, cv::Scalar(255, b, g, r)}};
  }
  return {};
}

constexpr int kShift = 4;  // sub-pixel bits for OpenCV drawing

// GST_VIDEO_OVERLAY_COMPOSITION_FORMAT_RGB is ARGB in native word order:
// bytes B, G, R, A on little-endian machines, A, R, G, B on big-endian ones.
#if G_BYTE_ORDER == G_LITTLE_ENDIAN
constexpr PixelFormat kCanvasFormat = PixelFormat::BGRA;
constexpr int kCanvasAlpha = 3;
#else
constexpr PixelFormat kCanvasFormat = PixelFormat::xRGB;
constexpr int kCanvasAlpha = 0;
#endif
// A frame position in the coordinates of a plane subsampled by `sub`, pixel
// centres at integers in both: chroma sample i covers luma pixels
// sub*i .. sub*i+sub-1, so luma x is at (x + 0.5) / sub - 0.5.
cv::Point fixed(const cv::Point2d &p, int sub) {
  return cv::Point(int(std::lround(((p.x + 0.5) / sub - 0.5) * (1 << kShift))),
                   int(std::lround(((p.y + 0.5) / sub - 0.5) * (1 << kShift))));
}

// Draws with `paint(mat, sub, colour)` into every plane of the frame.
void paint(const FrameView &v, const cv::Vec3d &rgb,
           const std::function<void(cv::Mat &, int, const cv::Scalar &)> &draw) {
  cv::Mat drawn;  // for planes subsampled across only (Y42B), shared by U and V
  for (Plane &p : planes_for(v, rgb)) {
    if (p.sub.width == p.sub.height) {
      draw(p.mat, p.sub.width, p.colour);
      continue;
    }
    // OpenCV draws at one scale for both axes: draw a full-resolution mask
    // and colour every sample that covers a drawn pixel.
    if (drawn.empty()) {
      cv::Mat full = cv::Mat::zeros(p.mat.rows * p.sub.height, p.mat.cols * p.sub.width, CV_8UC1);
      draw(full, 1, cv::Scalar(255));
      cv::resize(full, drawn, p.mat.size(), 0, 0, cv::INTER_AREA);
    }
    p.mat.setTo(p.colour, drawn);
  }
}

// Paints `rgb` into every plane of the frame where `mask` (CV_8UC1, placed
// at `at` in the frame) is set. `at` and the mask's size are whole chroma
// samples of the frame's format; the mask may reach past the frame's
// edges. A chroma sample is painted when any pixel it covers is.
void paint_mask(const FrameView &v, const cv::Vec3d &rgb, const cv::Mat &mask, const cv::Point &at) {
  cv::Mat small;
  for (Plane &p : planes_for(v, rgb)) {
    const cv::Rect in_plane(at.x / p.sub.width, at.y / p.sub.height, mask.cols / p.sub.width,
                            mask.rows / p.sub.height);
    const cv::Rect seen = in_plane & cv::Rect(0, 0, p.mat.cols, p.mat.rows);
    if (seen.empty()) continue;
    const cv::Mat *m = &mask;
    if (p.sub != cv::Size(1, 1)) {
      cv::resize(mask, small, in_plane.size(), 0, 0, cv::INTER_AREA);
      m = &small;
    }
    p.mat(seen).setTo(p.colour, (*m)(seen - in_plane.tl()));
  }
}

void line(const FrameView &v, cv::Point2d a, cv::Point2d b, const cv::Vec3d &rgb, int t,
          bool arrow = false) {
  paint(v, rgb, [&](cv::Mat &m, int sub, const cv::Scalar &c) {
    const int th = std::max(1, t / sub);
    if (arrow)
      cv::arrowedLine(m, fixed(a, sub), fixed(b, sub), c, th, cv::LINE_8, kShift, 0.25);
    else
      cv::line(m, fixed(a, sub), fixed(b, sub), c, th, cv::LINE_8, kShift);
  });
}

}  // namespace

void draw_overlay(const FrameView &v, const GstUsvPoseMeta &pose, unsigned flags, bool box,
                  const std::optional<cv::Point2d> &target) {
  if (flags == 0) return;
  const int t = std::max(1, int(std::lround(std::min(v.width, v.height) / 360.0)));
  const cv::Vec3d green(0, 255, 0), yellow(255, 255, 0), orange(255, 128, 0), white(255, 255, 255);
  const bool tracking = pose.state == GST_USV_POSE_STATE_TRACKING;
  const cv::Point2d c(pose.x, pose.y);
  const cv::Point2d u(std::cos(pose.theta), std::sin(pose.theta));

  // The target first, under the pose: a line from the boat to it while
  // tracking, and a circle on it (on every frame, so that a target set with
  // a right-click shows at once). A point far off the frame draws nothing.
  const cv::Vec3d cyan(0, 255, 255);
  if (target && (flags & OVERLAY_TARGET) && std::isfinite(target->x) &&
      std::isfinite(target->y) && std::fabs(target->x) < 1e6 && std::fabs(target->y) < 1e6) {
    const cv::Point2d at = *target;
    if (tracking) line(v, c, at, cyan, t);
    const double radius = 5.0 * t;
    paint(v, cyan, [&](cv::Mat &m, int sub, const cv::Scalar &col) {
      cv::circle(m, fixed(at, sub), int(std::lround(radius / sub * (1 << kShift))), col,
                 std::max(1, t / sub), cv::LINE_8, kShift);
    });
  }
  if (tracking && (flags & OVERLAY_SHAPE)) {
    const double deg = pose.theta * 180.0 / M_PI;
    if (box) {
      cv::Point2f corners[4];
      cv::RotatedRect(cv::Point2f(float(c.x), float(c.y)),
                      cv::Size2f(float(pose.width), float(pose.height)), float(deg))
          .points(corners);
      for (int i = 0; i < 4; ++i) line(v, corners[i], corners[(i + 1) % 4], green, t);
    } else {
      paint(v, green, [&](cv::Mat &m, int sub, const cv::Scalar &col) {
        const cv::Size axes(int(std::lround(pose.width / 2 / sub * (1 << kShift))),
                            int(std::lround(pose.height / 2 / sub * (1 << kShift))));
        cv::ellipse(m, fixed(c, sub), axes, deg, 0, 360, col, std::max(1, t / sub), cv::LINE_8,
                    kShift);
      });
    }
  }
  if (tracking && (flags & OVERLAY_AXIS)) {
    const double half = std::max(pose.width / 2, 4.0 * t);
    line(v, c - u * half, c + u * half, yellow, t);
  }
  if (tracking && pose.has_heading && (flags & OVERLAY_HEADING)) {
    const cv::Point2d h(std::cos(pose.heading), std::sin(pose.heading));
    line(v, c, c + h * std::max(pose.width, 12.0 * t), orange, t, true);
  }
  if (tracking && (flags & OVERLAY_CROSSHAIR)) {
    const double arm = 6.0 * t;
    line(v, c - cv::Point2d(arm, 0), c + cv::Point2d(arm, 0), green, t);
    line(v, c - cv::Point2d(0, arm), c + cv::Point2d(0, arm), green, t);
  }
  if (flags & OVERLAY_LABEL) {
    char text[96];
    if (tracking)
      std::snprintf(text, sizeof text, "%s x=%.1f y=%.1f theta=%.2f conf=%.2f",
                    gst_usv_pose_state_get_name(pose.state), pose.x, pose.y, pose.theta,
                    pose.confidence);
    else
      std::snprintf(text, sizeof text, "%s", gst_usv_pose_state_get_name(pose.state));
    const double scale = std::max(0.35, std::min(v.width, v.height) / 900.0);
    const cv::Point org(int(8.0 * t), int(8.0 * t + 22.0 * scale));
    // White on a dark outline, readable on glare and on dark water alike.
    // The text is drawn once, as a mask over its own box, and the outline
    // is that mask grown by the line width (a stroke three times as wide):
    // painting through the two masks costs a fraction of drawing the text
    // into every plane twice.
    int baseline = 0;
    const cv::Size size = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, scale, t, &baseline);
    const cv::Size sub = chroma_subsampling(v.format);
    const int margin = 2 * t + 2;
    auto down = [](int x, int step) { return std::max(0, x) / step * step; };
    auto up = [](int x, int step) { return (x + step - 1) / step * step; };
    const cv::Point at(down(org.x - margin, sub.width), down(org.y - size.height - margin, sub.height));
    const cv::Point end(up(org.x + size.width + margin, sub.width), up(org.y + baseline + margin, sub.height));
    cv::Mat letters = cv::Mat::zeros(end.y - at.y, end.x - at.x, CV_8UC1), outline;
    cv::putText(letters, text, org - at, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(255), t, cv::LINE_8);
    cv::dilate(letters, outline, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * t + 1, 2 * t + 1)));
    paint_mask(v, cv::Vec3d(0, 0, 0), outline, at);
    paint_mask(v, white, letters, at);
  }
}

namespace {

// The drawn part of a transparent canvas as an overlay rectangle; clears it
// for the next frame.
GstVideoOverlayRectangle *take_rectangle(cv::Mat &canvas) {
  cv::Mat alpha;
  cv::extractChannel(canvas, alpha, kCanvasAlpha);
  const cv::Rect r = cv::boundingRect(alpha);
  if (r.empty()) return nullptr;
  GstBuffer *buf = gst_buffer_new_allocate(nullptr, gsize(r.area()) * 4, nullptr);
  GstMapInfo map;
  if (!gst_buffer_map(buf, &map, GST_MAP_WRITE)) {
    gst_buffer_unref(buf);
    return nullptr;
  }
  canvas(r).copyTo(cv::Mat(r.height, r.width, CV_8UC4, map.data));
  gst_buffer_unmap(buf, &map);
  gst_buffer_add_video_meta(buf, GST_VIDEO_FRAME_FLAG_NONE, GST_VIDEO_OVERLAY_COMPOSITION_FORMAT_RGB,
                            guint(r.width), guint(r.height));
  GstVideoOverlayRectangle *rect = gst_video_overlay_rectangle_new_raw(
      buf, r.x, r.y, guint(r.width), guint(r.height), GST_VIDEO_OVERLAY_FORMAT_FLAG_NONE);
  gst_buffer_unref(buf);
  canvas(r).setTo(cv::Scalar::all(0));
  return rect;
}

}  // namespace

GstVideoOverlayComposition *overlay_composition(const GstUsvPoseMeta &pose, unsigned flags,
                                                bool box, int width, int height,
                                                cv::Mat &canvas,
                                                const std::optional<cv::Point2d> &target) {
  if (flags == 0) return nullptr;
  if (canvas.rows != height || canvas.cols != width || canvas.type() != CV_8UC4)
    canvas = cv::Mat::zeros(height, width, CV_8UC4);
  FrameView v;
  v.format = kCanvasFormat;
  v.width = width;
  v.height = height;
  v.planes[0] = canvas;
  // The label and the pose go into separate rectangles so that neither
  // spans the frame from the corner to the boat.
  GstVideoOverlayComposition *comp = nullptr;
  for (const unsigned part : {flags & OVERLAY_LABEL, flags & ~unsigned(OVERLAY_LABEL)}) {
    if (!part) continue;
    draw_overlay(v, pose, part, box, target);
    GstVideoOverlayRectangle *rect = take_rectangle(canvas);
    if (!rect) continue;
    if (comp)
      gst_video_overlay_composition_add_rectangle(comp, rect);
    else
      comp = gst_video_overlay_composition_new(rect);
    gst_video_overlay_rectangle_unref(rect);
  }
  return comp;
}

void show_map(const FrameView &v, const cv::Mat &map) {
  const cv::Mat grey = map.empty() ? cv::Mat::zeros(v.height, v.width, CV_8UC1) : map;
  if (v.format == PixelFormat::GRAY8) {
    grey.copyTo(v.planes[0]);
    return;
  }
  if (is_yuv(v.format)) {
    cv::Mat y = v.planes[0];
    if (v.matrix.full_range)
      grey.copyTo(y);
    else
      grey.convertTo(y, CV_8U, 219.0 / 255.0, 16.0);
    for (int i = 1; i < 3; ++i)
      if (!v.planes[i].empty()) cv::Mat(v.planes[i]).setTo(cv::Scalar::all(128));
    return;
  }
  cv::Mat out = v.planes[0], planes[4] = {grey, grey, grey, cv::Mat(grey.size(), CV_8UC1, cv::Scalar(255))};
  // Grey is the same in every channel order; only the 4th-channel position
  // (alpha or padding) differs, and filling it with 255 is right for both.
  if (v.format == PixelFormat::xRGB || v.format == PixelFormat::xBGR) std::swap(planes[0], planes[3]);
  cv::Mat merged;
  cv::merge(planes, size_t(out.channels()), merged);
  merged.copyTo(out);
}

}  // namespace usvpose
