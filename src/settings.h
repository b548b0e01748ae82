// Tunables of the estimator. The colour and morphology defaults are the
// paper's (section 4, trial 1); the default algorithm is the hybrid one.
#pragma once

#include <opencv2/core.hpp>

namespace usvpose {

enum class Algorithm { Thresholding, Histogramming, Hybrid };
enum class Orientation { Ellipse, Rectangle, Line, Pca };

struct Settings {
  Algorithm algorithm = Algorithm::Hybrid;
  Orientation orientation = Orientation::Ellipse;
  // Hue in OpenCV units (0..179); hue_min > hue_max wraps through 0. The
  // hybrid algorithm reads only the hue range (its colour prior) and the
  // orientation; it measures its saturation and value gates on the scene.
  int hue_min = 160, hue_max = 10;
  int saturation_min = 58, saturation_max = 255;
  int value_min = 81, value_max = 255;
  int blur = 21;  // odd Gaussian kernel size, 0 = off
  bool equalize = true;
  int erode_size = 2, erode_iterations = 2;
  int dilate_size = 16, dilate_iterations = 2;
  int histogram_bins = 16;
};

bool operator==(const Settings &a, const Settings &b);
inline bool operator!=(const Settings &a, const Settings &b) { return !(a == b); }

}  // namespace usvpose
