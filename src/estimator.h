// The pose estimator: one object, one stream, frame by frame.
#pragma once

#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "camera.h"
#include "color.h"
#include "frame.h"
#include "pose.h"
#include "settings.h"
#include "tracker.h"

namespace usvpose {

// Clips a selection to a frame. Returns nothing when nothing of it is inside.
std::optional<cv::Rect> clip_selection(const cv::Rect &r, const cv::Size &frame);

// What the frame is seen from and what the boat should reach: the camera
// (for the pose on the water) and a target point in input pixels (for the
// bearing and range to it). Either may be unknown.
struct Geometry {
  CameraInfo camera;
  std::optional<cv::Point2d> target;
};

// Adds what the geometry tells of a tracked pose: with `camera` (the
// frame's, when known) the pose on the water, with `target` its bearing and
// range. `ground_velocity` (m/s on the water, when the tracker measured it
// there) gives the speed. A pose that is not tracking is left as it is.
void locate(Pose &p, const GroundCamera *camera, const std::optional<cv::Point2d> &target,
            const std::optional<cv::Point2d> &ground_velocity);

// Stores (grown()) of the paper algorithms' per-blob images: the filled
// blob, the evidence over it, its column sums, and histogramming's support
// around its window.
struct BlobScratch {
  cv::Mat filled, other, columns, support;
};

// Mean of `evidence` (CV_8UC1, 0..255) over the blob `contour` bounds
// (filled, clipped to the frame), as 0..1; and, when `centroid` is given,
// the evidence-weighted centroid of the blob. What cv::moments of the
// evidence over the blob (m10 / m00, m01 / m00) and cv::mean over it give,
// to the bit: each is exact integer sums made doubles, and here the sums
// are the column sums (cv::reduce) and row sums (cv::sum) of the evidence
// over the blob, the count of its pixels and cv::mean's own reciprocal of
// it. The paper algorithms' confidence and histogramming's position.
double mean_inside(const cv::Mat &evidence, const std::vector<cv::Point> &contour,
                   BlobScratch &scratch, cv::Point2d *centroid = nullptr);

class PoseEstimator {
 public:
  // Settings and geometry are read once per frame; change them between calls
  // at will. `timestamp` (ns) is when the frame was taken; without one the
  // frame is taken to follow the last by 1/30 s. Only the hybrid algorithm
  // uses it (and only hybrid measures velocity and heading).
  Pose process(const FrameView &frame, const Settings &settings,
               std::optional<int64_t> timestamp = std::nullopt, const Geometry &geometry = {});

  // The object's selection in the next frame's pixels (already clipped): the
  // hue model is rebuilt from it on the next call to process().
  void select(const cv::Rect &selection);
  // Forget the selection and the hue model (histogramming goes idle).
  void clear_selection();
  // Forget per-stream state (track window, whether the object was seen,
  // the hybrid tracker's track and learned hue model); keeps the
  // histogramming hue model. Call on flush, EOS and caps changes.
  void reset();
  // The next frame does not follow on from the last (a DISCONT buffer):
  // the hybrid tracker keeps where the boat was and forgets how it moved.
  void discontinuity();

  // Why the last frame's state is what it is, e.g. "acquired", "lost: not
  // confirmed for 5 frames", "selection".
  const std::string &reason() const { return reason_; }
  // What the last frame did with a selection (hybrid: taken, or nothing
  // boat-like there).
  SelectionResult selection_result() const { return selection_result_; }

  bool has_model() const { return !hist_.empty(); }

  // The last frame's debug maps (CV_8UC1, frame size): the binary map the
  // position came from (thresholding: after morphology; histogramming: the
  // saturation/value gate) and the gated back-projection (histogramming only,
  // empty otherwise). With hybrid, mask() is the hull-colour map.
  const cv::Mat &mask() const { return mask_; }
  const cv::Mat &backprojection() const { return backproj_; }

 private:
  struct Found {
    cv::Point2d centre;
    std::vector<cv::Point> contour;
    double confidence;  // the evidence's mean over the contour's blob
  };
  std::optional<Found> threshold(const Settings &s);
  std::optional<Found> histogram(const Settings &s);
  void build_model(const cv::Rect &r, const Settings &s);
  Pose paper_algorithm(const FrameView &frame, const Settings &s);

  BgrScratch bgr_scratch_;  // a non-BGR frame converted (to_bgr)
  // Every per-frame image is a member, so that once the frame size settles
  // a frame allocates none of them again.
  cv::Mat blurred_, hsv_, raw_, mask_, gate_, backproj_;
  BlobScratch blob_scratch_;
  ValueRange value_;  // the V values the gates take this frame (gated_values)
  cv::Mat hist_;
  int hist_bins_ = 0;
  std::optional<cv::Rect> pending_selection_;
  cv::Rect last_selection_;
  cv::Rect window_;  // CamShift window; empty = search the whole frame
  bool seen_ = false;

  HybridTracker hybrid_;
  std::optional<int64_t> last_timestamp_;
  State last_state_ = State::Idle;
  std::string reason_ = "no model yet";
  SelectionResult selection_result_ = SelectionResult::None;
};

}  // namespace usvpose
