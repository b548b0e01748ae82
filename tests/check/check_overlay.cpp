// The overlay: drawn where the pose is (the crosshair on x, y, the axis line
// at theta) in every format; drawn into the pixels, or handed downstream as
// a GstVideoOverlayComposition meta when downstream says it blends those;
// line widths and text grow with the frame.
#include <algorithm>
#include <climits>

#include "check_common.h"

#include <gst/video/video-overlay-composition.h>

using namespace check;

namespace {

const synth::Ellipse kBoat = ellipse(320.37, 240.61, 40, 16, 0.4);

// Pushes `frame` through usvpose (default overlay); with `blends`, the
// harness's downstream announces GstVideoOverlayComposition support.
GstBuffer *run(const cv::Mat &frame, bool blends) {
  GstHarness *h = usvpose_harness(caps_string("BGR", frame.cols, frame.rows));
  if (blends)
    gst_harness_add_propose_allocation_meta(h, GST_VIDEO_OVERLAY_COMPOSITION_META_API_TYPE,
                                            nullptr);
  GstBuffer *out = push_pull(h, bgr_buffer(frame));
  gst_harness_teardown(h);
  return out;
}

size_t differing(const cv::Mat &a, const cv::Mat &b) {
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  return size_t(cv::countNonZero(diff.reshape(1)));
}

// Rows [top, bottom) holding the pixels that differ between a and b within
// the top-left label area (above the boat).
int label_height(const cv::Mat &a, const cv::Mat &b) {
  const cv::Rect area(0, 0, a.cols / 2, a.rows / 5);
  cv::Mat diff, grey;
  cv::absdiff(a(area), b(area), diff);
  cv::cvtColor(diff, grey, cv::COLOR_BGR2GRAY);
  const cv::Rect r = cv::boundingRect(grey);
  return r.height;
}

const char *const kFormats[] = {"I420", "NV12", "BGR",  "RGB",  "BGRx",
                                "RGBx", "xBGR", "xRGB", "BGRA", "RGBA"};

// The pixels the overlay changed, read straight from the planes: for the
// RGB formats, pixels with any channel changed by more than 40 (the drawn
// colours differ from the water and the boat by 100 and more); for YUV,
// luma pixels whose Y changed by more than 20 and, apart, chroma samples
// whose U or V did, placed at the centre of the 2x2 luma pixels they cover.
struct Changes {
  std::vector<cv::Point2d> pixels, chroma;
};

Changes changes(GstBuffer *before, GstBuffer *after, const std::string &caps) {
  GstCaps *c = gst_caps_from_string(caps.c_str());
  GstVideoInfo info;
  fail_unless(gst_video_info_from_caps(&info, c));
  gst_caps_unref(c);
  GstVideoFrame a, b;
  fail_unless(gst_video_frame_map(&a, &info, before, GST_MAP_READ));
  fail_unless(gst_video_frame_map(&b, &info, after, GST_MAP_READ));
  Changes out;
  auto scan = [&](int plane, int comp, int threshold, std::vector<cv::Point2d> &into,
                  double scale, double offset) {
    const int w = GST_VIDEO_FRAME_COMP_WIDTH(&a, comp), h = GST_VIDEO_FRAME_COMP_HEIGHT(&a, comp);
    const int ps = GST_VIDEO_FRAME_COMP_PSTRIDE(&a, comp);
    const int n = GST_VIDEO_INFO_IS_YUV(&info) ? (plane == 1 && ps == 2 ? 2 : 1) : ps;
    for (int y = 0; y < h; ++y) {
      const auto *ra = static_cast<const guint8 *>(GST_VIDEO_FRAME_PLANE_DATA(&a, plane)) +
                       y * GST_VIDEO_FRAME_PLANE_STRIDE(&a, plane);
      const auto *rb = static_cast<const guint8 *>(GST_VIDEO_FRAME_PLANE_DATA(&b, plane)) +
                       y * GST_VIDEO_FRAME_PLANE_STRIDE(&b, plane);
      for (int x = 0; x < w; ++x) {
        bool changed = false;
        for (int k = 0; k < n; ++k) changed |= std::abs(ra[x * ps + k] - rb[x * ps + k]) > threshold;
        if (changed) into.emplace_back(x * scale + offset, y * scale + offset);
      }
    }
  };
  if (GST_VIDEO_INFO_IS_YUV(&info)) {
    scan(0, 0, 20, out.pixels, 1, 0);
    std::vector<cv::Point2d> u, v;
    scan(1, 1, 20, u, 2, 0.5);  // NV12: U and V interleaved in plane 1
    if (GST_VIDEO_INFO_N_PLANES(&info) == 3) scan(2, 2, 20, v, 2, 0.5);
    out.chroma = u;
    for (const cv::Point2d &p : v)
      if (std::find(u.begin(), u.end(), p) == u.end()) out.chroma.push_back(p);
  } else {
    scan(0, 0, 40, out.pixels, 1, 0);
  }
  gst_video_frame_unmap(&a);
  gst_video_frame_unmap(&b);
  return out;
}

// Distance from p to the segment a-b.
double to_segment(const cv::Point2d &p, const cv::Point2d &a, const cv::Point2d &b) {
  const cv::Point2d d = b - a;
  const double t = std::clamp((p - a).dot(d) / d.dot(d), 0.0, 1.0);
  const cv::Point2d q = a + t * d;
  return std::hypot(p.x - q.x, p.y - q.y);
}

struct Drawn {
  GstUsvPoseMeta pose;
  Changes changed;
};

// `frame` converted into `format` by videoconvert, through usvpose with
// overlay=`flags`: the pose and what the overlay changed.
Drawn draw(const cv::Mat &frame, const char *format, const char *flags) {
  std::string caps;
  GstBuffer *in = convert(frame, format, caps);
  GstBuffer *before = gst_buffer_copy_deep(in);
  GstHarness *h = usvpose_harness(
      [&](GstElement *e) { gst_util_set_object_arg(G_OBJECT(e), "overlay", flags); }, caps);
  GstBuffer *out = push_pull(h, in);
  Drawn d{pose_of(out), changes(before, out, caps)};
  gst_buffer_unref(out);
  gst_buffer_unref(before);
  gst_harness_teardown(h);
  assert_state(d.pose, GST_USV_POSE_STATE_TRACKING);
  return d;
}

cv::Point2d centroid(const std::vector<cv::Point2d> &pts) {
  cv::Point2d c(0, 0);
  for (const cv::Point2d &p : pts) c += p;
  return c * (1.0 / double(pts.size()));
}

}  // namespace

// Line width t = 1 at 640x480: a crosshair of two 1 px lines with 6 px arms;
// an axis line along the fitted width.
constexpr double kArm = 6.0;

// Every point on one of the crosshair's two arms (within `near`), the arms
// spanning 2 kArm and the points centred on the pose's x, y (within
// `centred`).
void check_crosshair(const std::vector<cv::Point2d> &pts, const GstUsvPoseMeta &m, double near,
                     double centred, const char *what) {
  const cv::Point2d at(m.x, m.y), dx(kArm, 0), dy(0, kArm);
  fail_unless(pts.size() >= 10, "%s: crosshair of %zu points", what, pts.size());
  double far = 0, left = 1e9, right = -1e9, top = 1e9, bottom = -1e9;
  for (const cv::Point2d &p : pts) {
    far = std::max(far, std::min(to_segment(p, at - dx, at + dx), to_segment(p, at - dy, at + dy)));
    left = std::min(left, p.x);
    right = std::max(right, p.x);
    top = std::min(top, p.y);
    bottom = std::max(bottom, p.y);
  }
  const cv::Point2d mid = centroid(pts);
  g_print("%-12s crosshair: %3zu points, centroid (%.2f, %.2f), pose (%.2f, %.2f), x %.1f..%.1f,"
          " y %.1f..%.1f, up to %.2f px off the arms\n",
          what, pts.size(), mid.x, mid.y, at.x, at.y, left, right, top, bottom, far);
  fail_unless(far <= near, "%s: a changed pixel %.2f px from the crosshair at (%.2f, %.2f)", what,
              far, at.x, at.y);
  fail_unless(std::fabs(mid.x - at.x) <= centred && std::fabs(mid.y - at.y) <= centred,
              "%s: crosshair centred on (%.2f, %.2f), pose (%.2f, %.2f)", what, mid.x, mid.y,
              at.x, at.y);
  fail_unless(right - left >= 2 * kArm - 2 && bottom - top >= 2 * kArm - 2,
              "%s: crosshair spans only x %.1f..%.1f, y %.1f..%.1f", what, left, right, top,
              bottom);
}

// The points run along a line at theta (fitted direction within 0.02 rad)
// through the pose's x, y (centroid within `centred`, every point within
// `near` of it), from -width/2 to +width/2 (within 1.5 px).
void check_axis(const std::vector<cv::Point2d> &pts, const GstUsvPoseMeta &m, double near,
                double centred, const char *what) {
  fail_unless(pts.size() >= 20, "%s: axis of %zu points", what, pts.size());
  std::vector<cv::Point2f> fpts(pts.begin(), pts.end());
  cv::Vec4f fit;
  cv::fitLine(fpts, fit, cv::DIST_L2, 0, 0.01, 0.01);
  const double angle = std::atan2(fit[1], fit[0]);
  const cv::Point2d u(std::cos(m.theta), std::sin(m.theta)), at(m.x, m.y);
  double lo = 1e9, hi = -1e9, off = 0;
  for (const cv::Point2d &p : pts) {
    const cv::Point2d q = p - at;
    lo = std::min(lo, q.dot(u));
    hi = std::max(hi, q.dot(u));
    off = std::max(off, std::fabs(q.cross(u)));
  }
  const cv::Point2d mid = centroid(pts);
  g_print("%-12s axis: %3zu points, centroid (%.2f, %.2f), pose (%.2f, %.2f), angle %.4f, theta"
          " %.4f, along %.1f..%.1f (width %.1f), up to %.2f px across\n",
          what, pts.size(), mid.x, mid.y, at.x, at.y, angle, m.theta, lo, hi, m.width, off);
  fail_unless(axis_error(angle, m.theta) <= 0.02, "%s: axis drawn at %.4f, theta %.4f", what,
              angle, m.theta);
  fail_unless(std::fabs(mid.x - at.x) <= centred && std::fabs(mid.y - at.y) <= centred,
              "%s: axis centred on (%.2f, %.2f), pose (%.2f, %.2f)", what, mid.x, mid.y, at.x,
              at.y);
  fail_unless(off <= near, "%s: a changed pixel %.2f px off the axis", what, off);
  fail_unless(std::fabs(lo + m.width / 2) <= 1.5 && std::fabs(hi - m.width / 2) <= 1.5,
              "%s: axis drawn from %.1f to %.1f along theta, width %.1f", what, lo, hi, m.width);
}

GST_START_TEST(test_overlay_at_the_pose_every_format) {
  const synth::Ellipse e = ellipse(300.37, 220.61, 40, 16, 0.4);
  const cv::Mat frame = synth::scene(cv::Size(kWidth, kHeight), e, 5);
  for (const char *format : kFormats) {
    // Full-resolution pixels (RGB, or YUV's luma): the 1 px lines are on
    // the pixels nearest the drawn line, so within 0.75 px of it and
    // centred within half a pixel.
    const Drawn c = draw(frame, format, "crosshair");
    check_crosshair(c.changed.pixels, c.pose, 0.75, 0.5, format);
    const Drawn a = draw(frame, format, "axis");
    check_axis(a.changed.pixels, a.pose, 0.75, 0.5, format);
    if (c.changed.chroma.empty()) continue;
    // YUV's chroma, drawn at half resolution: samples 2 px apart, so
    // within 1.5 px of the line, and still centred within half a pixel
    // (drawn at the luma position's chroma coordinates; a chroma plane
    // drawn at x / 2 instead of (x + 0.5) / 2 - 0.5 put the axis's colour
    // 1 px right and down of its luma).
    const std::string chroma = std::string(format) + " chroma";
    check_crosshair(c.changed.chroma, c.pose, 1.5, 0.5, chroma.c_str());
    check_axis(a.changed.chroma, a.pose, 1.5, 0.5, chroma.c_str());
  }
}
GST_END_TEST;

GST_START_TEST(test_composition_when_downstream_blends) {
  const cv::Mat frame = synth::scene(cv::Size(kWidth, kHeight), kBoat, 5);

  GstBuffer *drawn = run(frame, false);
  fail_if(gst_buffer_get_video_overlay_composition_meta(drawn) != nullptr,
          "a composition meta although downstream does not blend them");
  const cv::Mat direct = bgr_mat(drawn, kWidth, kHeight);
  gst_buffer_unref(drawn);

  GstBuffer *out = run(frame, true);
  assert_state(pose_of(out), GST_USV_POSE_STATE_TRACKING);
  // The pixels are untouched ...
  fail_unless_equals_int(differing(bgr_mat(out, kWidth, kHeight), frame), 0);
  // ... and the overlay travels as a meta: the label and the pose.
  GstVideoOverlayCompositionMeta *meta = gst_buffer_get_video_overlay_composition_meta(out);
  fail_unless(meta != nullptr);
  fail_unless_equals_int(gst_video_overlay_composition_n_rectangles(meta->overlay), 2);

  // Blended, it gives the picture the element draws itself.
  GstBuffer *blended = gst_buffer_copy_deep(out);
  GstVideoInfo info;
  gst_video_info_set_format(&info, GST_VIDEO_FORMAT_BGR, kWidth, kHeight);
  GstVideoFrame vf;
  fail_unless(gst_video_frame_map(&vf, &info, blended, GST_MAP_READWRITE));
  fail_unless(gst_video_overlay_composition_blend(meta->overlay, &vf));
  gst_video_frame_unmap(&vf);
  const cv::Mat composed = bgr_mat(blended, kWidth, kHeight);
  const size_t drawn_bytes = differing(direct, frame);
  const size_t mismatch = differing(composed, direct);
  g_print("drawn: %zu bytes changed; blended composition differs from it in %zu bytes\n",
          drawn_bytes, mismatch);
  fail_unless(drawn_bytes >= 100);
  fail_unless(mismatch * 50 <= drawn_bytes, "blended composition differs in %zu of %zu bytes",
              mismatch, drawn_bytes);
  gst_buffer_unref(blended);
  gst_buffer_unref(out);
}
GST_END_TEST;

GST_START_TEST(test_overlay_scales_with_frame) {
  // The same scene at 640x360 and at 3840x2160 (6x): the label grows with it.
  int heights[2];
  const int widths[2] = {640, 3840};
  for (int i = 0; i < 2; ++i) {
    const double k = widths[i] / 640.0;
    const cv::Size size(widths[i], widths[i] * 9 / 16);
    const cv::Mat frame =
        synth::scene(size, ellipse(400 * k, 250 * k, 40 * k, 16 * k, 0.4), 5);
    GstBuffer *out = run(frame, false);
    assert_state(pose_of(out), GST_USV_POSE_STATE_TRACKING);
    heights[i] = label_height(bgr_mat(out, size.width, size.height), frame);
    gst_buffer_unref(out);
  }
  g_print("label height: %d px at 640x360, %d px at 3840x2160\n", heights[0], heights[1]);
  fail_unless(heights[0] >= 10, "label only %d px tall at 640x360", heights[0]);
  fail_unless(heights[1] >= 4 * heights[0] && heights[1] <= 8 * heights[0],
              "label %d px at 4K vs %d px at 640p: not scaled with the frame", heights[1],
              heights[0]);
}
GST_END_TEST;

// overlay=target with target=<tx, ty>: a line from the boat's centre to the
// target and a circle of radius 5 t (t = 1 at 640x480) around it, read from
// the planes in every format; nothing of it without the flag or the target.
GST_START_TEST(test_target_line_and_circle_every_format) {
  const synth::Ellipse e = ellipse(300.37, 220.61, 40, 16, 0.4);
  const cv::Mat frame = synth::scene(cv::Size(kWidth, kHeight), e, 5);
  const cv::Point2d target(500.0, 90.0);
  constexpr double kRadius = 5.0;
  for (const char *format : kFormats) {
    std::string caps;
    GstBuffer *in = convert(frame, format, caps);
    GstBuffer *before = gst_buffer_copy_deep(in);
    GstHarness *h = usvpose_harness(
        [&](GstElement *el) {
          gst_util_set_object_arg(G_OBJECT(el), "overlay", "target");
          gst_util_set_object_arg(G_OBJECT(el), "target", "<500, 90>");
        },
        caps);
    GstBuffer *out = push_pull(h, in);
    const GstUsvPoseMeta m = pose_of(out);
    assert_state(m, GST_USV_POSE_STATE_TRACKING);
    const Changes c = changes(before, out, caps);
    gst_buffer_unref(out);
    gst_buffer_unref(before);
    gst_harness_teardown(h);

    const cv::Point2d at(m.x, m.y);
    size_t on_line = 0, on_circle = 0, near_boat = 0;
    double far = 0;
    for (const cv::Point2d &p : c.pixels) {
      const double dl = to_segment(p, at, target);
      const double dc = std::fabs(std::hypot(p.x - target.x, p.y - target.y) - kRadius);
      // The circle's 1 px outline is rasterized within a pixel of the true
      // circle; the line's within 0.75 px, as the axis's.
      far = std::max(far, std::min(dl / 0.75, dc));
      on_circle += dc <= 1.0;
      on_line += dl <= 0.75 && std::hypot(p.x - target.x, p.y - target.y) > kRadius + 1;
      near_boat += std::hypot(p.x - at.x, p.y - at.y) <= 10;
    }
    const double length = std::hypot(target.x - at.x, target.y - at.y);
    g_print("%-5s target: %zu points, %zu on the line (length %.1f), %zu on the circle, %zu near"
            " the boat, off by up to %.2f\n",
            format, c.pixels.size(), on_line, length, on_circle, near_boat, far);
    fail_unless(far <= 1.0, "%s: a changed pixel off the line (by over 0.75 px) and the circle "
                "(by %.2f px)", format, far);
    // An 8-connected 1 px line has a pixel per step of its longer extent.
    const double steps = std::max(std::fabs(target.x - at.x), std::fabs(target.y - at.y));
    fail_unless(double(on_line) >= 0.9 * steps - 2 * kRadius,
                "%s: the line has %zu points over %.1f px", format, on_line, length);
    fail_unless(double(on_circle) >= 4 * kRadius, "%s: the circle has %zu points", format,
                on_circle);
    fail_unless(near_boat >= 5, "%s: the line does not start at the boat", format);
  }

  // Without the flag, or without a target: none of it.
  for (const char *setup : {"no flag", "no target"}) {
    std::string caps;
    GstBuffer *in = convert(frame, "I420", caps);
    GstBuffer *before = gst_buffer_copy_deep(in);
    const bool flag = std::string(setup) == "no target";
    GstHarness *h = usvpose_harness(
        [&](GstElement *el) {
          gst_util_set_object_arg(G_OBJECT(el), "overlay", flag ? "target" : "label");
          if (!flag) gst_util_set_object_arg(G_OBJECT(el), "target", "<500, 90>");
        },
        caps);
    GstBuffer *out = push_pull(h, in);
    const Changes c = changes(before, out, caps);
    gst_buffer_unref(out);
    gst_buffer_unref(before);
    gst_harness_teardown(h);
    size_t drawn = 0;
    for (const cv::Point2d &p : c.pixels)
      drawn += to_segment(p, cv::Point2d(e.cx, e.cy), target) <= 2 ||
               std::hypot(p.x - target.x, p.y - target.y) <= kRadius + 2;
    fail_unless_equals_int(drawn, 0);
  }
}
GST_END_TEST;

// The bow arrow, once the element knows the heading (a boat moving to the
// lower right for 30 frames): drawn from the centroid toward the bow, the
// way the boat goes, and not the other way.
GST_START_TEST(test_heading_arrow_toward_the_bow) {
  for (const char *format : {"I420", "BGR"}) {
    GstHarness *h = nullptr;
    GstBuffer *before = nullptr, *out = nullptr;
    std::string caps;
    for (int i = 0; i < 30; ++i) {
      const synth::Ellipse e = ellipse(150.37 + 4.0 * i, 120.61 + 2.0 * i, 30, 12, std::atan2(2.0, 4.0));
      GstBuffer *in = convert(synth::scene(cv::Size(kWidth, kHeight), e, 7 + i), format, caps);
      GST_BUFFER_PTS(in) = GstClockTime(i) * GST_SECOND / 30;
      // Each came out of a fresh videoconvert, first of its stream: not a
      // discontinuity of this one.
      GST_BUFFER_FLAG_UNSET(in, GST_BUFFER_FLAG_DISCONT);
      if (!h)
        h = usvpose_harness(
            [](GstElement *el) {
              gst_util_set_object_arg(G_OBJECT(el), "algorithm", "hybrid");  // only hybrid has a heading
              gst_util_set_object_arg(G_OBJECT(el), "overlay", "heading");
            },
            caps);
      if (out) gst_buffer_unref(out);
      if (before) gst_buffer_unref(before);
      before = gst_buffer_copy_deep(in);
      out = push_pull(h, in);
    }
    const GstUsvPoseMeta m = pose_of(out);
    assert_state(m, GST_USV_POSE_STATE_TRACKING);
    fail_unless(m.has_heading, "%s: no heading after 30 frames of a moving boat", format);
    const double want = std::atan2(2.0, 4.0);
    fail_unless(std::fabs(std::remainder(m.heading - want, 2 * M_PI)) < 0.2, "%s: heading %.3f, the boat goes %.3f",
                format, m.heading, want);
    const Changes c = changes(before, out, caps);
    gst_buffer_unref(out);
    gst_buffer_unref(before);
    gst_harness_teardown(h);
    const cv::Point2d at(m.x, m.y), dir(std::cos(m.heading), std::sin(m.heading));
    size_t ahead = 0, behind = 0;
    for (const cv::Point2d &p : c.pixels) {
      const double along = (p - at).dot(dir);
      ahead += along > 3;
      behind += along < -3;
    }
    g_print("%-5s heading %.3f: %zu changed pixels ahead of the centroid, %zu behind\n", format,
            m.heading, ahead, behind);
    fail_unless(ahead >= 20, "%s: the arrow has %zu pixels ahead of the boat", format, ahead);
    fail_unless_equals_int(behind, 0);
  }
}
GST_END_TEST;

// The default flags include the target.
GST_START_TEST(test_target_in_default_overlay) {
  GstElement *e = new_usvpose();
  guint flags = 0;
  g_object_get(e, "overlay", &flags, nullptr);
  gchar *s = g_strdup_printf("%u", flags);
  GValue v = G_VALUE_INIT;
  g_value_init(&v, G_TYPE_UINT);
  GParamSpec *spec = g_object_class_find_property(G_OBJECT_GET_CLASS(e), "overlay");
  GFlagsClass *fc = G_FLAGS_CLASS(g_type_class_ref(spec->value_type));
  const GFlagsValue *t = g_flags_get_value_by_nick(fc, "target");
  fail_unless(t != nullptr && (flags & t->value), "overlay default %s lacks target", s);
  g_type_class_unref(fc);
  g_value_unset(&v);
  g_free(s);
  gst_object_unref(e);
}
GST_END_TEST;

static Suite *usvpose_overlay_suite(void) {
  Suite *s = suite_create("usvpose-overlay");
  TCase *tc = tcase_create("overlay");
  suite_add_tcase(s, tc);
  tcase_add_test(tc, test_overlay_at_the_pose_every_format);
  tcase_add_test(tc, test_composition_when_downstream_blends);
  tcase_add_test(tc, test_overlay_scales_with_frame);
  tcase_add_test(tc, test_target_line_and_circle_every_format);
  tcase_add_test(tc, test_target_in_default_overlay);
  tcase_add_test(tc, test_heading_arrow_toward_the_bow);
  return s;
}

GST_CHECK_MAIN(usvpose_overlay);
