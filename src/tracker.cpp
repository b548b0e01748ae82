#include "tracker.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "orientation.h"

namespace usvpose {

namespace {

constexpr double kMinArea = 2.0;        // px of hull colour: a boat 180 m away at 1080p is ~80 px
constexpr double kMinSeedArea = 3.0;    // ...and a new hypothesis needs this many
constexpr double kGate2 = 16.0;         // squared Mahalanobis distance (4 sigma)
constexpr double kMaxSizeStep = 2.2;    // a blob that grows or shrinks more is another thing
// A blob this much shorter than the hull was, its axis within kCutAxis of
// the hull's and one of its ends within kCutEnd of the hull's length of
// where that end is expected, is the part of the hull a crest leaves in view.
constexpr double kCutLength = 0.75;
constexpr double kCutAxis = 0.15;  // rad
constexpr double kCutEnd = 0.25;
// The remembered length follows a hull that gets shorter by this much a
// frame at most (drawing away, turning), so a sudden cut stands out.
constexpr double kWholeShrink = 0.9;
// A crest moves along the hull as it passes, so the part in view changes
// its length: a hull that stays cut to the same length (within kCutSteady)
// for kCutSteadyNs is the hull as it is now, and the remembered length was
// wrong (the hull and a red thing it touched were one blob; a turn the axis
// test missed).
constexpr double kCutSteady = 0.1;
constexpr int64_t kCutSteadyNs = 300'000'000;
// A blob of this much more area than the hull on its own (once so, of
// kApart) is the hull and something it touches (joined_centre()), for
// kJoinHoldNs at most.
constexpr double kOversize = 1.3, kApart = 1.1;
constexpr int64_t kJoinHoldNs = 3'000'000'000;
constexpr int kConfirmHits = 3;         // a hypothesis seen this often becomes a candidate track
constexpr int kDecideHits = 10;         // ...and after this many the best one is taken anyway
constexpr double kLearnRate = 0.05;     // hue model adaptation per confirmed frame
constexpr double kMinFit = 0.35;        // a tracked blob has at least this much of the boat's hues
// A hull is painted: the most saturated tenth of its strong pixels reach
// this saturation, each pixel's the lower of before and after the white
// balance (Candidate::vivid). What only just passes the strong
// pixels' floor (kPaintSaturation, 80) is a tint the balance brings out of
// sand, skin, beige canvas or a cloud, and does not become the track.
constexpr double kVividSaturation = 128.0;
constexpr int64_t kReacquireNearNs = 3'000'000'000;  // search near the lost track this long
// How far (log of the length ratio, one sigma) a blob's length may be from
// the lost boat's sizes and still be likely the boat, after a loss.
constexpr double kLostSizeSigma = 0.5;
// The track's longest length of late (HybridTracker::longest()) halves every
// this long: a hull a swell, the frame's side or a turn shrinks before it is
// lost is looked for again at any size from the last to that one.
constexpr int64_t kLongestHalfNs = 2'000'000'000;
// A track taken again while shorter than this share of that longest length
// is only a part of the boat, or not the boat (a person in a vest beside
// it): its confidence counts the shortfall as a size that does not fit.
constexpr double kShortOfLost = 0.7;
constexpr int64_t kEvictAfterNs = 100'000'000;  // a full list's hypothesis without colour this long makes room
constexpr double kAxisElongation = 1.5;  // a silhouette this elongated has an axis
constexpr double kStepScatter = 0.25;  // px: the least scatter of a step measured against the water

double distance(const cv::Point2d &a, const cv::Point2d &b) { return std::hypot(a.x - b.x, a.y - b.y); }

// How long ago (ns, 0 for a time ahead) `from` was at `t`.
int64_t since(int64_t t, int64_t from) { return std::max<int64_t>(0, t - from); }

double size_step(double a, double b) {
  return std::max(a, b) / std::max(1e-6, std::min(a, b));
}

}  // namespace

void HybridTracker::reset() {
  phase_ = Phase::Searching;
  track_.stop();
  model_.clear();
  hyps_.clear();
  misses_ = confirmed_ = 0;
  forget_motion();
  reason_ = "no boat seen yet";
  selection_result_ = SelectionResult::None;
}

void HybridTracker::forget_motion() {
  heading_.reset();
  trail_.course.clear();
  ground_velocity_.reset();
  last_heading_.reset();
  measured_ = 0;
}

void HybridTracker::discontinuity() {
  track_.forget_velocity();
  measured_ = 0;  // its velocity is measured anew
  trail_.course.clear();
  ground_velocity_.reset();
  for (auto &h : hyps_) h.motion.forget_velocity();
  background_.clear();  // nor does its step count as motion
  cut_t_.reset();       // nor is a cut before it the same cut,
  join_t_.reset();      // nor what was beside the hull still there
  beside_ = false;
}

cv::Mat HybridTracker::hull_of(const Candidate &c) const {
  // The hull's own pixels: the strong ones of the blob.
  cv::Mat hull = grown(hull_store_, c.box.size(), CV_8UC1);
  cv::compare(detector_.mask()(c.box), kStrong, hull, cv::CMP_EQ);
  cv::bitwise_and(hull, c.pixels, hull);
  return hull;
}

double HybridTracker::colour_fit(const Candidate &c) const {
  return model_.fit(detector_.hsv()(c.box), hull_of(c));
}

void HybridTracker::learn(const Candidate &c, double rate) {
  model_.learn(detector_.hsv()(c.box), hull_of(c), rate);
}

void HybridTracker::start_track(const Candidate &c, int64_t t, const std::string &why) {
  track_.start(c.centre, c.length, t);
  // Taken again, it is the boat that was lost, as long as it was of late
  // (not after a track that was not the boat, nor on a selection: the hues
  // are forgotten then).
  short_of_lost_ = phase_ == Phase::Lost && !model_.empty();
  if (short_of_lost_) {
    note_length(c.length, t);
  } else {
    longest_ = c.length;
    longest_t_ = t;
  }
  colour_t_ = t;
  dark_ = false;
  whole_length_ = c.length;
  whole_theta_ = c.theta;
  cut_t_.reset();
  own_hull(c);
  join_t_.reset();
  phase_ = Phase::Tracking;
  misses_ = 0;
  reason_ = why;
  hyps_.clear();
  check_water_ = true;
  water_wait_ = off_water_ = 0;
  restart_moved();
  forget_motion();
  heading_t_ = t;
}

Pose HybridTracker::lose(int64_t t, double len, const std::string &why) {
  phase_ = Phase::Lost;
  lost_t_ = t;
  lost_length_ = len;
  lost_longest_ = std::max(len, longest(t));
  forget_motion();
  reason_ = why;
  Pose p;
  p.state = State::Lost;
  return p;
}

double HybridTracker::longest(int64_t t) const {
  return longest_ * std::exp2(-double(since(t, longest_t_)) / double(kLongestHalfNs));
}

void HybridTracker::note_length(double len, int64_t t) {
  longest_ = std::max(len, longest(t));
  longest_t_ = t;
}

double HybridTracker::shortfall(double len, int64_t t) {
  if (!short_of_lost_) return 1.0;
  const double r = len / std::max(1e-6, longest(t));
  if (r < kShortOfLost) return r;
  short_of_lost_ = false;
  return 1.0;
}

double HybridTracker::off_lost_size(double len) const {
  if (len < lost_length_) return lost_length_ / std::max(1e-6, len);
  return len > lost_longest_ ? len / std::max(1e-6, lost_longest_) : 1.0;
}

bool HybridTracker::takeable(const FrameView &frame, const Candidate &c) {
  return c.vivid >= kVividSaturation && detector_.surround(frame, c, true).open_water();
}

void HybridTracker::restart_moved() {
  against_ = cv::Point2d();
  steps_ = 0;
  last_step_ = cv::Point2d();
  changes_sq_ = 0.0;
  background_.clear();
  moved_ = 0.0;
}

double HybridTracker::moved(const FrameView &frame, const Candidate &c) {
  // Boat lengths travelled over the water since the track started, one and
  // a half of which prove it: its steps from frame to frame less the shift
  // of the picture around it. A flying drone moves a roof on the shore or a
  // buoy across the picture, but not against the trees, the wall or the
  // water beside it; a drone that follows the boat keeps the boat still in
  // the picture while the water streams past it. Where the surroundings
  // cannot be followed (flat water) or do not move as one (ripples,
  // glitter), a step counts as it is in the picture.
  if (moved_ < 1.0) {
    const std::optional<cv::Point2d> before = background_.last_centre();
    const std::optional<cv::Point2d> around = background_.step(frame, c.centre, c.length);
    if (before) {
      const cv::Point2d step = c.centre - *before - around.value_or(cv::Point2d());
      if (steps_ > 0) changes_sq_ += (step - last_step_).dot(step - last_step_);
      against_ += step;
      last_step_ = step;
      steps_++;
    }
  }
  // A still buoy's steps against the water are not zero but scatter (its
  // centre and the ring's shift are measured to a fraction of a pixel) and
  // add up like a random walk, by the square root of their number; a boat's
  // add up by their number. What the scatter could have added, twice its
  // standard deviation, proves nothing. The scatter comes from the changes
  // from one step to the next, half of whose mean square it is: a boat that
  // speeds up or turns changes its steps slowly and does not count.
  double walk = 0.0;
  if (steps_ > 0) {
    const double scatter2 =
        std::max(kStepScatter * kStepScatter, steps_ > 1 ? 0.5 * changes_sq_ / (steps_ - 1) : 0.0);
    walk = 2.0 * std::sqrt(scatter2 * steps_);
  }
  const double scale = 1.5 * std::max(2.0, c.length);
  const double travelled = std::max(0.0, std::hypot(against_.x, against_.y) - walk);
  moved_ = std::min(1.0, std::max(moved_, travelled / scale));
  return moved_;
}

void HybridTracker::extend(Trail &trail, const cv::Point2d &centre, int64_t t) const {
  // Over the water when the drone's position is known, on the water
  // relative to the nadir point when the camera is, else in the picture.
  Space space = Space::Image;
  std::optional<cv::Point2d> g;
  if (camera_) g = camera_->to_ground(centre, kHullMiddle);
  if (g) space = camera_->position() ? Space::Water : Space::Ground;
  if (space != trail.space) {
    trail.course.clear();
    trail.space = space;
  }
  if (space == Space::Water) {
    if (trail.course.empty()) trail.origin = *camera_->position();
    if (const std::optional<cv::Point2d> ne = camera_->north_east(*g, trail.origin)) trail.course.add(*ne, t);
  } else {
    trail.course.add(g ? *g : centre, t);
  }
}

void HybridTracker::add_motion(Pose &p, const HeadingCues *cues, const cv::Point2d *measured,
                              int64_t t) {
  // Velocity once the filter has measured it; the heading from the cues of a
  // measured blob (a coasting frame keeps the last one).
  if (cues) measured_++;
  if (measured_ > kVelocityFrames) {
    const cv::Point2d v = track_.velocity();
    p.vx = v.x;
    p.vy = v.y;
  }
  if (cues) {
    HeadingCues c = *cues;
    if (measured) extend(trail_, *measured, t);
    ground_velocity_.reset();
    const Space space = trail_.space;
    if (const std::optional<Course::Velocity> v = trail_.course.velocity()) {
      if (space != Space::Image && camera_)
        ground_velocity_ = space == Space::Water ? camera_->from_north_east(v->v) : v->v;
      if (space == Space::Image) {
        c.velocity = v->v;
        c.velocity_sigma = v->sigma;
      } else if (const std::optional<cv::Matx22d> j = ground_velocity_ && measured
                                                          ? camera_->jacobian(*measured, kHullMiddle)
                                                          : std::nullopt) {
        // Back into the picture (px/s), where the filter's thresholds are.
        const cv::Point2d vg = *ground_velocity_;
        const cv::Matx22d inv = j->inv();
        const cv::Vec2d vi = inv * cv::Vec2d(vg.x, vg.y);
        cv::Mat w;
        cv::SVD::compute(cv::Mat(inv), w, cv::SVD::NO_UV);
        if (std::isfinite(vi[0]) && std::isfinite(vi[1])) {
          c.velocity = cv::Point2d(vi[0], vi[1]);
          c.velocity_sigma = v->sigma * w.at<double>(0);
        }
      }
    }
    last_heading_ = heading_.update(c, double(t - heading_t_) * 1e-9);
    heading_t_ = t;
  }
  p.heading = last_heading_;
}

Pose HybridTracker::report(const Candidate &c, const Evidence &e, const Settings &s, int64_t t) {
  Pose p;
  p.state = State::Tracking;
  p.x = c.centre.x;
  p.y = c.centre.y;
  std::optional<AxisFit> axis = fit_axis(outline_of(c), s.orientation);
  if (axis) {
    p.theta = axis->theta;
    p.width = axis->length;
    p.height = axis->breadth;
  } else {
    p.theta = c.theta;
    p.width = c.length;
    p.height = c.breadth;
  }
  p.confidence = confidence(e);
  cv::Mat value = grown(value_store_, c.box.size(), CV_8UC1);
  cv::extractChannel(detector_.hsv()(c.box), value, 2);
  HeadingCues cues;
  cues.axis = p.theta;
  cues.length = p.width;
  cues.elongation = p.width / std::max(1e-6, p.height);
  cues.hull = hull_cue(c.pixels, value, c.box, c.dark, c.centre, p.theta);
  add_motion(p, &cues, &c.centre, t);
  last_theta_ = p.theta;
  last_width_ = p.width;
  last_height_ = p.height;
  last_conf_ = p.confidence;
  dark_ = false;
  return p;
}

std::optional<cv::Point2d> HybridTracker::whole_centre(const Candidate &c, const cv::Point2d &predicted,
                                                       int64_t t) {
  // How far the blob's axis turned from the hull's.
  const double turned = std::fabs(fold_axis(c.theta - whole_theta_));
  // A blob at the frame's side is cut by the frame, not by the water.
  const cv::Rect inner(2, 2, frame_.width - 4, frame_.height - 4);
  const double whole = whole_length_;
  bool held = false;
  if ((c.box & inner) == c.box && whole > 12.0 && c.length < kCutLength * whole &&
      turned < kCutAxis) {
    const cv::Point2d u(std::cos(c.theta), std::sin(c.theta));
    double nearest = HUGE_VAL;
    cv::Point2d centre;
    for (const double side : {1.0, -1.0}) {
      const cv::Point2d end = c.centre + u * (0.5 * side * c.length);
      const double d = distance(end, predicted + u * (0.5 * side * whole));
      if (d < nearest) {
        nearest = d;
        centre = end - u * (0.5 * side * whole);
      }
    }
    if (nearest < kCutEnd * whole) {
      if (!cut_t_) {
        cut_t_ = t;
        cut_shortest_ = cut_longest_ = c.length;
      }
      cut_shortest_ = std::min(cut_shortest_, c.length);
      cut_longest_ = std::max(cut_longest_, c.length);
      if (since(t, *cut_t_) < kCutSteadyNs || cut_longest_ - cut_shortest_ > kCutSteady * cut_longest_)
        return centre;
      held = true;
    }
  }
  cut_t_.reset();
  // A hull seen whole, or turned, or cut steadily: its axis now, and after
  // a turn or such a cut its length.
  const bool anew = held || turned >= kCutAxis;
  whole_length_ = anew ? c.length : std::max(c.length, kWholeShrink * whole_length_);
  if (c.length >= kWholeShrink * whole_length_ || anew) whole_theta_ = c.theta;
  return std::nullopt;
}

void HybridTracker::own_hull(const Candidate &c, const std::vector<Candidate> *others) {
  // What may join it: another red thing about to touch it.
  beside_ = false;
  if (others)
    for (const Candidate &o : *others)
      if (&o != &c && distance(o.centre, c.centre) <= 0.5 * (c.length + o.length) + 6.0) beside_ = true;
  // (In a store kept from frame to frame: no allocation while the hull's
  // box stays within it.)
  own_mask_ = grown(own_store_, c.pixels.size(), CV_8UC1);
  c.pixels.copyTo(own_mask_);
  own_templ_.release();  // joined_centre() makes it again from this blob
  own_centre_ = c.centre - cv::Point2d(c.box.tl());
  own_area_ = c.area;
  own_outline_ = 0.5 * CV_PI * (c.length + c.breadth);
}

std::optional<cv::Point2d> HybridTracker::joined_centre(const Candidate &c, const cv::Point2d &at, int64_t t,
                                                        bool &larger) {
  larger = false;
  if (own_area_ <= 0.0 || own_mask_.empty() || !beside_) return std::nullopt;
  // (A small hull's area changes from frame to frame by about its outline:
  // the margin is half as much again at least.)
  const double beyond = std::max((join_t_ ? kApart : kOversize) * own_area_, own_area_ + 1.5 * own_outline_);
  if (c.area <= beyond) {
    join_t_.reset();
    return std::nullopt;
  }
  if (!join_t_) join_t_ = t;
  if (since(t, *join_t_) > kJoinHoldNs) return std::nullopt;  // the hull as it is now
  larger = true;
  // The hull's blob as last seen on its own laid where it covers most of
  // this one, its centre within reach of the prediction: what the blob
  // holds beyond it does not move it. Only the placements within reach are
  // worked out: the part of the frame they cover, the blob's pixels in it.
  const int pw = own_mask_.cols, ph = own_mask_.rows;
  const double reach = 2.0 + 3.0 * track_.position_sigma();
  // A placement is the template's corner (frame pixels); its centre is the
  // corner and own_centre_.
  const cv::Point2d lo = at - own_centre_ - cv::Point2d(reach, reach);
  const cv::Point corner(int(std::floor(lo.x)), int(std::floor(lo.y)));
  const int span = int(std::ceil(2.0 * reach)) + 2;
  const cv::Rect area(corner.x, corner.y, span + pw - 1, span + ph - 1);
  const cv::Rect both = area & c.box;
  if (both.empty()) return std::nullopt;
  cv::Mat image = grown(join_image_, area.size(), CV_32F);
  image.setTo(0);
  c.pixels(both - c.box.tl()).convertTo(image(both - area.tl()), CV_32F, 1.0 / 255);
  // The hull's blob in floats, made once for the frames of a join (own_hull()
  // is not called while the blob is larger).
  if (own_templ_.size() != own_mask_.size()) own_mask_.convertTo(own_templ_, CV_32F, 1.0 / 255);
  cv::matchTemplate(image, own_templ_, join_score_, cv::TM_CCORR);  // score(y, x): the pixels covered
  const cv::Mat &score = join_score_;
  double best = -1.0, cover = 0.0;
  cv::Point2d centre;
  for (int y = 0; y < score.rows; ++y) {
    const float *row = score.ptr<float>(y);
    for (int x = 0; x < score.cols; ++x) {
      const cv::Point2d q = cv::Point2d(corner.x + x, corner.y + y) + own_centre_;
      const double d = distance(q, at);
      if (d > reach) continue;
      const double v = row[x] - 1e-3 * d;  // of equal cover, the nearest
      if (v > best) {
        best = v;
        cover = row[x];
        centre = q;
      }
    }
  }
  // Laid nowhere it covers half of itself, it says nothing.
  if (cover < 0.5 * own_area_) return std::nullopt;
  return centre;
}

Pose HybridTracker::coast(const Settings &) {
  // No confirmation in this frame: the prediction stands, and says so in its
  // confidence, which falls with every frame without the boat.
  Pose p;
  p.state = State::Tracking;
  const cv::Point2d at = track_.position();
  p.x = at.x;
  p.y = at.y;
  p.theta = last_theta_;
  p.width = last_width_;
  p.height = last_height_;
  p.confidence = std::min(0.45, last_conf_) * std::pow(0.7, misses_);
  if (dark_) p.confidence *= dark_decay(track_.time());
  add_motion(p, nullptr, nullptr, track_.time());
  return p;
}

double HybridTracker::dark_decay(int64_t t) const {
  return std::exp2(-double(since(t, colour_t_)) * 1e-9 / 2.0);
}

Pose HybridTracker::dark(const Silhouette &sil, int64_t t) {
  // Seen, but only as a dark shape: where it is, and a confidence below 0.5
  // that halves every 2 s without the hull's colour.
  Pose p;
  p.state = State::Tracking;
  p.x = sil.centre.x;
  p.y = sil.centre.y;
  // A blob about as broad as it is long has no axis to speak of: the
  // hull's last one stands.
  if (sil.length >= kAxisElongation * sil.breadth) last_theta_ = sil.theta;
  p.theta = last_theta_;
  p.width = last_width_ = sil.length;
  p.height = last_height_ = sil.breadth;
  p.confidence = std::min(0.45, last_conf_) * dark_decay(t);
  dark_ = true;
  add_motion(p, nullptr, nullptr, t);
  return p;
}

const Candidate *HybridTracker::match_selection(const std::vector<Candidate> &cands,
                                                const cv::Rect &r) const {
  // Inside the box: the blob that fills most of it. Else the nearest one, not
  // farther from the box than its own size (a click is a 1x1 box).
  const Candidate *best = nullptr;
  double best_overlap = 0.0;
  for (const Candidate &c : cands) {
    const double overlap = (c.box & r).area();
    if (overlap > best_overlap) {
      best_overlap = overlap;
      best = &c;
    }
  }
  if (best) return best;
  const cv::Point2d centre(r.x + r.width / 2.0, r.y + r.height / 2.0);
  const double reach = std::max(12.0, 0.5 * std::hypot(r.width, r.height));
  double best_d = HUGE_VAL;
  for (const Candidate &c : cands) {
    const double dx = std::max({0.0, r.x - (c.box.x + c.box.width - 1.0), c.box.x - (r.x + r.width - 1.0)});
    const double dy = std::max({0.0, r.y - (c.box.y + c.box.height - 1.0), c.box.y - (r.y + r.height - 1.0)});
    const double to_centre = distance(c.centre, centre);
    if (std::hypot(dx, dy) <= reach && to_centre < best_d) {
      best_d = to_centre;
      best = &c;
    }
  }
  return best;
}

double HybridTracker::reach_of(const Hypothesis &h) {
  return std::max({4.0, 3.0 * h.motion.position_sigma(), 0.8 * h.length});
}

void HybridTracker::update_hypotheses(const FrameView &frame, const std::vector<Candidate> &cands,
                                      int64_t t) {
  for (auto &h : hyps_) {
    h.motion.predict(t);
    h.updated = false;
  }
  constexpr size_t kMaxHypotheses = 64;
  for (const Candidate &c : cands) {
    if (c.strong < kMinSeedArea) continue;
    Hypothesis *best = nullptr;
    double best_d = HUGE_VAL;
    for (auto &h : hyps_) {
      if (h.updated) continue;
      const cv::Point2d p = h.motion.position();
      const double d = distance(c.centre, p);
      if (d <= reach_of(h) && size_step(c.length, h.length) <= kMaxSizeStep && d < best_d) {
        best_d = d;
        best = &h;
      }
    }
    if (best) {
      best->motion.correct(c.centre, c.length);
      extend(best->trail, c.centre, t);
      best->hits++;
      best->coloured++;
      best->appearance += (c.appearance - best->appearance) / best->coloured;
      best->length = c.length;
      best->colour_t = t;
      best->updated = true;
    } else {
      if (hyps_.size() >= kMaxHypotheses) {
        // Full: the one longest without its colour (carried by its
        // silhouette, or missed) makes room, if it has missed it since the
        // last frame or longer; else the candidate starts none.
        auto oldest = hyps_.end();
        for (auto it = hyps_.begin(); it != hyps_.end(); ++it)
          if (!it->updated && (oldest == hyps_.end() || it->colour_t < oldest->colour_t)) oldest = it;
        if (oldest == hyps_.end() || since(t, oldest->colour_t) < kEvictAfterNs) continue;
        hyps_.erase(oldest);
      }
      Hypothesis h;
      h.motion.start(c.centre, c.length, t);
      h.hits = h.coloured = 1;
      h.colour_t = t;
      h.appearance = c.appearance;
      h.first = c.centre;
      h.first_t = t;
      h.length = c.length;
      h.updated = true;
      extend(h.trail, c.centre, t);
      hyps_.push_back(std::move(h));
    }
  }
  // One the candidates did not continue may still be there without its
  // colour: its silhouette where it is expected is seen as a hit, for
  // kDarkHypothesisNs after its colour, but the frame it is taken in must
  // show its colour (choose_hypothesis()).
  for (auto &h : hyps_) {
    if (h.updated) continue;
    const cv::Point2d p = h.motion.position();
    std::optional<Silhouette> sil;
    if (since(t, h.colour_t) <= kDarkHypothesisNs) sil = silhouette_.find(frame, p, h.length);
    if (sil && distance(sil->centre, p) <= reach_of(h)) {
      h.motion.correct(sil->centre, h.length);
      extend(h.trail, sil->centre, t);
      h.hits++;
    } else {
      h.misses++;
    }
  }
  hyps_.erase(std::remove_if(hyps_.begin(), hyps_.end(),
                             [](const Hypothesis &h) { return h.misses > 3 || h.misses > h.hits; }),
              hyps_.end());
}

const Candidate *HybridTracker::choose_hypothesis(const FrameView &frame,
                                                  const std::vector<Candidate> &cands, int64_t t) {
  // Score the hypotheses confirmed in this frame: how boat-like they look,
  // and whether they move (a buoy or a roof doesn't). After a loss, also whether they have
  // the lost boat's colours and, for a while, its size. None is taken that
  // has no water around it (a roof on the shore, a red thing on a quay or
  // on another boat; surround.h).
  const bool after_loss = phase_ == Phase::Lost && !model_.empty();
  const double since_loss = double(t - lost_t_) * 1e-9;
  const Hypothesis *best = nullptr;
  const Candidate *best_c = nullptr;
  double best_score = -1.0, second = -1.0;
  for (const auto &h : hyps_) {
    if (!h.updated || h.hits < kConfirmHits || h.hits < 2 * h.misses) continue;
    // Its candidate in this frame: the one it was just corrected with.
    const cv::Point2d p = h.motion.position();
    const Candidate *c = nullptr;
    double d = HUGE_VAL;
    for (const Candidate &k : cands) {
      const double e = distance(k.centre, p);
      if (e < d) {
        d = e;
        c = &k;
      }
    }
    if (!c) continue;
    const double elapsed = std::max(1e-3, double(t - h.first_t) * 1e-9);
    const cv::Point2d moved = h.motion.position() - h.first;
    const double speed = std::hypot(moved.x, moved.y) / (std::max(2.0, h.length) * elapsed);
    const double motion = std::min(1.0, speed / 0.5);  // boat lengths per second
    // A few pixels are weak evidence, a hundred are not: a speck of red
    // clutter that moves must not beat a whole hull that holds still.
    const double evidence = 1.0 - std::exp(-c->strong / 30.0);
    double score = h.appearance * evidence * (0.5 + 0.5 * motion);
    if (after_loss) {
      const double fit = colour_fit(*c);
      if (fit < 0.5) continue;
      score *= fit;
      if (since_loss < 10.0 && track_.started()) {
        const double lr = std::log(off_lost_size(c->length));
        score *= std::exp(-lr * lr / (2 * kLostSizeSigma * kLostSizeSigma));
      }
    }
    if (!takeable(frame, *c)) continue;
    if (score > best_score) {
      second = best_score;
      best_score = score;
      best = &h;
      best_c = c;
    } else if (score > second) {
      second = score;
    }
  }
  if (!best || best_score < 0.05) return nullptr;
  if (second > 0 && best_score < 1.3 * second && best->hits < kDecideHits) return nullptr;
  confirmed_ = best->hits;
  chosen_trail_ = best->trail;
  return best_c;
}

bool HybridTracker::near_lost_track(const Candidate &c) const {
  if (!track_.started()) return false;
  const cv::Point2d p = track_.position();
  // The part of a hull in view when it was lost lies within half the rest
  // of it from the whole hull's centre.
  const double reach = std::max(3.0 * track_.position_sigma(),
                                1.5 * lost_length_ + 0.5 * (lost_longest_ - lost_length_));
  return distance(c.centre, p) <= reach && off_lost_size(c.length) <= kMaxSizeStep;
}

std::optional<cv::Point2d> HybridTracker::ground_velocity() const {
  if (phase_ != Phase::Tracking) return std::nullopt;
  return ground_velocity_;
}

Pose HybridTracker::step(const cv::Mat &bgr, int64_t t, const Settings &s,
                         const std::optional<cv::Rect> &selection, const GroundCamera *camera) {
  CV_Assert(bgr.type() == CV_8UC3);
  FrameView v;
  v.format = PixelFormat::BGR;
  v.width = bgr.cols;
  v.height = bgr.rows;
  v.planes[0] = bgr;
  return step(v, t, s, selection, camera);
}

Pose HybridTracker::step(const FrameView &frame, int64_t t, const Settings &s,
                         const std::optional<cv::Rect> &selection, const GroundCamera *camera) {
  // Held for the calls below; never past this step.
  struct Hold {
    const GroundCamera *&slot;
    ~Hold() { slot = nullptr; }
  } hold{camera_};
  camera_ = camera;
  const cv::Size size(frame.width, frame.height);
  if (frame_ != size) {
    reset();
    frame_ = size;
  }
  selection_result_ = SelectionResult::None;
  // While tracking, only where the gate below can take a blob from: every
  // blob whose core touches the gate widened as below.
  std::optional<cv::Rect> near;
  const bool predicted = phase_ == Phase::Tracking && !selection;
  if (predicted) {
    track_.predict(t);
    const cv::Point2d at = track_.position();
    const double len = track_.length();
    // A gated blob is at most kMaxSizeStep times the predicted length, and
    // its centre lies within a quarter of its size of its core (the hull
    // grows that far around it): its core reaches into this window.
    const double reach = std::max(std::sqrt(kGate2) * track_.position_sigma(), std::max(4.0, len)) +
                         0.25 * kMaxSizeStep * len + 4.0;
    near = cv::Rect(int(std::floor(at.x - reach)), int(std::floor(at.y - reach)),
                    int(std::ceil(2 * reach)) + 1, int(std::ceil(2 * reach)) + 1);
  }
  // A close boat is looked for at a reduced resolution, where it is still
  // long (detection.h): its length, not the frame's size, sets the cost.
  const double looked_for = predicted && !exhaustive_ ? track_.length() : 0.0;
  const std::vector<Candidate> &cands =
      detector_.detect(frame, s, kMinArea, near, exhaustive_ || selection.has_value(), looked_for);
  if (selection) {
    if (const Candidate *c = match_selection(cands, *selection)) {
      model_.clear();
      start_track(*c, t, "selection");
      check_water_ = false;
      learn(*c, 1.0);
      confirmed_ = kConfirmHits;  // the user confirmed it
      moved_ = 1.0;
      selection_result_ = SelectionResult::Taken;
      Evidence e;
      e.colour = 1.0;
      e.appearance = std::max(0.5, c->appearance);
      e.confirmed = confirmed_;
      return report(*c, e, s, t);
    }
    selection_result_ = SelectionResult::NothingThere;
  }

  if (phase_ == Phase::Tracking) {
    if (!predicted) track_.predict(t);
    const cv::Point2d at = track_.position();
    const double len = track_.length();
    const double longest = max_boat_length(frame_);
    const Candidate *best = nullptr;
    double best_cost = HUGE_VAL, second_cost = HUGE_VAL;
    int gated = 0;
    Evidence best_e;
    for (const Candidate &c : cands) {
      if (c.length > longest) continue;
      const double d2 = track_.distance2(c.centre);
      const double d = distance(c.centre, at);
      const double step = size_step(c.length, len);
      if ((d2 > kGate2 && d > std::max(4.0, len)) || step > kMaxSizeStep) continue;
      Evidence e;
      e.colour = model_.empty() ? c.appearance : colour_fit(c);
      if (!model_.empty() && e.colour < kMinFit) continue;  // not the boat's colours
      e.appearance = c.appearance;
      e.distance2 = std::min(d2, kGate2);
      e.size_ratio = c.length / std::max(1e-6, len);
      const double lr = std::log(step);
      const double cost = e.distance2 + 8.0 * lr * lr + 4.0 * (1.0 - e.colour) + 2.0 * (1.0 - c.appearance);
      ++gated;
      if (cost < best_cost) {
        second_cost = best_cost;
        best_cost = cost;
        best = &c;
        best_e = e;
      } else if (cost < second_cost) {
        second_cost = cost;
      }
    }
    if (best && check_water_ && ++water_wait_ >= kWaterEvery) {
      water_wait_ = 0;
      off_water_ = detector_.surround(frame, *best, false).on_water() ? 0 : off_water_ + 1;
      if (off_water_ >= kOffWaterLooks) {
        // Not the boat after all (a roof, a red thing on a quay): what was
        // learned from it must not stand in the way of the boat, so the
        // search after it starts afresh, with no colours and no size.
        model_.clear();
        return lose(t, len, "lost: no water around it in " + std::to_string(kOffWaterLooks) +
                                " looks, " + std::to_string(kWaterEvery) + " frames apart");
      }
    }
    if (best) {
      // A hull joined with a red thing it touches: the boat's centre is the
      // hull's, at its remembered length. A hull a crest cuts: the boat's
      // centre is the whole hull's, not the part in view; the gate goes on
      // with the part's length, so that what is left of it in the next frame
      // is still taken.
      bool larger = false;
      const std::optional<cv::Point2d> joined = joined_centre(*best, at, t, larger);
      std::optional<cv::Point2d> whole = joined;
      if (!larger) {
        const double was = whole_length_;
        whole = whole_centre(*best, at, t);
        if (!whole && best->length >= kWholeShrink * was) own_hull(*best, &cands);  // seen whole
      } else {
        cut_t_.reset();  // a cut is steady only over frames that show it
      }
      // (The hull's own length when it touches another red thing.)
      const double hull_length = larger ? whole_length_ : best->length;
      track_.correct(whole ? *whole : best->centre, hull_length);
      note_length(track_.length(), t);
      misses_ = 0;
      colour_t_ = t;
      confirmed_++;
      best_e.confirmed = confirmed_;
      best_e.ambiguous = second_cost < best_cost + 2.0;
      best_e.rivals = gated - 1;
      // Motion counts only along a consistent track: a blob that changed its
      // size this much is not surely the same one, so the proof starts over
      // (random red specks must not add up to a moving boat).
      if (size_step(best->length, len) > 1.5 || best_e.distance2 > 9.0) restart_moved();
      best_e.moved = moved(frame, *best);
      // (At the hull's own length: the blob of the hull and what it touches
      // is not the hull grown back.) The shortfall counts where it fits the
      // track's size worse than the blob does the prediction.
      const double r = shortfall(hull_length, t);
      if (std::abs(std::log(r)) > std::abs(std::log(std::max(1e-6, best_e.size_ratio)))) best_e.size_ratio = r;
      Pose p = report(*best, best_e, s, t);
      if (whole) {
        p.x = whole->x;
        p.y = whole->y;
      }
      // The hue model follows the hull while the blob fits the track, moving
      // or not: a still boat seen from all around changes its colours too.
      Evidence fits = best_e;
      fits.moved = 1.0;
      // (Not from a blob the hull makes with something it touches.)
      if (!larger && confidence(fits) >= 0.5) learn(*best, kLearnRate);
      return p;
    }
    // A cut is steady only over frames that show it (whole_centre()).
    cut_t_.reset();
    // No hull colour in the gate: the hull's silhouette where the track
    // expects it carries the track (a low sun behind it, a codec that
    // dropped a small hull's chroma), for a while.
    // Not where the hull reaches the frame's side: there its own
    // silhouette is cut, and what is beside it is not the boat.
    const bool inside = at.x - 0.5 * len >= 0 && at.y - 0.5 * len >= 0 &&
                        at.x + 0.5 * len <= frame_.width - 1 && at.y + 0.5 * len <= frame_.height - 1;
    if (inside && since(t, colour_t_) <= kDarkHoldNs) {
      const std::optional<Silhouette> sil = silhouette_.find(frame, at, len);
      if (sil && track_.distance2(sil->centre) <= kGate2) {
        // The hull's length stays the colour's: the silhouette may be
        // longer, and the colour must still fit the gate when it is back.
        track_.correct(sil->centre, len);
        misses_ = 0;
        confirmed_ = 0;
        return dark(*sil, t);
      }
    }
    misses_++;
    confirmed_ = 0;
    // A prediction that leaves the picture is not coasted: the boat left.
    const bool outside = at.x < 0 || at.y < 0 || at.x > frame_.width - 1 || at.y > frame_.height - 1;
    if (outside || misses_ >= kMaxMisses)
      return lose(t, len, outside ? "lost: left the frame"
                                  : "lost: not confirmed for " + std::to_string(misses_) + " frames");
    return coast(s);
  }

  // Searching, or lost: near where the boat was first, then the whole frame.
  if (phase_ == Phase::Lost) track_.predict(t);
  if (phase_ == Phase::Lost && t - lost_t_ <= kReacquireNearNs && !model_.empty()) {
    // Of the blobs there with the boat's hues, the likeliest by where it is
    // (the prediction) and how long (the boat's longest of late): not the
    // first one found, nor only the nearest (a person nearer than a boat
    // that comes back whole beside it).
    const Candidate *near = nullptr;
    double near_cost = HUGE_VAL, near_fit = 0.0;
    for (const Candidate &c : cands) {
      if (!near_lost_track(c)) continue;
      const double lr = std::log(std::max(1e-6, c.length) / std::max(1e-6, lost_longest_));
      const double cost = 0.5 * track_.distance2(c.centre) + lr * lr / (2 * kLostSizeSigma * kLostSizeSigma);
      if (cost >= near_cost) continue;
      const double fit = colour_fit(c);
      if (fit < 0.5 || c.appearance < 0.2) continue;
      if (!takeable(frame, c)) continue;
      near = &c;
      near_cost = cost;
      near_fit = fit;
    }
    if (near) {
      const double was_moved = moved_;
      start_track(*near, t, "re-acquired near the prediction");
      moved_ = was_moved;
      confirmed_ = 1;
      Evidence e;
      e.colour = near_fit;
      e.appearance = near->appearance;
      e.confirmed = confirmed_;
      e.moved = moved_;
      e.size_ratio = shortfall(near->length, t);
      return report(*near, e, s, t);
    }
  }
  update_hypotheses(frame, cands, t);
  if (const Candidate *c = choose_hypothesis(frame, cands, t)) {
    const bool again = phase_ == Phase::Lost;
    const int hits = confirmed_;
    start_track(*c, t, again ? "re-acquired" : "acquired");
    trail_ = chosen_trail_;  // the course the hypothesis measured goes on
    if (!again || model_.empty()) {
      model_.clear();
      learn(*c, 1.0);
    }
    confirmed_ = hits;
    Evidence e;
    e.colour = again ? colour_fit(*c) : c->appearance;
    e.appearance = c->appearance;
    e.confirmed = confirmed_;
    e.moved = moved(frame, *c);
    e.size_ratio = shortfall(c->length, t);
    return report(*c, e, s, t);
  }
  Pose p;
  p.state = phase_ == Phase::Lost ? State::Lost : State::Searching;
  return p;
}

}  // namespace usvpose
