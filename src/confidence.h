// Evidence that the hybrid tracker's blob is the boat, and the confidence
// made from it: the hull's hue model (learned from confirmed hull pixels),
// the agreement with the motion model's prediction, and the consistency of
// size and shape.
#pragma once

#include <opencv2/core.hpp>

namespace usvpose {

// A hue histogram of confirmed hull pixels, adapted slowly.
class HueModel {
 public:
  static constexpr int kBins = 30;  // 6 OpenCV hue units each

  bool empty() const { return total_ <= 0; }
  void clear();
  // Adds the hue of `hsv`'s pixels where `mask` is set, with weight `rate`
  // against what is there (1 replaces the model).
  void learn(const cv::Mat &hsv, const cv::Mat &mask, double rate);
  // Fraction of the pixels under `mask` whose hue bin the model holds with at
  // least a tenth of its peak, weighted by how much it holds (0..1).
  double fit(const cv::Mat &hsv, const cv::Mat &mask) const;

 private:
  double bins_[kBins] = {};
  double total_ = 0.0;
};

struct Evidence {
  double colour = 0.0;      // 0..1: the hue model's fit (or the blob's appearance)
  double appearance = 0.0;  // 0..1: Candidate::appearance
  double distance2 = 0.0;   // squared Mahalanobis distance from the prediction
  double size_ratio = 1.0;  // measured length / predicted length
  int confirmed = 0;        // frames the track has been confirmed in a row
  bool ambiguous = false;   // another candidate was nearly as good
  int rivals = 0;           // other candidates that passed the gate (clutter)
  double moved = 1.0;       // 0..1: seen moving over the water (a buoy or a roof is not)
};

// In [0, 1]; 0.5 and above means "this is the boat".
double confidence(const Evidence &e);

}  // namespace usvpose
