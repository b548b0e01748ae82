// What lies around a blob: a boat is on the water, and the water is the
// colour most of a view of the sea has. A red roof, a lifebuoy hanging on a
// quay or a red patch on a white boat have something else beside them; a
// boat has water all around (its wake's foam has the water's colour, a
// person in the water beside it fills too little of a side).
#pragma once

#include <opencv2/core.hpp>

namespace usvpose {

// The colour most of the frame has (CIE L*a*b* chroma, OpenCV's 8-bit a and
// b), measured on a subsample of it.
struct Dominant {
  cv::Vec2f ab{128.f, 128.f};
  double share = 0.0;  // of the samples, within kLike of it
  bool valid = false;  // false: no samples
};
Dominant dominant_colour(const cv::Mat &bgr);

// OpenCV builds its 8-bit L*a*b* tables the first time it converts to L*a*b*
// (about 0.1 s on one core). Call this when a stream starts, so that the
// first frame that looks around a blob (the frame a boat is taken) does not
// stall for it; later calls cost nothing.
void prepare_colour_tables();

// Chroma distance (a, b units) within which a pixel has the dominant colour:
// water under waves, glitter and a wake's foam stays within it, green trees,
// white walls or a white hull do not.
constexpr double kLike = 16.0;

// The ring around a blob of this length (px) centred at `centre`: from
// 0.6 length + 2 to length + 6 px, in eight sectors of 45 degrees.
cv::Rect surround_rect(const cv::Point2d &centre, double length);

struct Surround {
  int seen = 0;   // sectors with at least 3 samples (pixels, or grid points) inside the picture
  int like = 0;   // of which at least half of the pixels have the dominant colour
  // Water on every side seen, and at least half of the ring seen: what a
  // blob needs to be taken as the boat.
  bool open_water() const { return seen >= 4 && like == seen; }
  // Water on all sides seen but one (a pier, another boat alongside): what a
  // tracked boat needs to be held.
  bool on_water() const { return seen >= 4 && seen - like <= 1; }
};

// The ring of surround_rect() in `bgr`, a picture of the frame whose top
// left corner is `origin` in the frame and whose pixel x is the frame's
// pixel origin.x + floor(x * scale.width) (a crop scaled down with
// cv::INTER_NEAREST; scale 1 for the frame's own pixels), likewise y.
// `centre` is in frame pixels; pixels outside the picture are not seen.
// With `breadth` (px, at most `length`) and `theta` (the blob's axis), the
// ring is an ellipse's: out to length + 6 along the axis and to breadth + 6
// across it, from 0.6 of each + 2.
Surround surround(const cv::Mat &bgr, const cv::Point &origin, const cv::Point2d &centre,
                  double length, const Dominant &d, const cv::Size2d &scale = {1.0, 1.0},
                  double breadth = 0.0, double theta = 0.0);

// The step (frame pixels) between the samples a ring needs: about 32
// across it, whatever its size, and with `breadth` (a ring of the blob's
// shape) at least three across the ring's narrowest part.
int surround_step(double length, double breadth = 0.0);

}  // namespace usvpose
