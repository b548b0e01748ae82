#include "estimator.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "color.h"
#include "frame.h"
#include "orientation.h"

namespace usvpose {

namespace {

// Applies `iterations` rounds of erosion or dilation with a size x size box.
// An even box has no centre pixel, so each round moves the blob by half a
// pixel; alternating the anchor cancels that drift in pairs. Returns the
// shift (x and y alike) left over from an odd number of rounds.
double morph(int op, cv::Mat &map, int size, int iterations) {
  if (iterations <= 0 || size <= 1) return 0.0;
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(size, size));
  double shift = 0.0;
  for (int i = 0; i < iterations; ++i) {
    int anchor = size / 2;
    if (size % 2 == 0 && i % 2 == 1) anchor -= 1;
    cv::morphologyEx(map, map, op, kernel, cv::Point(anchor, anchor));
    shift += anchor - (size - 1) / 2.0;
  }
  return shift;
}

using Contours = std::vector<std::vector<cv::Point>>;

// Index of the largest-area contour with a non-zero area, or -1.
int largest(const Contours &contours) {
  int best = -1;
  double best_area = 0.0;
  for (size_t i = 0; i < contours.size(); ++i) {
    const double a = cv::contourArea(contours[i]);
    if (a > best_area) {
      best_area = a;
      best = int(i);
    }
  }
  return best;
}

bool finite(const cv::RotatedRect &b) {
  return std::isfinite(b.center.x) && std::isfinite(b.center.y) &&
         std::isfinite(b.size.width) && std::isfinite(b.size.height) && std::isfinite(b.angle);
}

// The filled blob bounded by `contour`, as a mask over its bounding box
// (clipped to `frame`) in `store` (grown()); `box` receives that box.
cv::Mat fill(const std::vector<cv::Point> &contour, const cv::Size &frame, cv::Rect &box,
             cv::Mat &store) {
  box = cv::boundingRect(contour) & cv::Rect(cv::Point(0, 0), frame);
  cv::Mat mask = grown(store, box.size(), CV_8UC1);
  mask.setTo(0);
  const Contours polys{contour};
  cv::drawContours(mask, polys, 0, cv::Scalar(255), cv::FILLED, cv::LINE_8, cv::noArray(), 0,
                   -box.tl());
  return mask;
}

// The object's own pixels (evidence > 0) inside the located blob, as the
// largest external contour: its shape gives the orientation. Morphology or
// the CamShift window only locate the object; fitting their outline would
// measure the structuring element, not the boat. Every outline pixel is
// kept (CHAIN_APPROX_NONE): fitLine and fitEllipse weight the points, and a
// compressed chain keeps only the ends of straight runs, which tilts the fit
// toward the lattice directions.
std::optional<std::vector<cv::Point>> object_outline(const cv::Mat &evidence,
                                                     const std::vector<cv::Point> &blob,
                                                     BlobScratch &scratch) {
  cv::Rect box;
  cv::Mat inside = fill(blob, evidence.size(), box, scratch.filled);
  if (box.empty()) return std::nullopt;
  cv::Mat on = grown(scratch.other, box.size(), CV_8UC1);
  cv::compare(evidence(box), 0, on, cv::CMP_GT);
  inside &= on;
  Contours contours;
  cv::findContours(inside, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE, box.tl());
  const int i = largest(contours);
  if (i < 0) return std::nullopt;
  return std::move(contours[i]);
}

}  // namespace

double mean_inside(const cv::Mat &evidence, const std::vector<cv::Point> &contour,
                   BlobScratch &scratch, cv::Point2d *centroid) {
  cv::Rect box;
  const cv::Mat mask = fill(contour, evidence.size(), box, scratch.filled);
  if (box.empty()) return 0.0;
  // The evidence where the mask (0 or 255) is set, 0 elsewhere.
  cv::Mat weights = grown(scratch.other, box.size(), CV_8UC1);
  cv::bitwise_and(evidence(box), mask, weights);
  cv::Mat columns = grown(scratch.columns, cv::Size(box.width, 1), CV_32SC1);
  cv::reduce(weights, columns, 0, cv::REDUCE_SUM, CV_32S);
  int64_t sum = 0, sum_x = 0;
  for (int x = 0; x < box.width; ++x) {
    sum += columns.at<int>(x);
    sum_x += int64_t(x) * columns.at<int>(x);
  }
  if (centroid) {
    // Row by row, cv::sum is a third of cv::reduce's time across the rows.
    int64_t sum_y = 0;
    for (int y = 0; y < box.height; ++y) sum_y += int64_t(y) * int64_t(cv::sum(weights.row(y))[0]);
    const double m00 = double(sum);
    *centroid = sum > 0 ? cv::Point2d(box.x + double(sum_x) / m00, box.y + double(sum_y) / m00)
                        : cv::Point2d(NAN, NAN);
  }
  const int n = cv::countNonZero(mask);
  // cv::mean of an all-255 blob can come out a rounding error above 255.
  return std::clamp(double(sum) * (n ? 1. / n : 0) / 255.0, 0.0, 1.0);
}

std::optional<cv::Rect> clip_selection(const cv::Rect &r, const cv::Size &frame) {
  const cv::Rect clipped = r & cv::Rect(cv::Point(0, 0), frame);
  if (clipped.width <= 0 || clipped.height <= 0) return std::nullopt;
  return clipped;
}

void PoseEstimator::select(const cv::Rect &selection) { pending_selection_ = selection; }

void PoseEstimator::clear_selection() {
  pending_selection_.reset();
  hist_.release();
  hist_bins_ = 0;
  window_ = cv::Rect();
}

void PoseEstimator::reset() {
  window_ = cv::Rect();
  seen_ = false;
  hybrid_.reset();
  last_timestamp_.reset();
  last_state_ = State::Idle;
}

void PoseEstimator::discontinuity() { hybrid_.discontinuity(); }

std::optional<PoseEstimator::Found> PoseEstimator::threshold(const Settings &s) {
  backproj_.release();
  hsv_threshold(hsv_, s, value_, raw_);
  // Morphology changes nothing far from the thresholded pixels: erosion
  // only takes pixels away and each round of dilation spreads one by less
  // than its box. So it runs on the box around them, widened by all the
  // dilation can spread, in the map zeroed elsewhere: cv::morphologyEx of a
  // submatrix reads the real pixels around it, all zero in either case, so
  // the map is the same as the whole frame's, and so are its contours
  // (cv::findContours pads what it is given with zeros).
  mask_.create(raw_.size(), CV_8UC1);
  mask_.setTo(0);
  const cv::Rect frame(0, 0, raw_.cols, raw_.rows);
  const cv::Rect on = cv::boundingRect(raw_);
  if (on.empty()) return std::nullopt;
  const int spread = std::max(s.dilate_size, 1) * std::max(s.dilate_iterations, 0) +
                     std::max(s.erode_size, 1) + 1;
  const cv::Rect box(on.x - spread, on.y - spread, on.width + 2 * spread, on.height + 2 * spread);
  cv::Mat map = mask_(box & frame);
  raw_(box & frame).copyTo(map);
  double shift = morph(cv::MORPH_ERODE, map, s.erode_size, s.erode_iterations);
  shift += morph(cv::MORPH_DILATE, map, s.dilate_size, s.dilate_iterations);

  Contours contours;
  cv::findContours(map, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE, (box & frame).tl());
  const int i = largest(contours);
  if (i < 0) return std::nullopt;
  const cv::Moments m = cv::moments(contours[i]);
  const cv::Point2d centre(m.m10 / m.m00 - shift, m.m01 / m.m00 - shift);
  auto outline = object_outline(raw_, contours[i], blob_scratch_);
  if (!outline) return std::nullopt;
  const double confidence = mean_inside(raw_, *outline, blob_scratch_);
  return Found{centre, std::move(*outline), confidence};
}

void PoseEstimator::build_model(const cv::Rect &r, const Settings &s) {
  const cv::Mat hsv = hsv_(r), gate = gate_(r);
  const int channel = 0;
  const int bins = s.histogram_bins;
  const float hue_range[] = {0.f, 180.f};
  const float *ranges[] = {hue_range};
  cv::calcHist(&hsv, 1, &channel, gate, hist_, 1, &bins, ranges);
  double max = 0.0;
  cv::minMaxLoc(hist_, nullptr, &max);
  if (max <= 0.0) {
    // Nothing in the selection passes the S/V gate: there is no model.
    hist_.release();
    hist_bins_ = 0;
    return;
  }
  cv::normalize(hist_, hist_, 0, 255, cv::NORM_MINMAX);
  hist_bins_ = bins;
  window_ = r;
}

std::optional<PoseEstimator::Found> PoseEstimator::histogram(const Settings &s) {
  sv_gate(hsv_, s, value_, gate_);
  mask_ = gate_;
  const cv::Rect frame(0, 0, hsv_.cols, hsv_.rows);
  if (pending_selection_) {
    last_selection_ = *pending_selection_ & frame;
    pending_selection_.reset();
    if (!last_selection_.empty()) build_model(last_selection_, s);
  } else if (has_model() && hist_bins_ != s.histogram_bins) {
    // Rebuild with the new bin count from where the object is now.
    const cv::Rect from = window_.empty() ? last_selection_ & frame : window_;
    if (!from.empty()) build_model(from, s);
  }
  if (!has_model()) {
    backproj_.release();
    return std::nullopt;
  }

  const int channel = 0;
  const float hue_range[] = {0.f, 180.f};
  const float *ranges[] = {hue_range};
  cv::calcBackProject(&hsv_, 1, &channel, hist_, backproj_, ranges);
  backproj_ &= gate_;

  window_ &= frame;
  if (window_.empty()) window_ = frame;
  const cv::RotatedRect box = cv::CamShift(
      backproj_, window_, cv::TermCriteria(cv::TermCriteria::EPS | cv::TermCriteria::COUNT, 10, 1));
  window_ &= frame;
  if (!finite(box) || box.size.area() <= 0.f || window_.empty()) {
    window_ = cv::Rect();  // search the whole frame next time
    return std::nullopt;
  }

  // The object: the back-projection's largest connected region around the
  // CamShift window. CamShift stops within a pixel of the mode on an integer
  // window, so the position is the weighted centroid of that region. Its
  // outline keeps every pixel, as in object_outline().
  const cv::Rect reach = box.boundingRect() | window_;
  const cv::Rect around = cv::Rect(reach.x - reach.width / 2, reach.y - reach.height / 2,
                                   reach.width * 2, reach.height * 2) &
                          frame;
  cv::Mat support = grown(blob_scratch_.support, around.size(), CV_8UC1);
  cv::compare(backproj_(around), 0, support, cv::CMP_GT);
  Contours contours;
  cv::findContours(support, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE, around.tl());
  const int i = largest(contours);
  if (i < 0) {
    window_ = cv::Rect();
    return std::nullopt;
  }
  cv::Point2d centre;
  const double confidence = mean_inside(backproj_, contours[i], blob_scratch_, &centre);
  return Found{centre, std::move(contours[i]), confidence};
}

void locate(Pose &p, const GroundCamera *camera, const std::optional<cv::Point2d> &target,
            const std::optional<cv::Point2d> &ground_velocity) {
  if (!p.tracking()) return;
  const cv::Point2d at(p.x, p.y);
  if (target) {
    p.target_range_px = std::hypot(target->x - p.x, target->y - p.y);
    if (p.heading)
      p.target_bearing = fold_direction(std::atan2(target->y - p.y, target->x - p.x) - *p.heading);
  }
  if (!camera) return;
  const GroundCamera &cam = *camera;
  // The centroid cast onto the hull's middle plane, and the image axis laid
  // onto that plane there (inverse perspective of the fitted axis; see
  // docs/algorithms.md for why not the blob's pixels cast one by one).
  const std::optional<cv::Point2d> c = cam.to_ground(at, kHullMiddle);
  const std::optional<double> axis = cam.direction_on_ground(at, p.theta, kHullMiddle);
  if (!c || !axis) return;
  const cv::Point2d position = *c;
  const double theta = fold_axis(*axis);
  p.ground_x = position.x;
  p.ground_y = position.y;
  p.ground_theta = cam.reported(theta, true);
  // The bow: the end of the axis on the water nearest the image heading
  // turned onto the water.
  std::optional<double> heading;
  if (p.heading) {
    if (const std::optional<double> h = cam.direction_on_ground(at, *p.heading, kHullMiddle)) {
      double a = theta;
      if (std::cos(*h - a) < 0) a += M_PI;
      heading = fold_direction(a);
      p.ground_heading = cam.reported(a, false);
    }
  }
  if (ground_velocity) {
    p.ground_speed = std::hypot(ground_velocity->x, ground_velocity->y);
  } else if (p.vx && p.vy) {
    if (const std::optional<cv::Matx22d> j = cam.jacobian(at, kHullMiddle)) {
      const cv::Vec2d v = *j * cv::Vec2d(*p.vx, *p.vy);
      if (std::isfinite(v[0]) && std::isfinite(v[1])) p.ground_speed = std::hypot(v[0], v[1]);
    }
  }
  if (const std::optional<cv::Point2d> ll = cam.geodetic(position)) {
    p.latitude = ll->x;
    p.longitude = ll->y;
  }
  if (target) {
    // The person in the water is at the waterline.
    if (const std::optional<cv::Point2d> t = cam.to_ground(*target, 0.0)) {
      const cv::Point2d d = *t - position;
      p.target_range = std::hypot(d.x, d.y);
      p.target_bearing.reset();
      if (heading) p.target_bearing = fold_direction(std::atan2(d.y, d.x) - *heading);
    }
  }
}

Pose PoseEstimator::process(const FrameView &frame, const Settings &s,
                            std::optional<int64_t> timestamp, const Geometry &geometry) {
  // Time runs on: a frame without a timestamp, or with one that goes back,
  // follows the last one by a nominal frame interval.
  constexpr int64_t kNominalFrame = 33'333'333;
  int64_t t = 0;
  if (timestamp && (!last_timestamp_ || *timestamp >= *last_timestamp_))
    t = *timestamp;
  else if (last_timestamp_)
    t = *last_timestamp_ + kNominalFrame;
  last_timestamp_ = t;
  selection_result_ = SelectionResult::None;
  // The frame's camera, once for the tracker (its course on the water) and
  // for the pose on the water.
  std::optional<GroundCamera> ground;
  if (geometry.camera.complete()) ground.emplace(geometry.camera, cv::Size(frame.width, frame.height));
  const GroundCamera *camera = ground ? &*ground : nullptr;

  Pose pose;
  if (s.algorithm == Algorithm::Hybrid) {
    backproj_.release();
    std::optional<cv::Rect> hint;
    if (pending_selection_) {
      hint = pending_selection_;
      pending_selection_.reset();
    }
    pose = hybrid_.step(frame, t, s, hint, camera);
    mask_ = hybrid_.mask();
    selection_result_ = hybrid_.last_selection();
    if (pose.state != last_state_) reason_ = hybrid_.reason();
    last_state_ = pose.state;
    locate(pose, camera, geometry.target, hybrid_.ground_velocity());
    return pose;
  }

  pose = paper_algorithm(frame, s);
  locate(pose, camera, geometry.target, std::nullopt);
  if (pose.state != last_state_) {
    switch (pose.state) {
      case State::Idle: reason_ = "no selection"; break;
      case State::Searching: reason_ = has_model() ? "new hue model" : "searching"; break;
      case State::Tracking: reason_ = "found"; break;
      case State::Lost: reason_ = "not found"; break;
    }
  }
  last_state_ = pose.state;
  return pose;
}

Pose PoseEstimator::paper_algorithm(const FrameView &frame, const Settings &s) {
  // The HSV frame with V as it is: the gates take V on the range that
  // equalization would have brought into [value_min, value_max] (the same
  // pixels; only H is read otherwise).
  to_hsv(to_bgr(frame, bgr_scratch_), s, blurred_, hsv_);
  value_ = gated_values(hsv_, s);

  Pose pose;
  std::optional<Found> found;
  if (s.algorithm == Algorithm::Thresholding) {
    found = threshold(s);
  } else {
    found = histogram(s);
    if (!has_model()) {
      pose.state = State::Idle;
      return pose;
    }
  }

  std::optional<AxisFit> axis;
  if (found) axis = fit_axis(found->contour, s.orientation);
  if (!found || !axis || !std::isfinite(found->centre.x) || !std::isfinite(found->centre.y)) {
    pose.state = seen_ ? State::Lost : State::Searching;
    return pose;
  }
  seen_ = true;
  pose.state = State::Tracking;
  pose.x = found->centre.x;
  pose.y = found->centre.y;
  pose.theta = axis->theta;
  pose.width = axis->length;
  pose.height = axis->breadth;
  pose.confidence = found->confidence;
  return pose;
}

}  // namespace usvpose
