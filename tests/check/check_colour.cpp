// The YUV conversions against GStreamer's own videoconvert: BT.601 and
// BT.709, limited and full range, I420 and NV12, luma and chroma.
//
// Flat 8x8 blocks of known RGB colours are converted by videoconvert into
// YUV with the colorimetry under test. Then, on the element's code (the
// sources of src/frame.cpp and gst/videoframe.cpp, linked in):
// - frame_view() reads the matrix and range from the caps' colorimetry;
// - rgb_to_yuv() (the overlay's colours in YUV frames) gives videoconvert's
//   Y, U and V code values;
// - to_bgr() (what the algorithms see of a YUV frame) of videoconvert's YUV
//   gives back the colours the card was made of.
// Only block interiors are compared, so chroma siting plays no part.
// (videoconvert's own way back to RGB is not the reference: its 8-bit path
// turns BT.601 limited (144, 54, 34), its own code values for green, into
// G 249 where the matrix gives 254.)
#include <algorithm>

#include "videoframe.h"

#include "check_common.h"

using namespace check;

namespace {

constexpr int kBlock = 8, kCols = 4, kRows = 4;

// RGB: the 100% and 75% bars' primaries and secondaries, greys, the boat's
// red and the water's blue of the synthetic scenes, and a few others.
const cv::Vec3b kColours[kCols * kRows] = {
    {255, 255, 255}, {0, 0, 0},       {255, 0, 0},    {0, 255, 0},
    {0, 0, 255},     {255, 255, 0},   {0, 255, 255},  {255, 0, 255},
    {191, 191, 191}, {191, 0, 0},     {0, 191, 0},    {0, 0, 191},
    {210, 30, 30},   {35, 95, 150},   {128, 128, 128}, {250, 3, 128}};

// videoconvert's integer matrices are off the exact ones by up to 1.7 code
// values (measured: BT.709 limited cyan, U 152 where the matrix gives
// 153.66 and SMPTE RP 219 publishes 154; BT.709 full red, Y 53 for 54.2),
// so its output is met to within 2; back in RGB that error grows by the
// matrix's gains (up to 2.1 per code value, U -> B): measured 4. A wrong
// matrix or range is off by tens.
constexpr double kYuvTol = 2.0;
constexpr double kRgbTol = 4.5;

struct Colorimetry {
  const char *caps;  // as in caps: a name, or range:matrix:transfer:primaries
  const char *name;
  double kr, kb;
  bool full_range;
};
const Colorimetry kColorimetries[] = {
    {"bt601", "BT.601 limited", 0.299, 0.114, false},
    {"bt709", "BT.709 limited", 0.2126, 0.0722, false},
    {"1:4:0:0", "BT.601 full", 0.299, 0.114, true},   // 1 = 0..255, 4 = BT.601
    {"1:3:0:0", "BT.709 full", 0.2126, 0.0722, true},  // 3 = BT.709
};

std::string raw_caps(const char *format, int w, int h, const char *colorimetry = nullptr) {
  std::string s = caps_string(format, w, h);
  if (colorimetry) s += std::string(",colorimetry=") + colorimetry;
  return s;
}

// `in` (caps `from`) through a real videoconvert into caps `to`.
GstBuffer *videoconvert(GstBuffer *in, const std::string &from, const std::string &to) {
  GstHarness *c = gst_harness_new("videoconvert");
  gst_harness_set_caps_str(c, from.c_str(), to.c_str());
  GstBuffer *out = push_pull(c, in);
  gst_harness_teardown(c);
  return out;
}

GstVideoInfo info_of(const std::string &caps) {
  GstCaps *c = gst_caps_from_string(caps.c_str());
  fail_unless(c != nullptr);
  GstVideoInfo info;
  fail_unless(gst_video_info_from_caps(&info, c), "no video info from %s", caps.c_str());
  gst_caps_unref(c);
  return info;
}

cv::Mat test_card() {
  cv::Mat rgb(kRows * kBlock, kCols * kBlock, CV_8UC3);
  for (int i = 0; i < kCols * kRows; ++i)
    rgb(cv::Rect((i % kCols) * kBlock, (i / kCols) * kBlock, kBlock, kBlock))
        .setTo(cv::Scalar(kColours[i][0], kColours[i][1], kColours[i][2]));
  return rgb;
}

// Y, U, V at luma pixel (x, y) of a mapped I420 or NV12 frame.
cv::Vec3d yuv_at(GstVideoFrame *f, int x, int y) {
  const auto *yp = static_cast<const guint8 *>(GST_VIDEO_FRAME_PLANE_DATA(f, 0));
  const double luma = yp[y * GST_VIDEO_FRAME_PLANE_STRIDE(f, 0) + x];
  const int cx = x / 2, cy = y / 2;
  if (GST_VIDEO_FRAME_FORMAT(f) == GST_VIDEO_FORMAT_NV12) {
    const auto *uv = static_cast<const guint8 *>(GST_VIDEO_FRAME_PLANE_DATA(f, 1)) +
                     cy * GST_VIDEO_FRAME_PLANE_STRIDE(f, 1) + 2 * cx;
    return {luma, double(uv[0]), double(uv[1])};
  }
  const auto *u = static_cast<const guint8 *>(GST_VIDEO_FRAME_PLANE_DATA(f, 1));
  const auto *v = static_cast<const guint8 *>(GST_VIDEO_FRAME_PLANE_DATA(f, 2));
  return {luma, double(u[cy * GST_VIDEO_FRAME_PLANE_STRIDE(f, 1) + cx]),
          double(v[cy * GST_VIDEO_FRAME_PLANE_STRIDE(f, 2) + cx])};
}

}  // namespace

GST_START_TEST(test_matrices_against_videoconvert) {
  const cv::Mat card = test_card();
  const int w = card.cols, h = card.rows;
  double worst_yuv = 0, worst_rgb = 0;
  for (const Colorimetry &cm : kColorimetries) {
    for (const char *format : {"I420", "NV12"}) {
      const std::string yuv_caps = raw_caps(format, w, h, cm.caps);
      GstBuffer *yuv = videoconvert(packed_buffer(card, GST_VIDEO_FORMAT_RGB), raw_caps("RGB", w, h), yuv_caps);

      GstVideoInfo info = info_of(yuv_caps);
      GstVideoFrame f;
      fail_unless(gst_video_frame_map(&f, &info, yuv, GST_MAP_READ));
      const usvpose::FrameView view = usvpose::frame_view(&f);
      fail_unless(std::fabs(view.matrix.kr - cm.kr) < 1e-6 &&
                      std::fabs(view.matrix.kb - cm.kb) < 1e-6,
                  "%s: Kr %g, Kb %g from colorimetry=%s", cm.name, view.matrix.kr,
                  view.matrix.kb, cm.caps);
      fail_unless_equals_int(view.matrix.full_range, cm.full_range);
      cv::Mat scratch;
      const cv::Mat ours = usvpose::to_bgr(view, scratch);
      fail_unless(ours.size() == card.size() && ours.type() == CV_8UC3);

      for (int i = 0; i < kCols * kRows; ++i) {
        const cv::Vec3b rgb = kColours[i];
        const int x0 = (i % kCols) * kBlock, y0 = (i / kCols) * kBlock;
        // rgb_to_yuv against videoconvert's code values at the block's centre.
        const cv::Vec3d want = yuv_at(&f, x0 + kBlock / 2, y0 + kBlock / 2);
        const cv::Vec3d got = usvpose::rgb_to_yuv(cv::Vec3d(rgb[0], rgb[1], rgb[2]), view.matrix);
        for (int c = 0; c < 3; ++c) {
          const double d = std::fabs(std::clamp(got[c], 0.0, 255.0) - want[c]);
          worst_yuv = std::max(worst_yuv, d);
          fail_unless(d <= kYuvTol, "%s %s, RGB (%d, %d, %d): %c %.2f, videoconvert %.0f",
                      cm.name, format, rgb[0], rgb[1], rgb[2], "YUV"[c], got[c], want[c]);
        }
        // to_bgr gives the card's colour back, over the block's interior.
        for (int y = y0 + 2; y < y0 + kBlock - 2; ++y)
          for (int x = x0 + 2; x < x0 + kBlock - 2; ++x) {
            const cv::Vec3b o = ours.at<cv::Vec3b>(y, x);
            for (int c = 0; c < 3; ++c) {
              const double d = std::fabs(double(o[2 - c]) - double(rgb[c]));
              worst_rgb = std::max(worst_rgb, d);
              fail_unless(d <= kRgbTol,
                          "%s %s at (%d, %d), RGB (%d, %d, %d): to_bgr of videoconvert's "
                          "(%.0f, %.0f, %.0f) gives %c %d",
                          cm.name, format, x, y, rgb[0], rgb[1], rgb[2], want[0], want[1],
                          want[2], "RGB"[c], o[2 - c]);
            }
          }
      }
      gst_video_frame_unmap(&f);
      gst_buffer_unref(yuv);
    }
  }
  g_print("YUV code values within %.2f of videoconvert's; RGB back within %.0f\n", worst_yuv,
          worst_rgb);
}
GST_END_TEST;

static Suite *usvpose_colour_suite(void) {
  Suite *s = suite_create("usvpose-colour");
  TCase *tc = tcase_create("colour");
  suite_add_tcase(s, tc);
  tcase_add_test(tc, test_matrices_against_videoconvert);
  return s;
}

GST_CHECK_MAIN(usvpose_colour);
