// The hybrid algorithm: finds the boat by itself from the colour prior, holds
// it with a motion model, says how sure it is, and finds it again after a
// loss. It composes the stages of detection.h, motion.h and confidence.h and
// owns the per-stream state and the scratch pictures.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "camera.h"
#include "confidence.h"
#include "detection.h"
#include "flow.h"
#include "heading.h"
#include "motion.h"
#include "pose.h"
#include "settings.h"
#include "silhouette.h"

namespace usvpose {

// What a selection (a drag or a click) led to.
enum class SelectionResult { None, Taken, NothingThere };

class HybridTracker {
 public:
  // One frame (BGR) taken at `t` (ns). `selection`, when given, is a hint
  // where the boat is. Returns the pose; `reason()` says why the state is what
  // it is.
  // With `camera` (the frame's, when known), the course the heading is
  // judged by is measured on the water, relative to the camera's nadir
  // point, so that the camera's own tilting, rolling and climbing do not
  // count as the boat's motion.
  Pose step(const FrameView &frame, int64_t t, const Settings &s,
            const std::optional<cv::Rect> &selection, const GroundCamera *camera = nullptr);
  // The same on a BGR picture.
  Pose step(const cv::Mat &bgr, int64_t t, const Settings &s, const std::optional<cv::Rect> &selection,
            const GroundCamera *camera = nullptr);
  // The boat's velocity on the water (m/s, ground frame: forward, right),
  // when the course was measured there: over the water when the drone's
  // position and heading are known, else relative to the nadir point.
  std::optional<cv::Point2d> ground_velocity() const;

  // Per-stream state: the track, the hypotheses, the hue model.
  void reset();
  // The next frame does not follow on from the last (DISCONT): keep where
  // the boat was, forget how it moved.
  void discontinuity();

  const std::string &reason() const { return reason_; }
  SelectionResult last_selection() const { return selection_result_; }
  // Pixels of the hull colour in the last frame (CV_8UC1, frame size; 0
  // outside the windows worked out, see detector()).
  const cv::Mat &mask() const { return detector_.mask(); }
  const Detector &detector() const { return detector_; }
  // Work out every pixel of every frame (the reference the windows are
  // tested against; slower, same results).
  void set_exhaustive(bool on) { exhaustive_ = on; }
  // Whether a close boat is looked for at the frame's own resolution rather
  // than a reduced one (Detector::set_full_resolution; on: the reference
  // the reduced one is tested against).
  void set_full_resolution(bool on) { detector_.set_full_resolution(on); }
  // Hypotheses being followed while searching (for tests and the docs).
  size_t hypotheses() const { return hyps_.size(); }
  // Consecutive confirmed frames after which the track's velocity is
  // reported (the filter has measured it by then).
  static constexpr int kVelocityFrames = 5;

  // Frames without confirmation after which a track is lost.
  static constexpr int kMaxMisses = 5;
  // While tracking, the surround (surround.h) is looked at every this many
  // frames; a track with no water around it this many looks in a row is lost.
  static constexpr int kWaterEvery = 5;
  static constexpr int kOffWaterLooks = 2;
  // How long a track is carried by the hull's silhouette alone (tracking,
  // at a confidence below 0.5) after its colour was last seen.
  static constexpr int64_t kDarkHoldNs = 5'000'000'000;
  // ...and a hypothesis, for this long.
  static constexpr int64_t kDarkHypothesisNs = 1'000'000'000;

 private:
  // Where a course is measured: in the picture (px), on the water relative
  // to the nadir point (m), or over the water (north, east m from `origin`,
  // the drone's first position).
  enum class Space { Image, Ground, Water };
  struct Trail {
    Course course;
    Space space = Space::Image;
    cv::Point2d origin;
  };
  // Adds a measured centre to a trail, cast with this step's camera; a change
  // of space starts the trail over.
  void extend(Trail &trail, const cv::Point2d &centre, int64_t t) const;

  struct Hypothesis {
    MotionModel motion;
    Trail trail;                 // its course so far, handed to the track it becomes
    int hits = 0, misses = 0;    // hits: frames seen, by its colour or its silhouette
    int coloured = 0;            // frames seen by its colour
    int64_t colour_t = 0;        // when it was last seen by its colour
    double appearance = 0.0;     // running mean over those
    cv::Point2d first;           // where it was first seen
    int64_t first_t = 0;
    double length = 0.0;
    bool updated = false;
  };

  Pose report(const Candidate &c, const Evidence &e, const Settings &s, int64_t t);
  // Where the whole boat's centre is when the blob `c` the track takes is
  // only part of its hull (a crest or spray hides the rest): much shorter
  // than the hull was, its axis where the hull's was, one of its ends where
  // that end of the whole hull, `predicted` at its centre, is expected.
  // Nothing when `c` is the whole hull as far as can be told; updates the
  // hull's remembered length and axis from it then.
  // `t`: this frame's time; a hull cut to the same length for kCutSteadyNs
  // is taken as it is.
  std::optional<cv::Point2d> whole_centre(const Candidate &c, const cv::Point2d &predicted, int64_t t);
  // Where the boat's centre is when the blob `c` the track takes is the
  // hull and a red thing it touches (a person in a vest it comes to, a
  // buoy): more than kOversize times the area of the hull last seen on its
  // own, with another blob beside it then; the hull's remembered blob laid
  // where it covers most of `c` near `at` (and half of itself or more).
  // `larger`: whether `c` is larger so (then it is not the hull to
  // remember), for kJoinHoldNs at most.
  std::optional<cv::Point2d> joined_centre(const Candidate &c, const cv::Point2d &at, int64_t t,
                                           bool &larger);
  // Remembers `c` as the hull on its own.
  void own_hull(const Candidate &c, const std::vector<Candidate> *others = nullptr);
  void add_motion(Pose &p, const HeadingCues *cues, const cv::Point2d *measured, int64_t t);
  Pose coast(const Settings &s);
  // The track carried by the hull's silhouette `sil` (no hull colour in the
  // gate this frame).
  Pose dark(const Silhouette &sil, int64_t t);
  // What a confidence is multiplied by at `t` for the time since the hull's
  // colour was last seen: it halves every 2 s.
  double dark_decay(int64_t t) const;
  void start_track(const Candidate &c, int64_t t, const std::string &why);
  // Whether a candidate of this frame may become the track by itself:
  // painted (Candidate::vivid) and with water on every side (surround.h).
  bool takeable(const FrameView &frame, const Candidate &c);
  // The track is lost (`len`: its length then).
  Pose lose(int64_t t, double len, const std::string &why);
  // The track's longest length of late at `t` (halving every
  // kLongestHalfNs), and a length measured at `t` added to it.
  double longest(int64_t t) const;
  void note_length(double len, int64_t t);
  // How far a length is off the lost track's sizes, from its length when it
  // was lost to its longest of late then (>= 1; 1 between them).
  double off_lost_size(double len) const;
  // A track taken again: its length over the longest of late while it is
  // below kShortOfLost of that (the size ratio its confidence counts), else
  // 1, from then on.
  double shortfall(double len, int64_t t);
  // Forgets the track's heading, course and velocity (a new track, a loss).
  void forget_motion();
  void learn(const Candidate &c, double rate);
  double colour_fit(const Candidate &c) const;
  // The hull's own pixels of a candidate of this frame (the strong ones of
  // its blob, over its box), in hull_store_ (grown()): valid until the next
  // call.
  cv::Mat hull_of(const Candidate &c) const;
  const Candidate *match_selection(const std::vector<Candidate> &cands, const cv::Rect &r) const;
  const Candidate *choose_hypothesis(const FrameView &frame, const std::vector<Candidate> &cands,
                                     int64_t t);
  // How far from where a hypothesis is expected what continues it may lie.
  static double reach_of(const Hypothesis &h);
  // `frame` is looked at for the silhouettes of the hypotheses the
  // candidates did not continue.
  void update_hypotheses(const FrameView &frame, const std::vector<Candidate> &cands, int64_t t);
  bool near_lost_track(const Candidate &c) const;
  // Updates and returns moved_ with the blob measured in `frame`.
  double moved(const FrameView &frame, const Candidate &c);
  // The proof that the track moves starts over.
  void restart_moved();

  enum class Phase { Searching, Tracking, Lost } phase_ = Phase::Searching;
  MotionModel track_;
  HueModel model_;
  std::vector<Hypothesis> hyps_;
  int misses_ = 0, confirmed_ = 0;
  // The water around the track, looked at every kWaterEvery frames; a
  // selection's track is not (the user said it is the boat).
  bool check_water_ = true;
  int water_wait_ = 0, off_water_ = 0;
  int64_t lost_t_ = 0;
  // When the track was last confirmed by hull colour: its silhouette
  // carries it for kDarkHoldNs after that.
  int64_t colour_t_ = 0;
  bool dark_ = false;  // the last measurement was a silhouette
  // How far the track moved over the water since it started, to tell
  // whether it moves: the sum of its steps from frame to frame less its
  // surroundings' shift (background_); and to tell that from the scatter of
  // the measurements, the number of steps, the last one and the sum of the
  // squared changes from one step to the next.
  cv::Point2d against_;
  int steps_ = 0;
  cv::Point2d last_step_;
  double changes_sq_ = 0.0;
  BackgroundMotion background_;  // also where the blob was last measured
  double moved_ = 0.0;  // 0..1, see Evidence::moved
  double lost_length_ = 1.0;  // the track's length when it was lost
  double lost_longest_ = 1.0;  // ...and its longest of late then (longest())
  double longest_ = 0.0;       // the longest length since longest_t_, see longest()
  int64_t longest_t_ = 0;
  bool short_of_lost_ = false;  // taken again, not yet as long as it was (shortfall())
  double last_theta_ = 0.0, last_width_ = 0.0, last_height_ = 0.0, last_conf_ = 0.0;
  // The hull's length and axis while it was seen whole (whole_centre()).
  double whole_length_ = 0.0, whole_theta_ = 0.0;
  // Since when the hull has been taken for cut in every frame, and the
  // shortest and longest part in view since (whole_centre()); a frame
  // without the hull's colour or a discontinuity ends it.
  std::optional<int64_t> cut_t_;
  double cut_shortest_ = 0.0, cut_longest_ = 0.0;
  // The hull's pixels, centre (in them) and area when last seen on its own
  // (own_hull()); since when the blob has been larger (joined_centre()).
  cv::Mat own_mask_, own_store_;
  // joined_centre()'s: that blob in floats (empty until a join needs it),
  // the placements' picture (a store, grown()) and their scores.
  cv::Mat own_templ_, join_image_, join_score_;
  cv::Point2d own_centre_;
  double own_area_ = 0.0, own_outline_ = 0.0;
  bool beside_ = false;  // another blob was about to touch it then
  std::optional<int64_t> join_t_;
  std::string reason_ = "no boat seen yet";
  SelectionResult selection_result_ = SelectionResult::None;
  cv::Size frame_;


  HeadingFilter heading_;
  Trail trail_;          // the track's course
  Trail chosen_trail_;   // the course of the hypothesis just chosen
  std::optional<cv::Point2d> ground_velocity_;  // from the course, m/s, ground frame
  const GroundCamera *camera_ = nullptr;  // during step() only
  std::optional<double> last_heading_;
  int64_t heading_t_ = 0;
  int measured_ = 0;  // frames measured since the track started or its velocity was forgotten
  Detector detector_;
  SilhouetteFinder silhouette_;
  bool exhaustive_ = false;
  cv::Mat value_store_;            // report()'s value channel (grown())
  mutable cv::Mat hull_store_;     // hull_of()'s pixels (grown())
};

}  // namespace usvpose
