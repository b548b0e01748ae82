// usvpose-sample: renders the built-in sample clip (a red rescue boat moving
// on a curved path across textured water, turning as it goes) and encodes it
// to H.264 in MP4 through GStreamer:
//
//   appsrc ! videoconvert ! x264enc ! video/x-h264,profile=main ! h264parse
//          ! mp4mux ! filesink
//
// (the encoding is usvpose::synth::Mp4Writer, tests/synth/mp4writer.h)
//
// Optionally writes the ground truth (the boat's centre, the hull's axis
// angle and the hull's centre per frame) as CSV, and prints a selection inside the hull in frame 0 for the
// histogramming algorithm. Everything is deterministic from --seed.

#include <gst/gst.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <string>

#include <opencv2/imgproc.hpp>

#include "mp4writer.h"
#include "synth.h"

namespace {

constexpr int kFps = 30;

struct Options {
  std::string out;
  std::string truth;
  int frames = 150;
  int width = 1280;
  int height = 720;
  uint32_t seed = 1;
  bool print_roi = false;
};

const char *const kUsage =
    "Usage: usvpose-sample --out FILE.mp4 [options]\n"
    "\n"
    "Renders the sample clip (a red boat on water, %d fps) and encodes it to\n"
    "H.264 in MP4.\n"
    "\n"
    "Options:\n"
    "  --out FILE       output MP4 file (required unless only --print-roi)\n"
    "  --frames N       number of frames (default 150)\n"
    "  --width W        frame width, even, >= 64 (default 1280)\n"
    "  --height H       frame height, even, >= 64 (default 720)\n"
    "  --seed S         seed of the water texture and the path (default 1)\n"
    "  --truth FILE     write the ground truth as CSV: frame,x,y,theta,hull_x,\n"
    "                   hull_y (x, y: the centroid of the boat, hull and\n"
    "                   motor, in pixels, x right, y down; theta: the hull's\n"
    "                   axis angle in radians from +x toward +y, in\n"
    "                   (-pi/2, pi/2]; hull_x, hull_y: the red hull's centre)\n"
    "  --print-roi      print x,y,w,h of a box well inside the red hull in\n"
    "                   frame 0 to stdout (for usvpose roi=\"<x,y,w,h>\")\n"
    "  -h, --help       show this help\n";

void usage(FILE *to) { std::fprintf(to, kUsage, kFps); }

[[noreturn]] void die_usage(const std::string &msg) {
  std::fprintf(stderr, "usvpose-sample: %s\n\n", msg.c_str());
  usage(stderr);
  std::exit(2);
}

long parse_int(const std::string &name, const std::string &v, long lo, long hi) {
  errno = 0;
  char *end = nullptr;
  const long n = std::strtol(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0' || errno != 0 || n < lo || n > hi)
    die_usage(name + ": expected an integer in [" + std::to_string(lo) + ", " +
              std::to_string(hi) + "], got '" + v + "'");
  return n;
}

Options parse_args(int argc, char **argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    std::string arg = argv[i], value;
    bool has_value = false;
    if (arg == "-h" || arg == "--help") {
      usage(stdout);
      std::exit(0);
    }
    if (arg == "--print-roi") {
      o.print_roi = true;
      continue;
    }
    const size_t eq = arg.find('=');
    if (arg.rfind("--", 0) == 0 && eq != std::string::npos) {
      value = arg.substr(eq + 1);
      arg = arg.substr(0, eq);
      has_value = true;
    }
    const bool known = arg == "--out" || arg == "--truth" || arg == "--frames" ||
                       arg == "--width" || arg == "--height" || arg == "--seed";
    if (!known) die_usage("unknown option '" + arg + "'");
    if (!has_value) {
      if (i + 1 >= argc) die_usage(arg + " needs a value");
      value = argv[++i];
    }
    if (arg == "--out") {
      o.out = value;
    } else if (arg == "--truth") {
      o.truth = value;
    } else if (arg == "--frames") {
      o.frames = int(parse_int(arg, value, 1, 1000000));
    } else if (arg == "--width") {
      o.width = int(parse_int(arg, value, 64, 8192));
    } else if (arg == "--height") {
      o.height = int(parse_int(arg, value, 64, 8192));
    } else if (arg == "--seed") {
      o.seed = uint32_t(parse_int(arg, value, 0, 4294967295L));
    }
  }
  if (o.width % 2 || o.height % 2) die_usage("--width and --height must be even (H.264 4:2:0)");
  if (o.out.empty() && !o.print_roi) die_usage("--out is required");
  if (o.out.empty() && !o.truth.empty()) die_usage("--truth needs --out");
  return o;
}

// ---------------------------------------------------------------------------
// The scene.

// Angle folded into (-pi/2, pi/2]: an axis, not a heading.
double fold_axis(double a) {
  while (a > M_PI / 2) a -= M_PI;
  while (a <= -M_PI / 2) a += M_PI;
  return a;
}

struct BoatPose {
  double x, y;     // hull centre
  double heading;  // direction of travel, radians (bow points this way)
};

// The boat's path: left to right across the frame on a smooth dip (a trough
// of a cosine), so it starts level, turns down, levels out, turns up and
// levels out again. The seed varies the depth and height of the dip a little.
class Path {
 public:
  Path(const cv::Size &size, int frames, uint32_t seed) : size_(size), frames_(frames) {
    cv::RNG rng(seed ^ 0x9e3779b9u);
    depth_ = rng.uniform(0.16, 0.22);
    top_ = rng.uniform(0.28, 0.34);
  }

  BoatPose at(int frame) const {
    const double t = frames_ > 1 ? double(frame) / (frames_ - 1) : 0.0;
    const double w = size_.width, h = size_.height;
    const double x = w * (0.15 + 0.70 * t);
    const double y = h * (top_ + depth_ * (1.0 - std::cos(2 * M_PI * t)));
    const double dx = w * 0.70;
    const double dy = h * depth_ * 2 * M_PI * std::sin(2 * M_PI * t);
    return {x, y, std::atan2(dy, dx)};
  }

 private:
  cv::Size size_;
  int frames_;
  double depth_ = 0.2, top_ = 0.3;
};

struct Hull {
  double a, b;  // semi-axes of the red hull
};

Hull hull_for(const cv::Size &size) {
  const double k = std::min(size.width / 1280.0, size.height / 720.0);
  return {40.0 * k, 14.0 * k};
}

// Paints a convex quadrilateral given in hull coordinates (u along the bow,
// v to starboard) with anti-aliased edges at 1/16 px precision.
void paint_quad(cv::Mat &bgr, const BoatPose &p, const double (&uv)[4][2],
                const cv::Scalar &colour) {
  const double c = std::cos(p.heading), s = std::sin(p.heading);
  constexpr int shift = 4;
  cv::Point pts[4];
  for (int i = 0; i < 4; ++i) {
    const double x = p.x + uv[i][0] * c - uv[i][1] * s;
    const double y = p.y + uv[i][0] * s + uv[i][1] * c;
    pts[i] = cv::Point(int(std::lround(x * (1 << shift))), int(std::lround(y * (1 << shift))));
  }
  cv::fillConvexPoly(bgr, pts, 4, colour, cv::LINE_AA, shift);
}

// The boat: a dark outboard motor block at the stern (painted first, so the
// hull covers its front end), the red hull, and a small white console at the
// middle of the hull (symmetric about the hull centre, so the centre of the
// red area is the hull centre). The truth's centre is the whole boat's, as
// the benchmark's scenes give it: the centroid of what the boat covers,
// motor included, about 2 px sternward of the hull centre at 1280x720.
void paint_boat(cv::Mat &bgr, const BoatPose &p, const Hull &h, bool white = false) {
  const double k = h.a / 40.0;
  const double motor[4][2] = {{-h.a - 9 * k, -5 * k},
                              {-h.a + 4 * k, -5 * k},
                              {-h.a + 4 * k, 5 * k},
                              {-h.a - 9 * k, 5 * k}};
  const cv::Scalar all(255, 255, 255);
  paint_quad(bgr, p, motor, white ? all : cv::Scalar(38, 36, 40));
  usvpose::synth::Ellipse hull;
  hull.cx = p.x;
  hull.cy = p.y;
  hull.a = h.a;
  hull.b = h.b;
  hull.angle = p.heading;
  usvpose::synth::paint_ellipse(bgr, hull, white ? all : cv::Scalar(35, 35, 200));
  if (white) return;
  usvpose::synth::Ellipse console = hull;
  console.a = 6.0 * k;
  console.b = 4.0 * k;
  usvpose::synth::paint_ellipse(bgr, console, cv::Scalar(235, 240, 240));
}

// The centroid of what the boat covers (its coverage, anti-aliased edges
// weighted), painted into `cover` (scratch, frame-sized).
cv::Point2d boat_centre(const BoatPose &p, const Hull &h, const cv::Size &size, cv::Mat &cover) {
  cover.create(size, CV_8UC3);
  cover.setTo(cv::Scalar::all(0));
  paint_boat(cover, p, h, true);
  cv::Mat weight;
  cv::extractChannel(cover, weight, 0);
  const cv::Moments m = cv::moments(weight);
  if (m.m00 <= 0) return {p.x, p.y};
  return {m.m10 / m.m00, m.m01 / m.m00};
}

// Water larger than the frame; each frame is a window into it that sways
// slowly (sub-pixel, bilinear), so the texture moves under the boat.
class Water {
 public:
  Water(const cv::Size &size, uint32_t seed)
      : size_(size), canvas_(usvpose::synth::water(size + cv::Size(2 * kMargin, 2 * kMargin), seed)) {}

  void frame(int i, cv::Mat &out) const {
    const double t = double(i) / kFps;
    const double ox = 9.0 * std::sin(2 * M_PI * t / 7.0) + 3.0 * std::sin(2 * M_PI * t / 2.3);
    const double oy = 7.0 * std::sin(2 * M_PI * t / 5.0 + 1.0);
    const cv::Point2f centre(float(kMargin + (size_.width - 1) / 2.0 + ox),
                             float(kMargin + (size_.height - 1) / 2.0 + oy));
    cv::getRectSubPix(canvas_, size_, centre, out);
  }

 private:
  static constexpr int kMargin = 16;
  cv::Size size_;
  cv::Mat canvas_;
};

// A box well inside the hull: the largest axis-aligned rectangle centred on
// the hull that fits in the ellipse, shrunk to 60% of its sides, rounded
// inward to whole pixels and clipped to the frame.
cv::Rect inner_box(const BoatPose &p, const Hull &h, const cv::Size &frame) {
  // Ellipse as A x^2 + 2 B x y + C y^2 <= 1 around the centre. Both corners
  // (p, q) and (p, -q) must be inside: A p^2 + 2 |B| p q + C q^2 <= 1.
  const double c = std::cos(p.heading), s = std::sin(p.heading);
  const double ia = 1.0 / (h.a * h.a), ib = 1.0 / (h.b * h.b);
  const double A = c * c * ia + s * s * ib, C = s * s * ia + c * c * ib;
  const double B = std::abs(c * s * (ia - ib));
  double best_p = 0, best_q = 0;
  const double pmax = 1.0 / std::sqrt(A);
  for (int i = 1; i < 1000; ++i) {
    const double px = pmax * i / 1000.0;
    const double disc = B * B * px * px - C * (A * px * px - 1.0);
    if (disc < 0) continue;
    const double q = (-B * px + std::sqrt(disc)) / C;
    if (q > 0 && px * q > best_p * best_q) {
      best_p = px;
      best_q = q;
    }
  }
  const double k = 0.6;
  const int x0 = int(std::ceil(p.x - k * best_p)), x1 = int(std::floor(p.x + k * best_p));
  const int y0 = int(std::ceil(p.y - k * best_q)), y1 = int(std::floor(p.y + k * best_q));
  cv::Rect r(x0, y0, std::max(1, x1 - x0 + 1), std::max(1, y1 - y0 + 1));
  return r & cv::Rect(cv::Point(0, 0), frame);
}

}  // namespace

int main(int argc, char **argv) {
  const Options o = parse_args(argc, argv);
  const cv::Size size(o.width, o.height);
  const Path path(size, o.frames, o.seed);
  const Hull hull = hull_for(size);

  if (o.print_roi) {
    const cv::Rect r = inner_box(path.at(0), hull, size);
    std::printf("%d,%d,%d,%d\n", r.x, r.y, r.width, r.height);
    std::fflush(stdout);
  }
  if (o.out.empty()) return 0;

  FILE *truth = nullptr;
  if (!o.truth.empty()) {
    truth = std::fopen(o.truth.c_str(), "w");
    if (!truth) {
      std::fprintf(stderr, "usvpose-sample: cannot write %s: %s\n", o.truth.c_str(),
                   std::strerror(errno));
      return 1;
    }
    std::fprintf(truth, "frame,x,y,theta,hull_x,hull_y\n");
  }

  gst_init(&argc, &argv);
  int rc = 0;
  {
    usvpose::synth::Mp4Writer enc("usvpose-sample");
    usvpose::synth::Mp4Options mp4;
    mp4.fps = kFps;
    if (!enc.open(o.out, size, mp4)) {
      rc = 1;
    } else {
      const Water water(size, o.seed);
      cv::Mat frame, cover;
      for (int i = 0; i < o.frames && rc == 0; ++i) {
        const BoatPose p = path.at(i);
        water.frame(i, frame);
        paint_boat(frame, p, hull);
        if (truth) {
          double theta = fold_axis(p.heading);
          if (std::abs(theta) < 5e-7) theta = 0.0;  // print 0, not -0
          const cv::Point2d c = boat_centre(p, hull, size, cover);
          std::fprintf(truth, "%d,%.4f,%.4f,%.6f,%.4f,%.4f\n", i, c.x, c.y, theta, p.x, p.y);
        }
        if (!enc.push(frame, i)) rc = 1;
      }
      if (rc == 0 && !enc.finish()) rc = 1;
    }
  }
  if (truth && std::fclose(truth) != 0) {
    std::fprintf(stderr, "usvpose-sample: writing %s failed\n", o.truth.c_str());
    rc = 1;
  }
  if (rc == 0)
    std::fprintf(stderr, "usvpose-sample: wrote %d frames (%dx%d, %d fps) to %s\n", o.frames,
                 o.width, o.height, kFps, o.out.c_str());
  else
    std::fprintf(stderr, "usvpose-sample: failed to write %s\n", o.out.c_str());
  gst_deinit();
  return rc;
}
