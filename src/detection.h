// Candidates in a frame (the hybrid algorithm's detection stage): pixels of
// the hull colour under the scene's own illumination, grouped into blobs,
// each described by what tells a boat from water, buoys and shore.
#pragma once

#include <algorithm>
#include <array>
#include <memory>
#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "frame.h"
#include "settings.h"
#include "surround.h"

namespace usvpose {

// How the scene is lit, measured on the frame itself: the grey-world gains
// that take the average of the scene to grey (colour cast, brown water, a
// low sun), and the chroma and value below which a pixel's hue is noise.
constexpr uchar kStrong = 255, kWeak = 128;

struct ColourGate {
  cv::Scalar gains{1.0, 1.0, 1.0};  // B, G, R
  double chroma_min = 0.0;          // max(R,G,B) - min(R,G,B) after the gains
  double value_min = 0.0;           // max(R,G,B) after the gains
  double dark_max = 0.0;            // below this value a pixel is dark (a motor, a shadow)
};

// Of 8-bit samples counted in `hist` (256 bins holding `n` samples in all):
// the first value at which a `1/parts` share of them is gathered (the
// median for 2), and their median and median absolute deviation.
int quantile(const int *hist, long n, int parts);
void median_mad(const int *hist, long n, double &median, double &mad);

// The axis and extents of a blob from its moments (`m.m00` > 0): length
// and breadth are 4 sigma of the second moments along and across the axis
// (2a and 2b for a filled ellipse of semi-axes a, b), theta in (-pi/2, pi/2].
struct Extents {
  double length = 0.0, breadth = 0.0, theta = 0.0;
};
Extents extents_of(const cv::Moments &m);

// The hue test of the colour prior (Settings' hue range, wrapping through 0
// when hue_min > hue_max).
bool hue_in_prior(int hue, const Settings &s);

// OpenCV's 8-bit hue of a B, G, R triple (cv::COLOR_BGR2HSV's formula, the
// largest channel taken red first, then green) rounded to the nearest
// integer, 0..180 (180 is 0 come round); -1 for a grey one. In integers:
// the exact quotient's rounding, which a double's is too (a quotient off a
// half is off it by 1/(2 chroma) or more). Its largest channel sets its
// third of the circle: red 0-30 and 150-180, green 30-90, blue 90-150.
inline int rounded_hue(int b, int g, int r) {
  const int mx = std::max({b, g, r}), d = mx - std::min({b, g, r});
  if (d == 0) return -1;
  if (mx == r) return g >= b ? (60 * (g - b) + d) / (2 * d) : (361 * d + 60 * (g - b)) / (2 * d);
  if (mx == g) return (121 * d + 60 * (b - r)) / (2 * d);
  return (241 * d + 60 * (r - g)) / (2 * d);
}

// Which thirds of the circle hold a hue of the prior ([0] blue, [1] green,
// [2] red, the largest channel's): only a pixel in one of them can have a
// rounded_hue() in the prior.
std::array<bool, 3> thirds_reached(const Settings &s);

// `bgr` times the gate's gains, channel by channel (saturated), into `out`:
// exactly cv::multiply(bgr, gains, out).
void white_balance(const cv::Mat &bgr, const cv::Scalar &gains, cv::Mat &out);

// Measures the gate on every pixel of `bgr` (a subsample of the frame:
// Detector makes it).
ColourGate measure_gate(const cv::Mat &bgr, const Settings &s);

// Pixels of the prior's hue that pass the gate, as kStrong in `mask`
// (CV_8UC1, the size of `bgr`), and kWeak for those that may belong to a
// hull next to them: the prior's hue at half the gate's chroma (the hull's
// shaded side), or below the gate's value with paint's saturation (its side
// in deep shade), or dark (the motor, the rub rail). `hsv` receives the
// white-balanced HSV picture. Both are reallocated only when the size
// changes. `balanced` is the store (grown()) of the white-balanced BGR
// picture on the way.
void hull_pixels(const cv::Mat &bgr, const ColourGate &gate, const Settings &s, cv::Mat &hsv,
                 cv::Mat &mask, cv::Mat &balanced);

// A blob of hull-coloured pixels.
struct Candidate {
  cv::Rect box;                // bounding box, frame pixels
  cv::Point2d centre;          // centroid of the blob's pixels and those it encloses (deck patches)
  double area = 0.0;           // pixels
  double strong = 0.0;         // of which strong
  double length = 0.0;         // extent along the major axis (4 sigma of the moments)
  double breadth = 0.0;        // extent across it
  double theta = 0.0;          // axis of the second moments, (-pi/2, pi/2]
  double chroma = 0.0;         // mean chroma over the blob, relative to the gate (>= 1)
  double vivid = 0.0;          // saturation (0..255) the most saturated tenth of its strong pixels reach,
                               // each pixel's the lower of before and after the white balance
  double appearance = 0.0;     // 0..1: how boat-like the blob looks on its own
  double dark = 0.0;           // below this value a pixel of the blob is dark (the motor): the
                               // gate's dark level, or lower than the water around it
  cv::Rect core;               // bounding box of the strong core, frame pixels
  cv::Rect reach;              // what a window must hold for the candidate to be the whole
                               // frame's: how far its hull may grow, where a core of the same
                               // boat may lie and that core's hull (frame pixels, not clipped)
  cv::Mat pixels;              // the blob over `box` (CV_8UC1, 255 = in it)
};

// The outer contour of a candidate's blob (every pixel, frame pixels; the
// largest one, if the blob has more than one part). Worked out when asked
// for: only the candidate the track takes needs it.
std::vector<cv::Point> outline_of(const Candidate &c);

// What find_candidates() works in, kept from call to call: once the sizes
// settle, it allocates little more than each candidate's own pixels.
struct CandidateScratch {
  cv::Mat closed, labels, seed, region, parts, holes, filled;  // stores (grown())
  cv::Mat stats, centroids;
  std::vector<char> keep;
  std::vector<int> order, label_of, grows, group, slot;
  std::vector<cv::Rect> grown_of, zone;
};

// Blobs of `mask`: a core of strong pixels (after a 3x3 closing that joins a
// hull split by its rub rail) of at least `min_area` pixels, with the weak
// pixels connected to it nearby; hulls that overlap or touch, of cores not
// farther apart than twice the smaller one's growth, as one blob (a close
// boat split by its deck); most boat-like first.
// `mask` and `hsv` (hull_pixels()'s picture, read for the chroma) may be a
// window of a frame of `frame` size at `origin`: the candidates are given in
// the frame's pixels. A candidate is what the whole frame would give only if
// its `core` lies 3 px inside the window's sides (the closing reads two
// pixels beyond) and its `reach` inside them (sides on the frame's edge
// excepted): Detector checks that.
// `raw` is the window's BGR picture as it came (before the balance).
// Only the 400 largest cores are described; `capped`, if given, says
// whether there were more. `sides`, if given, is the frame's extent when
// the `frame` is a part of a larger one (in its pixels): only a side of
// the window on a side of it is the frame's.
std::vector<Candidate> find_candidates(const cv::Mat &mask, const cv::Mat &hsv, const cv::Mat &raw,
                                       const ColourGate &gate, double min_area,
                                       CandidateScratch &scratch, const cv::Size &frame,
                                       const cv::Point &origin, bool *capped = nullptr,
                                       const cv::Rect *sides = nullptr);

// The size of a plausible boat in a frame of this size: the longest blob that
// can still be a boat (a third of the frame's diagonal).
double max_boat_length(const cv::Size &frame);

// How boat-like a candidate looks on its own (its `appearance`), from its
// chroma, elongation, length and strong area: strong hull colour, an
// elongated hull, a size a boat can have (`longest`, max_boat_length()) and
// a core of at least twice `min_area`.
double appearance_of(const Candidate &c, double longest, double min_area);

// The detection stage on a frame in its own pixel format, working only where
// it has to: the gate is measured on a subsample of a fixed number of
// pixels, and the hull pixels and candidates are worked out in windows of
// the frame, each with the exact result the whole frame would give there.
// While searching, a coarse look at the frame at half resolution (where a
// 4:2:0 frame's colour is) finds where the hull colour may be; while
// tracking, the caller says where to look.
class Detector {
 public:
  // Candidates of the frame: with `near`, every one whose strong core
  // touches it (and maybe others); without, those of the whole frame.
  // `exhaustive` works out every pixel instead (the reference the windows
  // are tested against).
  // `boat_length` (px, with `near`): the length of the boat looked for. A
  // boat of kReducedLength px or more is looked for at 1/k of the
  // resolution (reduction()), where it is still that long: every pixel of
  // `near` and its margin is a k x k block of the frame, and the
  // candidates, the maps and the windows are given in the frame's pixels.
  // Not what the whole frame gives to the pixel, but within a tolerance
  // the tests check.
  const std::vector<Candidate> &detect(const FrameView &view, const Settings &s,
                                       double min_area, const std::optional<cv::Rect> &near,
                                       bool exhaustive = false, double boat_length = 0.0);

  // The factor detect() works at for a boat this long: 1, 2 or 4.
  static int reduction_for(double boat_length);
  // The factor of the last detect().
  int reduction() const { return reduction_; }
  // Whether a close boat is looked for at the frame's own resolution
  // (reduction() stays 1; the reference the reduced one is tested against).
  void set_full_resolution(bool on) { full_resolution_ = on; }
  // A boat at least this long at 1/k of the resolution is looked for there.
  static constexpr double kReducedLength = 100.0;
  // Around a window reduced: a margin, and steps of the reduced frame's
  // size (blocks).
  static constexpr int kReducedMargin = 16, kReducedStep = 32;

  const ColourGate &gate() const { return gate_; }
  // Frame-sized: the balanced HSV picture, valid inside the windows, and the
  // hull-colour map (kStrong/kWeak), 0 outside them. At a reduced
  // resolution (reduction() > 1), only inside the candidates' boxes, each
  // pixel its block's.
  const cv::Mat &hsv() const { return hsv_; }
  const cv::Mat &mask() const { return mask_; }
  // The windows worked out in the last frame.
  const std::vector<cv::Rect> &windows() const { return windows_; }
  // Whether the last search found near-hull colour almost everywhere and
  // worked out only what is hull colour at half resolution.
  bool dense() const { return dense_; }
  // What lies around a candidate of the last frame (`view` is that frame):
  // the ring of surround.h against the colour most of the frame has
  // (measured once a frame, when first asked for, on the gate's subsample);
  // `shaped`: the ring of the candidate's shape (its breadth and axis), else
  // a round one of its length.
  Surround surround(const FrameView &view, const Candidate &c, bool shaped);
  const Dominant &dominant();

  // Pixels of the gate's subsample (about this many, whatever the frame size).
  static constexpr int kGateSamples = 8100;

 private:
  // detect() once the gate is measured: on `view` (a reduced one, from the
  // reducing Detector, allows the coarse look in any format).
  void find(const FrameView &view, const Settings &s, double min_area,
            const std::optional<cv::Rect> &near, bool exhaustive);
  // Clears the last frame's maps, windows and candidates.
  void begin(const cv::Size &frame);
  // found_, most boat-like first.
  void sort_found();
  // detect() at 1/k of the resolution, by reduced_.
  void find_reduced(const FrameView &view, const Settings &s, double min_area, const cv::Rect &near,
                    int k);
  // Windows (into todo_) where the coarse look saw what may be hull colour;
  // `strict`: what is hull colour (on the picture the last call made);
  // `within`: only in the tiles that part of the frame touches.
  void coarse_windows(const FrameView &view, const Settings &s, bool strict,
                      const cv::Rect *within = nullptr);
  // A window to work out, and the part of it it answers for: the blobs
  // whose core touches `owned` are found whole, in it or in a window of
  // their own.
  struct Work {
    cv::Rect window, owned;
  };
  // Works out a window: its whole blobs into found_, a window for each of
  // its own blobs that reaches past its sides into cut_.
  void work_out(const FrameView &view, const Settings &s, double min_area, const Work &work);

  ColourGate gate_;
  cv::Mat sample_seen_;  // the last frame's subsample, BGR (in sample_bgr_ or sample_)
  std::optional<Dominant> dominant_;
  BgrScratch ring_bgr_;
  cv::Mat ring_small_[4];
  std::vector<Candidate> found_;
  std::vector<cv::Rect> windows_;
  std::vector<Work> todo_, cut_;
  BgrScratch bgr_, sample_bgr_, small_;
  cv::Mat bgr_store_, small_bgr_, balanced_;
  bool dense_ = false;
  bool capped_ = false;  // a window of this frame had more cores than are described
  int coarse_rest_ = 0;  // tracking windows to work out without a coarse look first
  int reduction_ = 1;
  bool full_resolution_ = false;
  bool close_ = false;  // looking for a boat of kReducedLength px or more (not for specks)
  bool reduced_view_ = false;  // this Detector works on reduced frames (any format looked at coarsely)
  cv::Rect sides_;             // ...a part of the frame: the frame's extent there (find_candidates)
  std::unique_ptr<Detector> reduced_;
  cv::Mat reduced_store_[2][4];
  CandidateScratch candidate_scratch_;
  cv::Mat hsv_, mask_, coarse_[4], small_hsv_, tiles_, tile_labels_,
      tile_stats_, tile_centroids_, sample_[4];
};

}  // namespace usvpose
