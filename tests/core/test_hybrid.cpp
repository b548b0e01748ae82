// Core tests of the hybrid algorithm (src/tracker.h and its stages), one per
// mechanism, on short synthetic sequences: a red ellipse moving on textured
// water, frames 33.3 ms apart unless a test says otherwise.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "common.h"
#include "estimator.h"
#include "flow.h"
#include "motion.h"
#include "silhouette.h"
#include "surround.h"
#include "tracker.h"

using namespace usvpose;
using namespace usvpose::test;

namespace {

const cv::Size kSize(320, 240);
constexpr int64_t kDt = 33'333'333;  // ns
constexpr double kTol = 1.5;          // px, centre against the truth
const cv::Scalar kRed(30, 30, 210);   // synth::scene()'s hull colour

// The boat of frame i: semi-axes 14 x 6 (about 28 px long), moving
// (vx, vy) px per frame from (x0, y0).
synth::Ellipse boat(int i, double vx = 3.0, double vy = 1.0, double x0 = 80.3, double y0 = 110.6) {
  synth::Ellipse e;
  e.cx = x0 + vx * i;
  e.cy = y0 + vy * i;
  e.a = 14;
  e.b = 6;
  e.angle = std::atan2(vy, vx);
  return e;
}

// A close boat of frame i: semi-axes 40 x 14, moving 3 px a frame along x.
synth::Ellipse big_boat(int i) {
  synth::Ellipse e = boat(i, 3.0, 0.0, 120.3, 120.6);
  e.a = 40;
  e.b = 14;
  return e;
}

// Water of frame i (the ripples change every frame, as real water does).
cv::Mat water_frame(int i) { return synth::water(kSize, uint32_t(1000 + i)); }

cv::Mat boat_frame(int i, const synth::Ellipse &e) {
  cv::Mat f = water_frame(i);
  synth::paint_ellipse(f, e, kRed);
  return f;
}

double err(const Pose &p, const synth::Ellipse &e) { return std::hypot(p.x - e.cx, p.y - e.cy); }
double err(const Pose &p, double x, double y) { return std::hypot(p.x - x, p.y - y); }

bool starts_with(const std::string &s, const std::string &prefix) {
  return s.compare(0, prefix.size(), prefix) == 0;
}

// A frame multiplied channel by channel (B, G, R), saturating.
cv::Mat cast(const cv::Mat &bgr, const cv::Scalar &gains) {
  cv::Mat out;
  cv::multiply(bgr, gains, out, 1.0, CV_8UC3);
  return out;
}

struct Step {
  Pose pose;
  std::string reason;
  SelectionResult selection;
};

std::string describe(const std::vector<Step> &steps) {
  std::string out;
  for (size_t i = 0; i < steps.size(); ++i) {
    const Pose &p = steps[i].pose;
    char line[200];
    std::snprintf(line, sizeof line, "  %2zu %-9s (%7.2f, %7.2f) conf %.3f  %s\n", i,
                  std::string(state_name(p.state)).c_str(), p.x, p.y, p.confidence,
                  steps[i].reason.c_str());
    out += line;
  }
  return out;
}

// Runs a tracker over frames 0..n-1 made by `frame(i)`, frame i taken at
// `t(i)`.
std::vector<Step> run(HybridTracker &tr, int n, const std::function<cv::Mat(int)> &frame,
                      const std::function<int64_t(int)> &t = [](int i) { return i * kDt; },
                      const Settings &s = Settings()) {
  std::vector<Step> out;
  for (int i = 0; i < n; ++i) {
    const Pose p = tr.step(frame(i), t(i), s, std::nullopt);
    out.push_back({p, tr.reason(), tr.last_selection()});
  }
  if (std::getenv("HYBRID_VERBOSE")) std::fputs(describe(out).c_str(), stdout);
  return out;
}

// First frame at or after `from` in state `s`, or -1.
int first_in(const std::vector<Step> &steps, State s, int from = 0) {
  for (int i = from; i < int(steps.size()); ++i)
    if (steps[i].pose.state == s) return i;
  return -1;
}


cv::Point2d centre_of(const synth::Ellipse &e) { return {e.cx, e.cy}; }

// Tracking from frame `from` on by frame `within` at the latest, and from
// then on tracked in every frame, on `truth(i)`.
void expect_taken_and_held(const std::vector<Step> &steps, int within,
                           const std::function<cv::Point2d(int)> &truth, int from = 0) {
  const int got = first_in(steps, State::Tracking, from);
  ASSERT_GE(got, 0) << "never taken";
  EXPECT_LE(got, within);
  for (int i = got; i < int(steps.size()); ++i) {
    ASSERT_EQ(steps[i].pose.state, State::Tracking) << "frame " << i;
    const cv::Point2d t = truth(i);
    EXPECT_LE(err(steps[i].pose, t.x, t.y), kTol) << "frame " << i;
  }
}

// Once tracking, every frame is tracked and on big_boat(i)'s centre.
void expect_held_on_big_boat(const std::vector<Step> &steps) {
  expect_taken_and_held(steps, int(steps.size()), [](int i) { return centre_of(big_boat(i)); });
}

}  // namespace

// ---------------------------------------------------------------------------
// Acquisition without a selection

TEST(HybridAcquire, MovingBoatIsAcquiredWithinFiveFrames) {
  HybridTracker tr;
  const int n = 20;
  const auto steps = run(tr, n, [](int i) { return boat_frame(i, boat(i)); });
  SCOPED_TRACE(describe(steps));
  EXPECT_EQ(steps[0].pose.state, State::Searching);
  const int got = first_in(steps, State::Tracking);
  ASSERT_GE(got, 1);
  EXPECT_LE(got, 5);
  EXPECT_EQ(steps[got].reason, "acquired");
  // Once acquired, every frame is tracked and on the boat.
  for (int i = got; i < n; ++i) {
    ASSERT_EQ(steps[i].pose.state, State::Tracking) << "frame " << i;
    EXPECT_LE(err(steps[i].pose, boat(i)), kTol) << "frame " << i;
  }
}

TEST(HybridAcquire, DeckPatchesInsideTheHullCountAsBoat) {
  // A big boat (semi-axes 40 x 14) with a white deck patch and a black
  // cockpit toward its bow, both inside the red hull: the centre is the
  // whole boat's, not the red part's (which lies 4 px toward the stern).
  HybridTracker tr;
  const int n = 16;
  const auto steps = run(tr, n, [&](int i) {
    const synth::Ellipse e = big_boat(i);
    cv::Mat f = boat_frame(i, e);
    cv::rectangle(f, cv::Rect(int(e.cx + 8), int(e.cy - 6), 16, 12), cv::Scalar(235, 235, 235), cv::FILLED);
    cv::rectangle(f, cv::Rect(int(e.cx + 2), int(e.cy - 4), 5, 8), cv::Scalar(20, 20, 20), cv::FILLED);
    return f;
  });
  SCOPED_TRACE(describe(steps));
  expect_held_on_big_boat(steps);
}

TEST(HybridAcquire, AHullSplitByItsDeckIsOneBoat) {
  // A close boat whose white deck runs across the whole hull, with only the
  // black rub rail around it: the red falls apart into bow and stern, but
  // each one's hull reaches the other across the rail. It is one boat, with
  // the whole boat's centre, and no rival of itself (a track on one half
  // would be 20 px off).
  HybridTracker tr;
  const int n = 16;
  const auto steps = run(tr, n, [&](int i) {
    const synth::Ellipse e = big_boat(i);
    cv::Mat f = boat_frame(i, e);
    for (int y = int(e.cy) - 16; y <= int(e.cy) + 16; ++y)
      for (int x = int(e.cx) - 6; x <= int(e.cx) + 6; ++x) {
        const double u = (x - e.cx) / e.a, v = (y - e.cy) / e.b;
        const double ui = (x - e.cx) / (e.a - 3), vi = (y - e.cy) / (e.b - 3);
        if (u * u + v * v > 1.0) continue;
        f.at<cv::Vec3b>(y, x) = ui * ui + vi * vi <= 1.0 ? cv::Vec3b(235, 235, 235) : cv::Vec3b(15, 15, 15);
      }
    return f;
  });
  SCOPED_TRACE(describe(steps));
  expect_held_on_big_boat(steps);
  for (int i = first_in(steps, State::Tracking); i >= 0 && i < n; ++i)
    EXPECT_GT(steps[i].pose.width, 70.0) << "frame " << i;  // the whole 80 px hull
}

// A close boat with a motor box off its stern (big_boat(i) runs toward +x),
// `stern` px of whose hull are painted `shade`: the frame, and the whole
// boat's centre (the centroid of what is painted, hull and motor, as its
// coverage).
struct MotorBoat {
  cv::Mat frame;
  cv::Point2d centre;
};
MotorBoat motor_boat(int i, const cv::Scalar &motor, int motor_length, int stern = 0,
                     const cv::Scalar &shade = cv::Scalar()) {
  const synth::Ellipse e = big_boat(i);
  MotorBoat b{boat_frame(i, e), {}};
  cv::Mat cover(kSize, CV_8UC3, cv::Scalar(0, 0, 0));
  synth::paint_ellipse(cover, e, cv::Scalar(255, 255, 255));
  const int tip = int(std::lround(e.cx - e.a));
  if (stern > 0) {
    const cv::Rect r(tip - 1, int(e.cy - e.b) - 1, stern + 1, int(2 * e.b) + 3);
    cv::Mat hull = cv::Mat(b.frame.size(), CV_8UC3, shade);
    cv::Mat painted;
    cv::extractChannel(cover(r), painted, 0);
    hull(r).copyTo(b.frame(r), painted > 0);
  }
  const cv::Rect m(tip - motor_length, int(std::lround(e.cy)) - 5, motor_length + 2, 10);
  cv::rectangle(b.frame, m, motor, cv::FILLED);
  cv::rectangle(cover, m, cv::Scalar(255, 255, 255), cv::FILLED);
  cv::Mat w;
  cv::extractChannel(cover, w, 0);
  const cv::Moments mo = cv::moments(w);
  b.centre = {mo.m10 / mo.m00, mo.m01 / mo.m00};
  return b;
}

TEST(HybridAcquire, AGreyMotorOffTheSternIsPartOfTheBoat) {
  // The motor is darker than any of the water around the boat, but far
  // above the frame's dark level (about a third of the water's value): it
  // is darker than the water here, and part of the boat. Without it the
  // centre lies 3.5 px toward the bow.
  HybridTracker tr;
  const int n = 16;
  const auto steps = run(tr, n, [](int i) { return motor_boat(i, cv::Scalar(28, 28, 28), 12).frame; });
  SCOPED_TRACE(describe(steps));
  expect_taken_and_held(steps, n, [](int i) { return motor_boat(i, cv::Scalar(28, 28, 28), 12).centre; });
}

TEST(HybridAcquire, AMotorPastADarkSternIsPartOfTheBoat) {
  // The last 14 px of the hull are in deep shade, so the hull colour's core
  // ends there; the black motor hangs 12 px beyond. Both are the boat's,
  // though the motor's far end lies more than a quarter of the core's
  // length out from it (the centre would be 2 px toward the bow).
  HybridTracker tr;
  const int n = 16;
  const cv::Scalar black(15, 15, 15), shade(22, 22, 22);
  const auto steps = run(tr, n, [&](int i) { return motor_boat(i, black, 12, 14, shade).frame; });
  SCOPED_TRACE(describe(steps));
  expect_taken_and_held(steps, n, [&](int i) { return motor_boat(i, black, 12, 14, shade).centre; });
}

// ---------------------------------------------------------------------------
// A selection is a hint

TEST(HybridSelection, LooseBoxAroundTheBoatIsTakenAndFollowed) {
  HybridTracker tr;
  Settings s;
  const synth::Ellipse e0 = boat(0);
  // 3x the ellipse's bounding box (28 x 12 -> 84 x 36), water inside, and
  // off-centre: the box centre is 15 px right of and 6 px below the boat.
  const cv::Rect box(int(e0.cx + 15 - 42), int(e0.cy + 6 - 18), 84, 36);
  const cv::Point2d box_centre(box.x + box.width / 2.0, box.y + box.height / 2.0);
  ASSERT_GT(std::hypot(box_centre.x - e0.cx, box_centre.y - e0.cy), 10.0);

  const Pose p0 = tr.step(boat_frame(0, e0), 0, s, box);
  EXPECT_EQ(p0.state, State::Tracking);
  EXPECT_EQ(tr.reason(), "selection");
  EXPECT_EQ(tr.last_selection(), SelectionResult::Taken);
  EXPECT_LE(err(p0, e0), kTol);
  EXPECT_GT(err(p0, box_centre.x, box_centre.y), 10.0);
  EXPECT_GE(p0.confidence, 0.5) << "the user confirmed it";

  for (int i = 1; i < 15; ++i) {
    const Pose p = tr.step(boat_frame(i, boat(i)), i * kDt, s, std::nullopt);
    ASSERT_EQ(p.state, State::Tracking) << "frame " << i;
    EXPECT_LE(err(p, boat(i)), kTol) << "frame " << i;
    EXPECT_EQ(tr.last_selection(), SelectionResult::None) << "frame " << i;
  }
}

TEST(HybridSelection, ClickOnTheBoatIsTaken) {
  HybridTracker tr;
  const synth::Ellipse e0 = boat(0);
  // A click on the hull, off its centre.
  const cv::Rect click(int(e0.cx) + 6, int(e0.cy), 1, 1);
  const Pose p0 = tr.step(boat_frame(0, e0), 0, Settings(), click);
  EXPECT_EQ(p0.state, State::Tracking);
  EXPECT_EQ(tr.reason(), "selection");
  EXPECT_EQ(tr.last_selection(), SelectionResult::Taken);
  EXPECT_LE(err(p0, e0), kTol);
  const Pose p1 = tr.step(boat_frame(1, boat(1)), kDt, Settings(), std::nullopt);
  EXPECT_EQ(p1.state, State::Tracking);
  EXPECT_LE(err(p1, boat(1)), kTol);
}

TEST(HybridSelection, BoxOnEmptyWaterFindsNothing) {
  HybridTracker tr;
  const synth::Ellipse e0 = boat(0);  // near (80, 110)
  const cv::Rect water_box(220, 170, 60, 40);
  const Pose p0 = tr.step(boat_frame(0, e0), 0, Settings(), water_box);
  EXPECT_EQ(tr.last_selection(), SelectionResult::NothingThere);
  EXPECT_EQ(p0.state, State::Searching);
  // Searching goes on: the boat is still acquired by itself afterwards.
  const auto steps = run(tr, 10, [](int i) { return boat_frame(i + 1, boat(i + 1)); },
                         [](int i) { return (i + 1) * kDt; });
  SCOPED_TRACE(describe(steps));
  EXPECT_EQ(steps[0].selection, SelectionResult::None);
  EXPECT_GE(first_in(steps, State::Tracking), 0);
}

TEST(HybridSelection, ThroughTheEstimator) {
  PoseEstimator est;
  const synth::Ellipse e0 = boat(0);
  const cv::Mat f0 = boat_frame(0, e0);
  est.select(cv::Rect(int(e0.cx) - 40, int(e0.cy) - 20, 84, 36));
  const Pose p0 = est.process(bgr_view(f0), Settings(), 0);
  EXPECT_EQ(p0.state, State::Tracking);
  EXPECT_EQ(est.reason(), "selection");
  EXPECT_EQ(est.selection_result(), SelectionResult::Taken);
  EXPECT_LE(err(p0, e0), kTol);
  // The selection is used once.
  const Pose p1 = est.process(bgr_view(boat_frame(1, boat(1))), Settings(), kDt);
  EXPECT_EQ(est.selection_result(), SelectionResult::None);
  EXPECT_LE(err(p1, boat(1)), kTol);
}

// ---------------------------------------------------------------------------
// Loss and re-acquisition

TEST(HybridLoss, LostAfterTheBoatVanishesAndReacquiredWhenItReturns) {
  HybridTracker tr;
  constexpr int kSeen = 20, kGone = 10, kBack = 20;
  // The boat moves until frame kSeen - 1, is hidden for kGone frames, and
  // reappears where it was last seen, moving on from there.
  const auto pos = [&](int i) {
    if (i < kSeen) return boat(i);
    return boat(std::max(kSeen - 1, i - kGone - 1));
  };
  const auto frame = [&](int i) {
    return i >= kSeen && i < kSeen + kGone ? water_frame(i) : boat_frame(i, pos(i));
  };
  const auto steps = run(tr, kSeen + kGone + kBack, frame);
  SCOPED_TRACE(describe(steps));
  ASSERT_EQ(steps[kSeen - 1].pose.state, State::Tracking);

  const int lost = first_in(steps, State::Lost, kSeen);
  ASSERT_GE(lost, 0) << "never lost";
  EXPECT_LE(lost - kSeen + 1, 6) << "frames without the boat before Lost";
  EXPECT_TRUE(starts_with(steps[lost].reason, "lost")) << steps[lost].reason;
  for (int i = lost; i < kSeen + kGone; ++i) {
    EXPECT_EQ(steps[i].pose.state, State::Lost) << "frame " << i;
    EXPECT_EQ(steps[i].pose.confidence, 0.0) << "frame " << i;
  }
  // The frames before Lost coast on the prediction, not sure of it.
  for (int i = kSeen; i < lost; ++i) {
    EXPECT_EQ(steps[i].pose.state, State::Tracking) << "frame " << i;
    EXPECT_LT(steps[i].pose.confidence, 0.5) << "frame " << i;
  }

  const int back = first_in(steps, State::Tracking, kSeen + kGone);
  ASSERT_GE(back, 0) << "never re-acquired";
  const int frames_to_reacquire = back - (kSeen + kGone) + 1;
  std::printf("re-acquired on the %d. frame after the boat came back (%s)\n",
              frames_to_reacquire, steps[back].reason.c_str());
  EXPECT_LE(frames_to_reacquire, 15);
  EXPECT_TRUE(starts_with(steps[back].reason, "re-acquired")) << steps[back].reason;
  for (int i = back; i < int(steps.size()); ++i) {
    ASSERT_EQ(steps[i].pose.state, State::Tracking) << "frame " << i;
    EXPECT_LE(err(steps[i].pose, pos(i)), kTol) << "frame " << i;
  }
}

// A crest hides the boat's stern from frame 12 on, a third of the hull at
// first and then more, up to 60 %, and passes from frame 24 to 34: the part
// in view is still taken, and the position stays the whole boat's, not the
// part's.
cv::Mat cut_boat_frame(int i, const synth::Ellipse &e, double hidden) {
  cv::Mat f = water_frame(i), painted = f.clone();
  synth::paint_ellipse(painted, e, kRed);
  // the stern is the end toward -x (the boat goes +x)
  const int from = std::clamp(int(std::lround(e.cx - e.a + hidden * 2 * e.a)), 0, f.cols);
  painted.colRange(from, f.cols).copyTo(f.colRange(from, f.cols));
  return f;
}

double hidden_at(int i) {
  if (i < 12) return 0.0;
  if (i < 24) return std::min(0.6, 0.33 + 0.03 * (i - 12));
  return std::max(0.0, 0.6 - 0.06 * (i - 24));  // the crest passes
}

TEST(HybridLoss, AHullACrestCutsStaysWhereTheWholeBoatIs) {
  HybridTracker tr;
  const int n = 40;
  const auto steps = run(tr, n, [](int i) { return cut_boat_frame(i, big_boat(i), hidden_at(i)); });
  SCOPED_TRACE(describe(steps));
  const int got = first_in(steps, State::Tracking);
  ASSERT_GE(got, 1);
  ASSERT_LT(got, 10);
  double worst = 0.0;
  for (int i = got; i < n; ++i) {
    ASSERT_EQ(steps[i].pose.state, State::Tracking) << "frame " << i;
    const double e = err(steps[i].pose, big_boat(i));
    // With a third of the hull hidden or more, the part in view (53-32 px
    // of the 80) has its centre 13-24 px off the boat's; the whole boat is
    // placed from the end still in view. A hull cut by less than a quarter
    // is taken as it is: its centre is off by up to 10 px.
    const double hidden = hidden_at(i);
    if (hidden >= 0.3) worst = std::max(worst, e);
    EXPECT_LE(e, hidden >= 0.3 ? 4.0 : 11.5) << "frame " << i << ", " << int(100 * hidden) << " % hidden";
  }
  std::printf("worst error with a third or more hidden: %.2f px\n", worst);
}

// A red thing touches the bow of a close boat for half a second (a person
// in the water holding on to it), and the blob is the two; then the boat is
// on its own again, shorter than the blob was, its length the same from
// frame to frame. A crest's cut changes as the crest passes: this is the
// whole hull, and the position is its centre again within a third of a
// second, not where a hull as long as the blob would be.
TEST(HybridLoss, AHullThatTouchedARedThingIsItselfAgainWhenApart) {
  HybridTracker tr;
  const int n = 50, touch = 10, apart = 25;
  const auto hull = [](int i) {
    synth::Ellipse e = boat(i, 1.5, 0.0, 90.3, 120.6);
    e.a = 40;
    e.b = 14;
    return e;
  };
  const auto frame = [&](int i) {
    cv::Mat f = boat_frame(i, hull(i));
    if (i >= touch && i < apart) {
      const synth::Ellipse h = hull(i);
      synth::paint_ellipse(f, synth::Ellipse{h.cx + h.a + 14.0, h.cy, 16.0, 16.0, 0.0}, kRed);
    }
    return f;
  };
  const auto steps = run(tr, n, frame);
  SCOPED_TRACE(describe(steps));
  const int got = first_in(steps, State::Tracking);
  ASSERT_GE(got, 0);
  ASSERT_LT(got, touch);
  // Within 0.3 s (10 frames) and two frames of being apart, on the hull
  // from then on; and before, while the two are one blob, not on it (the
  // cut rule is what places it then).
  const int back = apart + 10 + 2;
  EXPECT_GT(err(steps[apart].pose, hull(apart)), 5.0);
  for (int i = got; i < n; ++i) {
    ASSERT_EQ(steps[i].pose.state, State::Tracking) << "frame " << i;
    if (i < touch || i >= back) {
      EXPECT_LE(err(steps[i].pose, hull(i)), kTol) << "frame " << i;
    }
  }
}

// A steady cut is one seen in every frame: a crest hides the stern for two
// frames, the hull then shows no colour for 0.4 s (a dark shape, carried by
// its silhouette), and the same part comes back cut: that is a cut again,
// not a steady one, and the whole boat is placed from it.
TEST(HybridLoss, ACutBeforeAGapIsNotTheSameCut) {
  HybridTracker tr;
  const int n = 30, cut = 10, dark = 12, back = 24;
  const auto frame = [&](int i) {
    const synth::Ellipse e = big_boat(i);
    if (i >= dark && i < back) {
      cv::Mat f = water_frame(i);
      synth::paint_ellipse(f, e, cv::Scalar(20, 20, 24));
      return f;
    }
    return cut_boat_frame(i, e, i >= cut ? 0.45 : 0.0);
  };
  const auto steps = run(tr, n, frame);
  SCOPED_TRACE(describe(steps));
  const int got = first_in(steps, State::Tracking);
  ASSERT_GE(got, 0);
  ASSERT_LT(got, cut);
  for (int i = got; i < n; ++i) ASSERT_EQ(steps[i].pose.state, State::Tracking) << "frame " << i;
  // The part in view has its centre 18 px off the boat's.
  for (int i = back; i < n; ++i) EXPECT_LE(err(steps[i].pose, big_boat(i)), 4.0) << "frame " << i;
}

// The boat passes a red thing that floats still beside its path (a person
// in a vest), so close that for a dozen frames the two are one blob: the
// position is the hull's, laid where its own pixels cover the blob, not the
// blob's centre between the two.
TEST(HybridLoss, AHullTouchingARedThingIsPlacedByItsOwnPixels) {
  HybridTracker tr;
  const int n = 45;
  // Beside the boat's path, at frame 25's position: one boat breadth and the
  // disc's radius across it.
  const synth::Ellipse at25 = boat(25);
  const double across = 6.0 + 7.0, ux = 3.0 / std::sqrt(10.0), uy = 1.0 / std::sqrt(10.0);
  const synth::Ellipse person{at25.cx - uy * across, at25.cy + ux * across, 7.0, 7.0, 0.0};
  const auto frame = [&](int i) {
    cv::Mat f = boat_frame(i, boat(i));
    synth::paint_ellipse(f, person, kRed);
    return f;
  };
  const auto steps = run(tr, n, frame);
  SCOPED_TRACE(describe(steps));
  const int got = first_in(steps, State::Tracking);
  ASSERT_GE(got, 0);
  ASSERT_LT(got, 12);
  double worst = 0.0;
  for (int i = got; i < n; ++i) {
    ASSERT_EQ(steps[i].pose.state, State::Tracking) << "frame " << i;
    const double e = err(steps[i].pose, boat(i));
    worst = std::max(worst, e);
    EXPECT_LE(e, 2.0) << "frame " << i;
  }
  std::printf("worst error beside the red thing: %.2f px\n", worst);
}

// A crest hides more and more of the stern, slowly enough that the hull in
// view is taken as it is, then falls away at once: the whole hull is back,
// a third larger than the part, with nothing red beside it. That is the
// hull, not the hull and something it touches.
TEST(HybridLoss, AHullWholeAgainAfterACrestIsNotJoinedWithAnything) {
  HybridTracker tr;
  const int n = 30, from = 8, gone = 18;
  const auto hidden = [&](int i) { return i < from || i >= gone ? 0.0 : std::min(0.3, 0.03 * (i - from + 1)); };
  const auto steps = run(tr, n, [&](int i) { return cut_boat_frame(i, big_boat(i), hidden(i)); });
  SCOPED_TRACE(describe(steps));
  const int got = first_in(steps, State::Tracking);
  ASSERT_GE(got, 0);
  ASSERT_LT(got, from);
  for (int i = gone; i < n; ++i) {
    ASSERT_EQ(steps[i].pose.state, State::Tracking) << "frame " << i;
    EXPECT_LE(err(steps[i].pose, big_boat(i)), kTol) << "frame " << i;
  }
}

// A close boat (80 px long) going 2 px a frame along x from x0, which a
// swell hides from its stern from frame kSink on, 5 % more of it every
// frame up to 85 %.
constexpr int kSink = 15;
synth::Ellipse swell_boat(int i, double x0) {
  synth::Ellipse e = boat(i, 2.0, 0.0, x0, 120.6);
  e.a = 40;
  e.b = 14;
  return e;
}
double swell_hidden(int i) { return std::min(0.85, 0.05 * std::max(0, i - kSink + 1)); }

// The track of `steps` is lost before frame `back`, the boat is whole
// again from then on, and taken again within 15 frames, where it is.
void expect_taken_again_whole(const std::vector<Step> &steps, int lost_after, int back,
                              const std::function<synth::Ellipse(int)> &pos) {
  const int lost = first_in(steps, State::Lost, lost_after);
  ASSERT_GE(lost, 0) << "never lost";
  ASSERT_LT(lost, back);
  const int again = first_in(steps, State::Tracking, back);
  ASSERT_GE(again, 0) << "never re-acquired";
  EXPECT_LE(again - back + 1, 15) << "frames to re-acquire";
  for (int i = again; i < int(steps.size()); ++i) {
    ASSERT_EQ(steps[i].pose.state, State::Tracking) << "frame " << i;
    EXPECT_LE(err(steps[i].pose, pos(i)), kTol) << "frame " << i;
  }
}

TEST(HybridLoss, ABoatLostBehindASwellIsReacquiredAtItsWholeSize) {
  // The track follows the part in view down to a short blob and is lost
  // with it. The swell then hides the whole boat for 8 frames and falls:
  // the boat is back whole, six times as long as the track was at its loss,
  // and must be taken again as the boat it was.
  HybridTracker tr;
  constexpr int kHidden = 31, kBack = 39, kEnd = 70;
  const auto pos = [](int i) { return swell_boat(i, 60.3); };
  const auto frame = [&](int i) {
    if (i >= kHidden && i < kBack) return water_frame(i);
    return i < kSink || i >= kBack ? boat_frame(i, pos(i)) : cut_boat_frame(i, pos(i), swell_hidden(i));
  };
  const auto steps = run(tr, kEnd, frame);
  SCOPED_TRACE(describe(steps));
  ASSERT_EQ(steps[kSink - 1].pose.state, State::Tracking);
  expect_taken_again_whole(steps, kSink, kBack, pos);
  // At once, near where it was lost: the whole hull's centre lies farther
  // from the prediction (the part's) than 1.5 of the part's length.
  EXPECT_EQ(steps[kBack].pose.state, State::Tracking);
  EXPECT_EQ(steps[kBack].reason, "re-acquired near the prediction");
}

TEST(HybridLoss, APartTakenAgainAndLostDoesNotShrinkTheBoatLookedFor) {
  // As above, but when the swell falls the first time only the bow shows,
  // for 6 frames (taken again, a short blob), before a second swell hides
  // the boat for 8 frames: the boat back whole is still the boat that was
  // lost, though the track was short when it was lost the second time.
  HybridTracker tr;
  constexpr int kHidden = 31, kBow = 39, kHidden2 = 45, kBack = 53, kEnd = 80;
  const auto pos = [](int i) { return swell_boat(i, 40.3); };
  const auto frame = [&](int i) {
    if ((i >= kHidden && i < kBow) || (i >= kHidden2 && i < kBack)) return water_frame(i);
    if (i < kSink || i >= kBack) return boat_frame(i, pos(i));
    return cut_boat_frame(i, pos(i), i >= kBow ? 0.85 : swell_hidden(i));
  };
  const auto steps = run(tr, kEnd, frame);
  SCOPED_TRACE(describe(steps));
  ASSERT_EQ(steps[kSink - 1].pose.state, State::Tracking);
  ASSERT_EQ(steps[kBow + 4].pose.state, State::Tracking) << "the bow alone is taken again";
  expect_taken_again_whole(steps, kHidden2, kBack, pos);
}

TEST(HybridLoss, APersonBesideWhereTheBoatWasLostIsNotSurelyTheBoat) {
  // The boat is lost behind the swell; a person in a red vest (a 10 px
  // disc) comes into view near where it was lost. It has the boat's hues
  // and may be taken again for the boat, near the prediction, but not with
  // the confidence of the boat: it is a seventh of the boat's length of
  // late. The boat back whole is sure again.
  for (const double dy : {55.0, 75.0}) {
    HybridTracker tr;
    constexpr int kHidden = 31, kPerson = 37, kBack = 60, kEnd = 75;
    const auto pos = [](int i) { return swell_boat(i, 60.3); };
    const cv::Point person(165, int(100 + dy));
    const auto frame = [&](int i) {
      cv::Mat f = i >= kHidden && i < kBack ? water_frame(i)
                  : i < kSink || i >= kBack ? boat_frame(i, pos(i))
                                            : cut_boat_frame(i, pos(i), swell_hidden(i));
      if (i >= kPerson && i < kBack) cv::circle(f, person, 5, kRed, cv::FILLED);
      return f;
    };
    const auto steps = run(tr, kEnd, frame);
    SCOPED_TRACE(describe(steps));
    int on_person = 0;
    for (int i = kPerson; i < kBack; ++i) {
      const Pose &p = steps[i].pose;
      if (p.state != State::Tracking || std::hypot(p.x - person.x, p.y - person.y) > 5) continue;
      ++on_person;
      EXPECT_LT(p.confidence, 0.5) << "frame " << i << ", the person " << dy << " px below";
    }
    std::printf("person %g px below: taken in %d frames\n", dy, on_person);
    EXPECT_GE(steps[kEnd - 1].pose.confidence, 0.5) << "the boat back whole";
    EXPECT_LE(err(steps[kEnd - 1].pose, pos(kEnd - 1)), kTol);
  }
}

TEST(HybridLoss, ABoatBackWholeBesideAPersonIsTakenNotThePerson) {
  // As above, but the person comes into view with the boat, when the swell
  // falls: nearer to the prediction than the boat, but not of its size. The
  // boat is taken, not the person.
  HybridTracker tr;
  constexpr int kHidden = 31, kBack = 45, kEnd = 70;
  const auto pos = [](int i) { return swell_boat(i, 60.3); };
  const cv::Point person(165, 155);
  const auto frame = [&](int i) {
    cv::Mat f = i >= kHidden && i < kBack ? water_frame(i)
                : i < kSink || i >= kBack ? boat_frame(i, pos(i))
                                          : cut_boat_frame(i, pos(i), swell_hidden(i));
    if (i >= kBack) cv::circle(f, person, 5, kRed, cv::FILLED);
    return f;
  };
  const auto steps = run(tr, kEnd, frame);
  SCOPED_TRACE(describe(steps));
  expect_taken_again_whole(steps, kSink, kBack, pos);
}

TEST(HybridLoss, AThingSelectedAfterALossIsLookedForAtItsOwnSize) {
  // The close boat (80 px) is tracked and lost; while it is lost the user
  // selects a small red disc (18 px) elsewhere, which is then hidden too.
  // A boat-sized blob where the disc was is not the disc: the size the disc
  // is looked for at is the disc's, not the boat's of before.
  HybridTracker tr;
  const synth::Ellipse disc{240.4, 60.7, 9.0, 9.0, 0.0};
  const synth::Ellipse big{disc.cx, disc.cy, 40.0, 14.0, 0.0};
  constexpr int kGone = 20, kSelect = 30, kDiscGone = 40, kBig = 46, kEnd = 60;
  std::vector<Step> steps;
  for (int i = 0; i < kEnd; ++i) {
    cv::Mat f = water_frame(i);
    if (i < kGone) synth::paint_ellipse(f, swell_boat(i, 60.3), kRed);
    if (i >= kSelect && i < kDiscGone) synth::paint_ellipse(f, disc, kRed);
    if (i >= kBig) synth::paint_ellipse(f, big, kRed);
    std::optional<cv::Rect> sel;
    if (i == kSelect) sel = cv::Rect(int(disc.cx) - 12, int(disc.cy) - 12, 24, 24);
    const Pose p = tr.step(f, i * kDt, Settings(), sel);
    steps.push_back({p, tr.reason(), tr.last_selection()});
  }
  SCOPED_TRACE(describe(steps));
  ASSERT_EQ(steps[kGone - 1].pose.state, State::Tracking);
  ASSERT_EQ(steps[kSelect].selection, SelectionResult::Taken);
  ASSERT_EQ(steps[kDiscGone - 1].pose.state, State::Tracking);
  const int lost = first_in(steps, State::Lost, kDiscGone);
  ASSERT_GE(lost, 0);
  ASSERT_LT(lost, kBig);
  for (int i = kBig; i < kEnd; ++i)
    EXPECT_NE(steps[i].reason, "re-acquired near the prediction") << "frame " << i;
}

TEST(HybridLoss, BoatLeavingTheFrameIsLost) {
  HybridTracker tr;
  // 8 px/frame to the right from x = 200: out of the 320 px frame by frame 17.
  const auto pos = [](int i) { return boat(i, 8.0, 0.0, 200.3, 120.6); };
  const auto steps = run(tr, 30, [&](int i) { return boat_frame(i, pos(i)); });
  SCOPED_TRACE(describe(steps));
  const int got = first_in(steps, State::Tracking);
  ASSERT_GE(got, 0);
  const int lost = first_in(steps, State::Lost, got);
  ASSERT_GE(lost, 0);
  EXPECT_TRUE(starts_with(steps[lost].reason, "lost")) << steps[lost].reason;
  for (int i = got; i < lost; ++i) {
    const Pose &p = steps[i].pose;
    EXPECT_TRUE(p.x >= 0 && p.x <= kSize.width - 1 && p.y >= 0 && p.y <= kSize.height - 1)
        << "frame " << i << ": (" << p.x << ", " << p.y << ")";
  }
}

// ---------------------------------------------------------------------------
// A still buoy is not the boat

namespace {

// A red disc of radius 9 (about the boat's size: 18 px across against the
// boat's 28 x 12) that never moves.
const synth::Ellipse kBuoy{230.4, 170.7, 9.0, 9.0, 0.0};

}  // namespace

TEST(HybridBuoy, TrackIsOnTheMovingBoatNotTheStillBuoy) {
  HybridTracker tr;
  const int n = 40;
  const auto steps = run(tr, n, [](int i) {
    cv::Mat f = boat_frame(i, boat(i));
    synth::paint_ellipse(f, kBuoy, kRed);
    return f;
  });
  SCOPED_TRACE(describe(steps));
  const int got = first_in(steps, State::Tracking);
  ASSERT_GE(got, 0);
  EXPECT_LE(got, 10);
  double best = 0.0;
  for (int i = got; i < n; ++i) {
    ASSERT_EQ(steps[i].pose.state, State::Tracking) << "frame " << i;
    EXPECT_LE(err(steps[i].pose, boat(i)), kTol) << "frame " << i << ": not on the boat";
    best = std::max(best, steps[i].pose.confidence);
  }
  EXPECT_GE(best, 0.5);
  EXPECT_GE(steps[n - 1].pose.confidence, 0.5);
}

TEST(HybridBuoy, ConfidenceOnAStillBuoyStaysBelowHalf) {
  HybridTracker buoy_tr, boat_tr;
  const int n = 40;
  const auto buoy_steps = run(buoy_tr, n, [](int i) {
    cv::Mat f = water_frame(i);
    synth::paint_ellipse(f, kBuoy, kRed);
    return f;
  });
  const auto boat_steps = run(boat_tr, n, [](int i) { return boat_frame(i, boat(i)); });
  SCOPED_TRACE("buoy:\n" + describe(buoy_steps) + "boat:\n" + describe(boat_steps));
  double buoy_max = 0.0, boat_max = 0.0;
  for (const Step &s : buoy_steps) buoy_max = std::max(buoy_max, s.pose.confidence);
  for (const Step &s : boat_steps) boat_max = std::max(boat_max, s.pose.confidence);
  EXPECT_LT(buoy_max, 0.5);
  EXPECT_GE(boat_max, 0.5);
  EXPECT_GE(boat_steps[n - 1].pose.confidence, 0.5);
  // If the buoy is followed at all, it is followed where it is.
  for (const Step &s : buoy_steps)
    if (s.pose.tracking()) {
      EXPECT_LE(err(s.pose, kBuoy), kTol);
    }
}

// A drone flying over still water: frame i is the window of one large
// picture of water (its ripples fixed), moved 2 px a frame down the picture.
namespace {

// Once followed, held in every frame, and never confident.
void expect_held_below_half(const std::vector<Step> &steps) {
  const int got = first_in(steps, State::Tracking);
  ASSERT_GE(got, 0);
  for (int i = got; i < int(steps.size()); ++i) {
    ASSERT_EQ(steps[i].pose.state, State::Tracking) << "frame " << i;
    EXPECT_LT(steps[i].pose.confidence, 0.5) << "frame " << i;
  }
}

const cv::Mat &still_water() {
  static const cv::Mat w = synth::water(cv::Size(kSize.width, kSize.height + 200), 4242u);
  return w;
}

// Frame i's view; `world` is drawn in the water's own (still) coordinates.
cv::Mat panned_frame(int i, const std::function<void(cv::Mat &)> &world) {
  cv::Mat w = still_water().clone();
  world(w);
  return w(cv::Rect(0, 200 - 2 * i, kSize.width, kSize.height)).clone();
}

}  // namespace

TEST(HybridBuoy, AStillBuoyInAFlyingDronesViewStaysBelowHalf) {
  // The buoy crosses the picture (80 px in 40 frames, 4.4 of its lengths),
  // but the water around it crosses with it.
  HybridTracker tr;
  const int n = 40;
  const synth::Ellipse buoy{160.4, 260.7, 9.0, 9.0, 0.0};
  const auto steps = run(tr, n, [&](int i) {
    return panned_frame(i, [&](cv::Mat &w) { synth::paint_ellipse(w, buoy, kRed); });
  });
  SCOPED_TRACE(describe(steps));
  const int got = first_in(steps, State::Tracking);
  ASSERT_GE(got, 0);  // it is red and on the water: it may be followed
  for (int i = got; i < n; ++i) {
    ASSERT_EQ(steps[i].pose.state, State::Tracking) << "frame " << i;
    EXPECT_LE(err(steps[i].pose, buoy.cx, buoy.cy - 200 + 2 * i), kTol) << "frame " << i;
    EXPECT_LT(steps[i].pose.confidence, 0.5) << "frame " << i;
  }
}

TEST(HybridBuoy, ABuoyThatSwingsOnItsMooringStaysBelowHalf) {
  // The flight above, for longer, over a buoy of 12 px that swings at
  // random on its mooring, up to 1 px either way a frame. Its steps
  // against the water add up like a random walk, by chance a few pixels
  // from where it began, but it travels nowhere.
  HybridTracker tr;
  const int n = 80;
  cv::RNG rng(20261218);
  std::vector<cv::Point2d> at(n, cv::Point2d(160.4, 260.7));
  for (int i = 1; i < n; ++i) at[i] = at[i - 1] + cv::Point2d(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0));
  const auto steps = run(tr, n, [&](int i) {
    return panned_frame(i, [&](cv::Mat &w) {
      synth::paint_ellipse(w, synth::Ellipse{at[i].x, at[i].y, 6.0, 6.0, 0.0}, kRed);
    });
  });
  SCOPED_TRACE(describe(steps));
  expect_held_below_half(steps);
}

TEST(HybridBuoy, ABoatInAFlyingDronesViewIsConfident) {
  // The same flight; the boat moves 3 px a frame across the water.
  HybridTracker tr;
  const int n = 40;
  const auto steps = run(tr, n, [&](int i) {
    return panned_frame(i, [&](cv::Mat &w) { synth::paint_ellipse(w, boat(i, 3.0, 0.0, 80.3, 310.6), kRed); });
  });
  SCOPED_TRACE(describe(steps));
  expect_taken_and_held(steps, 10, [](int i) { return cv::Point2d(80.3 + 3.0 * i, 110.6 + 2.0 * i); });
  EXPECT_GE(steps[n - 1].pose.confidence, 0.5);
}

TEST(HybridBuoy, ABoatThatTheDroneFollowsIsConfident) {
  // The drone flies with the boat: the boat stays put in the picture while
  // the water streams past it, 2 px a frame (80 px in 40 frames, 2.9 of its
  // lengths). It moves over the water, not in the picture.
  HybridTracker tr;
  const int n = 40;
  const cv::Point2d at(160.3, 120.6);
  const auto steps = run(tr, n, [&](int i) {
    return panned_frame(i, [&](cv::Mat &w) {
      synth::paint_ellipse(w, synth::Ellipse{at.x, at.y + 200 - 2.0 * i, 14, 6, -CV_PI / 2}, kRed);
    });
  });
  SCOPED_TRACE(describe(steps));
  expect_taken_and_held(steps, 10, [&](int) { return at; });
  EXPECT_GE(steps[n - 1].pose.confidence, 0.5);
}

// Calm water: still_water() with a flat pool of its own tone, `radius` px
// round (x, y) in the water's coordinates, textured water beyond it.
void calm_pool(cv::Mat &w, double x, double y, int radius) {
  cv::circle(w, cv::Point(int(std::lround(x)), int(std::lround(y))), radius, cv::Scalar(150, 95, 35), cv::FILLED);
}

TEST(HybridBuoy, AStillBuoyOnCalmWaterStaysBelowHalf) {
  // The flight of the test above over calm water: flat for 60 px around
  // the buoy, so its own ring has nothing to follow; the rings farther out
  // do, and the water there crosses the picture with the buoy.
  HybridTracker tr;
  const int n = 40;
  const synth::Ellipse buoy{160.4, 260.7, 6.0, 6.0, 0.0};
  const auto steps = run(tr, n, [&](int i) {
    return panned_frame(i, [&](cv::Mat &w) {
      calm_pool(w, buoy.cx, buoy.cy, 60);
      synth::paint_ellipse(w, buoy, kRed);
    });
  });
  SCOPED_TRACE(describe(steps));
  expect_held_below_half(steps);
  // A boat crossing the same calm water still proves that it moves.
  HybridTracker tb;
  const auto boat_steps = run(tb, n, [&](int i) {
    return panned_frame(i, [&](cv::Mat &w) {
      calm_pool(w, 130.0, 330.0, 70);
      synth::paint_ellipse(w, boat(i, 1.5, 0.0, 110.3, 330.6), kRed);
    });
  });
  SCOPED_TRACE(describe(boat_steps));
  EXPECT_GE(boat_steps[n - 1].pose.confidence, 0.5);
}

TEST(HybridBuoy, ABoatSeenEveryOtherFrameStillProvesItMoves) {
  // A still drone over still water; from frame 8 on the boat is hidden in
  // every other frame. Its steps from one sighting to the next count.
  HybridTracker tr;
  const int n = 50;
  auto hidden = [](int i) { return i >= 8 && i % 2 == 1; };
  const auto steps = run(tr, n, [&](int i) {
    cv::Mat f = still_water()(cv::Rect(0, 0, kSize.width, kSize.height)).clone();
    if (!hidden(i)) synth::paint_ellipse(f, boat(i), kRed);
    return f;
  });
  SCOPED_TRACE(describe(steps));
  const int got = first_in(steps, State::Tracking);
  ASSERT_GE(got, 0);
  ASSERT_LE(got, 8);
  for (int i = got; i < n; ++i) {
    ASSERT_EQ(steps[i].pose.state, State::Tracking) << "frame " << i;
    // By frame 16 it has moved far enough, though never seen in two frames
    // in a row since frame 8 (where it had moved less than half the way).
    if (!hidden(i) && i >= 16) {
      EXPECT_GE(steps[i].pose.confidence, 0.5) << "frame " << i;
    }
  }
}

TEST(HybridBuoy, ASlowBoatStillProvesItMoves) {
  // A still drone over still water and a boat that moves 0.6 px a frame,
  // a fiftieth of its length: what chance could add to its steps grows by
  // the square root of their number, its travel by their number, so it
  // passes 0.5 and, once it has gone 1.5 lengths and that allowance more
  // (about frame 80), the proof is whole.
  HybridTracker tr;
  const int n = 100;
  const auto steps = run(tr, n, [&](int i) {
    cv::Mat f = still_water()(cv::Rect(0, 0, kSize.width, kSize.height)).clone();
    synth::paint_ellipse(f, boat(i, 0.6, 0.0, 100.3, 120.6), kRed);
    return f;
  });
  SCOPED_TRACE(describe(steps));
  const int got = first_in(steps, State::Tracking);
  ASSERT_GE(got, 0);
  ASSERT_LE(got, 10);
  for (int i = got; i < n; ++i) ASSERT_EQ(steps[i].pose.state, State::Tracking) << "frame " << i;
  EXPECT_GE(steps[60].pose.confidence, 0.5);
  EXPECT_GE(steps[n - 1].pose.confidence, 0.8);
}

TEST(BackgroundMotion, FollowsTheWaterAroundABlob) {
  BackgroundMotion bg;
  const synth::Ellipse e{160.0, 150.0, 14.0, 6.0, 0.3};
  // The blob stays; the water around it moves 2 px down, then 1.5 px left.
  auto frame = [&](double dx, double dy) {
    cv::Mat moved;
    const cv::Matx23d m(1, 0, dx, 0, 1, dy);
    cv::warpAffine(still_water(), moved, m, still_water().size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
    synth::paint_ellipse(moved, e, kRed);
    return moved;
  };
  const cv::Point2d c(e.cx, e.cy);
  EXPECT_FALSE(bg.step(bgr_view(frame(0, 0)), c, 28.0));  // nothing to compare with yet
  const std::optional<cv::Point2d> a = bg.step(bgr_view(frame(0, 2)), c, 28.0);
  ASSERT_TRUE(a);
  EXPECT_NEAR(a->x, 0.0, 0.3);
  EXPECT_NEAR(a->y, 2.0, 0.3);
  const std::optional<cv::Point2d> b = bg.step(bgr_view(frame(-1.5, 2)), c, 28.0);
  ASSERT_TRUE(b);
  EXPECT_NEAR(b->x, -1.5, 0.3);
  EXPECT_NEAR(b->y, 0.0, 0.3);
  // Water whose ripples are new in every frame does not move as one: no
  // shift, though Lucas-Kanade follows most points somewhere.
  bg.clear();
  for (uint32_t seed = 1000; seed < 1010; ++seed) {
    cv::Mat w = synth::water(still_water().size(), seed);
    synth::paint_ellipse(w, e, kRed);
    const std::optional<cv::Point2d> got = bg.step(bgr_view(w), c, 28.0);
    EXPECT_FALSE(got) << "seed " << seed << ": (" << got->x << ", " << got->y << ")";
  }
  // Flat water out to 60 px, still water beyond: the rings farther out
  // follow it.
  bg.clear();
  auto calm = [&](double dx, double dy) {
    cv::Mat f = frame(dx, dy);
    cv::circle(f, cv::Point(160, 150), 60, cv::Scalar(150, 95, 35), cv::FILLED);
    synth::paint_ellipse(f, e, kRed);
    return f;
  };
  EXPECT_FALSE(bg.step(bgr_view(calm(0, 0)), c, 28.0));
  const std::optional<cv::Point2d> far = bg.step(bgr_view(calm(0, 2)), c, 28.0);
  ASSERT_TRUE(far);
  EXPECT_NEAR(far->x, 0.0, 0.3);
  EXPECT_NEAR(far->y, 2.0, 0.3);
  // Flat water: nothing to follow, no shift.
  bg.clear();
  const cv::Mat flat(still_water().size(), CV_8UC3, cv::Scalar(120, 90, 40));
  EXPECT_FALSE(bg.step(bgr_view(flat), c, 28.0));
  EXPECT_FALSE(bg.step(bgr_view(flat), c, 28.0));
}

TEST(BackgroundMotion, FollowsTheWaterAroundALongBlobAtReducedSize) {
  // A blob 300 px long: its ring reaches 450 px out, and its patch is
  // followed at a third of the frame's resolution. The water's shift is
  // still measured to a fraction of a pixel of the frame.
  const cv::Mat water = synth::water(cv::Size(1280, 1000), 777u);
  const synth::Ellipse e{640.0, 500.0, 150.0, 50.0, 0.2};
  auto frame = [&](double dx, double dy) {
    cv::Mat moved;
    const cv::Matx23d m(1, 0, dx, 0, 1, dy);
    cv::warpAffine(water, moved, m, water.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
    synth::paint_ellipse(moved, e, kRed);
    return moved;
  };
  const cv::Point2d c(e.cx, e.cy);
  for (const cv::Point2d shift : {cv::Point2d(0, 6), cv::Point2d(-4.5, 6), cv::Point2d(3, 2.5)}) {
    BackgroundMotion bg;
    EXPECT_FALSE(bg.step(bgr_view(frame(0, 0)), c, 300.0));
    const std::optional<cv::Point2d> got = bg.step(bgr_view(frame(shift.x, shift.y)), c, 300.0);
    ASSERT_TRUE(got) << shift;
    EXPECT_NEAR(got->x, shift.x, 0.5) << shift;
    EXPECT_NEAR(got->y, shift.y, 0.5) << shift;
  }
}

// ---------------------------------------------------------------------------
// What lies around a blob: the water

namespace {

const cv::Scalar kTrees(40, 105, 45), kWall(225, 228, 230), kSand(120, 170, 200);

// A shore along the top of the picture (rows 0..59, trees) with a white
// house on it at `x` whose roof, 30 x 8 px, is hull red; water below.
cv::Mat shore_frame(int i, double x) {
  cv::Mat f = water_frame(i);
  f(cv::Rect(0, 0, f.cols, 60)).setTo(kTrees);
  const int left = int(std::lround(x));
  cv::rectangle(f, cv::Rect(left, 36, 30, 20), kWall, cv::FILLED);
  cv::rectangle(f, cv::Rect(left, 28, 30, 8), kRed, cv::FILLED);
  return f;
}

}  // namespace

TEST(Surround, TheDominantColourIsTheWater) {
  cv::Mat f = water_frame(0);
  f(cv::Rect(0, 0, f.cols, 60)).setTo(kTrees);  // a quarter of the picture
  const Dominant d = dominant_colour(f);
  ASSERT_TRUE(d.valid);
  cv::Mat lab;
  cv::cvtColor(water_frame(1), lab, cv::COLOR_BGR2Lab);
  const cv::Scalar water = cv::mean(lab);
  EXPECT_LE(std::hypot(d.ab[0] - water[1], d.ab[1] - water[2]), 6.0)
      << "dominant (" << d.ab[0] << ", " << d.ab[1] << "), water (" << water[1] << ", "
      << water[2] << ")";
  EXPECT_GE(d.share, 0.7);
  EXPECT_LE(d.share, 0.8);
  EXPECT_FALSE(dominant_colour(cv::Mat(0, 0, CV_8UC3)).valid);
}

TEST(Surround, ABoatOnTheWaterHasWaterAllAroundARoofHasNot) {
  cv::Mat f = shore_frame(0, 150.0);
  const synth::Ellipse b = boat(0, 3.0, 1.0, 160.3, 170.6);
  synth::paint_ellipse(f, b, kRed);
  const Dominant d = dominant_colour(f);
  const Surround on_water = surround(f, cv::Point(0, 0), {b.cx, b.cy}, 2 * b.a, d);
  EXPECT_EQ(on_water.seen, 8);
  EXPECT_EQ(on_water.like, 8);
  EXPECT_TRUE(on_water.on_water());
  const Surround roof = surround(f, cv::Point(0, 0), {165.0, 31.5}, 30.0, d);
  EXPECT_FALSE(roof.on_water()) << roof.like << " of " << roof.seen;
  // A picture of the ring alone, placed where it lies in the frame, says
  // the same as the frame.
  const cv::Rect r = surround_rect({b.cx, b.cy}, 2 * b.a);
  const Surround part = surround(f(r).clone(), r.tl(), {b.cx, b.cy}, 2 * b.a, d);
  EXPECT_EQ(part.seen, on_water.seen);
  EXPECT_EQ(part.like, on_water.like);
  // Through the detector, which looks at a large ring on a grid: the same.
  Detector det;
  det.detect(bgr_view(f), Settings(), 2, std::nullopt);
  for (const auto &[at, length] : {std::pair{cv::Point2d(b.cx, b.cy), 2 * b.a},
                                   std::pair{cv::Point2d(165.0, 31.5), 30.0},
                                   std::pair{cv::Point2d(160.0, 150.0), 80.0}}) {
    Candidate c;
    c.centre = at;
    c.length = length;
    const Surround grid = det.surround(bgr_view(f), c, false);
    const Surround full = surround(f, cv::Point(0, 0), at, length, dominant_colour(f));
    EXPECT_EQ(grid.seen, full.seen) << "length " << length;
    EXPECT_EQ(grid.on_water(), full.on_water()) << "length " << length;
  }
  // A ring of a long thin blob's shape (300 x 4 px, at 0.79 rad) on the
  // grid: fine enough across the ring to see what every pixel shows.
  Candidate thin;
  thin.centre = {160.0, 120.0};
  thin.length = 300.0;
  thin.breadth = 4.0;
  thin.theta = 0.79;
  const Surround thin_grid = det.surround(bgr_view(f), thin, true);
  const Surround thin_full = surround(f, cv::Point(0, 0), thin.centre, thin.length, dominant_colour(f),
                                      {1.0, 1.0}, thin.breadth, thin.theta);
  EXPECT_EQ(thin_grid.seen, thin_full.seen);
  EXPECT_EQ(thin_grid.on_water(), thin_full.on_water());
  // At the frame's corner only what is inside the picture is seen; wholly
  // outside it, nothing is, and nothing is on the water.
  const Surround corner = surround(f, cv::Point(0, 0), {2.0, f.rows - 3.0}, 20.0, d);
  EXPECT_LT(corner.seen, 8);
  EXPECT_EQ(corner.like, corner.seen);
  const Surround outside = surround(f, cv::Point(0, 0), {-100.0, -100.0}, 20.0, d);
  EXPECT_EQ(outside.seen, 0);
  EXPECT_FALSE(outside.on_water());
}

TEST(Surround, TheRingFollowsALongBlobsShape) {
  // A long flat roof on a strip of shore no wider than its house: trees in
  // the 10 px above it, the white wall in the 10 px below, and beyond them,
  // near and far, the water's colour (the sky over a far shore has it).
  cv::Mat f = water_frame(0);
  const cv::Rect roof(100, 110, 40, 6);
  f(cv::Rect(roof.x - 4, roof.y - 10, roof.width + 8, 10)).setTo(kTrees);
  f(cv::Rect(roof.x - 4, roof.br().y, roof.width + 8, 10)).setTo(kWall);
  f(roof).setTo(kRed);
  const synth::Ellipse b = boat(0, 3.0, 1.0, 200.3, 190.6);
  synth::paint_ellipse(f, b, kRed);
  Detector det;
  const std::vector<Candidate> cands = det.detect(bgr_view(f), Settings(), 2, std::nullopt);
  const Candidate *r = nullptr, *k = nullptr;
  for (const Candidate &c : cands) {
    if (std::hypot(c.centre.x - 120.0, c.centre.y - 113.0) < 3.0) r = &c;
    if (std::hypot(c.centre.x - b.cx, c.centre.y - b.cy) < 3.0) k = &c;
  }
  ASSERT_TRUE(r && k) << cands.size() << " candidates";
  // Across the roof the ring reaches into the trees and the wall.
  const Surround around_roof = det.surround(bgr_view(f), *r, true);
  EXPECT_FALSE(around_roof.open_water()) << around_roof.like << " of " << around_roof.seen;
  EXPECT_FALSE(around_roof.on_water()) << around_roof.like << " of " << around_roof.seen;
  // A round ring of the roof's length passes over both into the water.
  const Surround round = surround(f, cv::Point(0, 0), r->centre, r->length, det.dominant());
  EXPECT_TRUE(round.open_water()) << round.like << " of " << round.seen;
  // The boat has water right beside it too.
  const Surround around_boat = det.surround(bgr_view(f), *k, true);
  EXPECT_TRUE(around_boat.open_water()) << around_boat.like << " of " << around_boat.seen;
}

TEST(HybridShore, AMovingRedRoofOnTheShoreIsNeverTaken) {
  // The house moves across the picture as the shore does under a drone
  // flying along it, so the roof is red, boat-sized and moving.
  HybridTracker tr;
  const auto roof = run(tr, 40, [](int i) { return shore_frame(i, 20.0 + 3.0 * i); });
  SCOPED_TRACE(describe(roof));
  EXPECT_EQ(first_in(roof, State::Tracking), -1);
  // The same roof on the water is taken: it is the shore that rejects it.
  HybridTracker on_water;
  const auto floating = run(on_water, 40, [](int i) {
    cv::Mat f = water_frame(i);
    cv::rectangle(f, cv::Rect(int(std::lround(20.0 + 3.0 * i)), 128, 30, 8), kRed, cv::FILLED);
    return f;
  });
  SCOPED_TRACE(describe(floating));
  const int got = first_in(floating, State::Tracking);
  EXPECT_GE(got, 0);
  EXPECT_LE(got, 10);
}

TEST(HybridShore, TheBoatIsTakenWithARoofInView) {
  HybridTracker tr;
  const auto steps = run(tr, 40, [](int i) {
    cv::Mat f = shore_frame(i, 20.0 + 3.0 * i);
    synth::paint_ellipse(f, boat(i, 2.0, 0.5, 120.3, 150.6), kRed);
    return f;
  });
  SCOPED_TRACE(describe(steps));
  expect_taken_and_held(steps, 10, [](int i) { return centre_of(boat(i, 2.0, 0.5, 120.3, 150.6)); });
}

namespace {

// The boat runs up a beach: sand from x = 200 to the right side, water
// (most of the picture) to the left of it.
cv::Mat beach_frame(int i) {
  cv::Mat f = water_frame(i);
  f(cv::Rect(200, 0, f.cols - 200, f.rows)).setTo(kSand);
  synth::paint_ellipse(f, boat(i), kRed);
  return f;
}

}  // namespace

TEST(HybridShore, ATrackThatLeavesTheWaterIsLost) {
  HybridTracker tr;
  const int n = 70;
  const auto steps = run(tr, n, beach_frame);
  SCOPED_TRACE(describe(steps));
  const int got = first_in(steps, State::Tracking);
  ASSERT_GE(got, 0);
  ASSERT_LE(got, 10);
  // Tracked while the ring around it (0.6 length + 2 = 18.8 px out) is
  // all water: up to frame 30 (x = 170).
  for (int i = got; i <= 30; ++i) ASSERT_EQ(steps[i].pose.state, State::Tracking) << "frame " << i;
  const int lost = first_in(steps, State::Lost, 31);
  ASSERT_GE(lost, 31);
  // The ring (out to length + 6 = 34 px) is all sand from frame 52 on
  // (x = 236); two looks five frames apart after that at the latest.
  EXPECT_LE(lost, 52 + 2 * HybridTracker::kWaterEvery);
  EXPECT_TRUE(starts_with(steps[lost].reason, "lost: no water around it")) << steps[lost].reason;
  // Not taken again while it stays on the sand.
  EXPECT_EQ(first_in(steps, State::Tracking, lost), -1);
}

TEST(HybridShore, AfterATrackLeavesTheWaterABoatOfOtherColoursIsTaken) {
  // The first red thing runs up the beach and is lost: it was not the boat,
  // so its hues do not stand in the way of an orange-red boat that comes
  // after it.
  const cv::Scalar kOrange(20, 70, 220);  // hue 7.5, where the first (hue 0) has none
  auto second = [](int i, int from) { return boat(i - from, 3.0, 0.5, 40.3, 180.6); };
  HybridTracker first_tr;
  const auto before = run(first_tr, 70, beach_frame);
  const int lost = first_in(before, State::Lost);
  ASSERT_GE(lost, 31);
  ASSERT_TRUE(starts_with(before[lost].reason, "lost: no water around it")) << before[lost].reason;
  HybridTracker tr;
  const int n = lost + 30;
  const auto steps = run(tr, n, [&](int i) {
    cv::Mat f = beach_frame(i);
    if (i > lost) synth::paint_ellipse(f, second(i, lost + 1), kOrange);
    return f;
  });
  SCOPED_TRACE(describe(steps));
  ASSERT_EQ(first_in(steps, State::Lost), lost);
  expect_taken_and_held(steps, lost + 15, [&](int i) { return centre_of(second(i, lost + 1)); }, lost);
}

TEST(HybridShore, ABoatAlongAPierIsHeld) {
  // Taken on open water, the boat then runs along a pier 3 px off its side
  // (from x = 150 on): a side without water does not lose it.
  HybridTracker tr;
  const int n = 60;
  const cv::Point2d along(3.0 / std::sqrt(10.0), 1.0 / std::sqrt(10.0)), normal(-along.y, along.x);
  const auto steps = run(tr, n, [&](int i) {
    cv::Mat f = water_frame(i);
    const synth::Ellipse b0 = boat(0);
    const cv::Point2d from = cv::Point2d(b0.cx, b0.cy) + 23.0 * 3.3 * along + 12.0 * normal;
    const cv::Point2d to = from + 200.0 * along;
    cv::line(f, cv::Point(int(from.x), int(from.y)), cv::Point(int(to.x), int(to.y)), kWall, 6);
    synth::paint_ellipse(f, boat(i), kRed);
    return f;
  });
  SCOPED_TRACE(describe(steps));
  expect_taken_and_held(steps, 10, [](int i) { return centre_of(boat(i)); });
}

TEST(HybridShore, ASelectionIsFollowedOffTheWater) {
  // The user said it is the boat: its surroundings do not overrule that.
  HybridTracker tr;
  Settings s;
  std::vector<Step> steps;
  for (int i = 0; i < 30; ++i) {
    cv::Mat f(kSize, CV_8UC3, kSand);
    synth::paint_ellipse(f, boat(i), kRed);
    std::optional<cv::Rect> sel;
    if (i == 0) sel = cv::Rect(int(boat(0).cx) - 20, int(boat(0).cy) - 12, 40, 24);
    const Pose p = tr.step(f, i * kDt, s, sel);
    steps.push_back({p, tr.reason(), tr.last_selection()});
  }
  SCOPED_TRACE(describe(steps));
  for (int i = 0; i < 30; ++i) {
    ASSERT_EQ(steps[i].pose.state, State::Tracking) << "frame " << i;
    EXPECT_LE(err(steps[i].pose, boat(i)), kTol) << "frame " << i;
  }
}

// ---------------------------------------------------------------------------
// Paint, not a tint

TEST(HybridPaint, FoamTheWhiteBalanceTintsPinkIsNotHullColour) {
  // Blue-green water: the balance raises red (x1.5) and lowers blue (x0.67).
  // Pale blue-grey foam (raw saturation 64) comes out of it pink enough for
  // the balanced tests alone.
  cv::Mat f = water_frame(0);
  const cv::Rect foam(150, 100, 40, 12);
  f(foam).setTo(cv::Scalar(200, 150, 155));
  synth::paint_ellipse(f, boat(0), kRed);
  Detector d;
  d.detect(bgr_view(f), Settings(), 2, std::nullopt, true);
  const ColourGate &g = d.gate();
  ASSERT_GT(g.gains[2], 1.2);  // the scene's red is raised
  const cv::Vec3b balanced = d.hsv().at<cv::Vec3b>(foam.y + 6, foam.x + 20);
  EXPECT_TRUE(hue_in_prior(balanced[0], Settings())) << int(balanced[0]);
  EXPECT_GE(balanced[1], 80) << "saturation after the balance";
  EXPECT_GE(balanced[1] * balanced[2], 255 * g.chroma_min);
  EXPECT_EQ(cv::countNonZero(d.mask()(foam) == kStrong), 0);
  const cv::Rect hull(int(boat(0).cx) - 4, int(boat(0).cy) - 2, 8, 4);
  EXPECT_EQ(cv::countNonZero(d.mask()(hull) == kStrong), hull.area());
}

TEST(HybridPaint, AHullsShadedSideBelowTheValueFloorIsPartOfTheHull) {
  // Dusk: dark grey water. The boat's sunlit side is bright paint, its side
  // away from the light (the half across its beam toward +y) paint too
  // (saturation 82) but dark (value 28, below the gate's value floor) and of
  // a chroma (9) under half the gate's: the hull is both sides, and its
  // centre is the whole hull's, not the lit side's. (Weak pixels join a
  // hull within 0.4 of its core's size, step 2: the side, not the hull's
  // other end.)
  const cv::Mat water = dusk(water_frame(0));
  const synth::Ellipse b = boat(0, 3.0, 0.0, 160.3, 120.6);  // along x, 12 px across
  cv::Mat f = water.clone(), shaded = water.clone();
  synth::paint_ellipse(f, b, kRed);
  synth::paint_ellipse(shaded, b, cv::Scalar(19, 19, 28));
  const cv::Rect side(0, int(b.cy) + 1, kSize.width, kSize.height - int(b.cy) - 1);
  shaded(side).copyTo(f(side));
  // The same shaded paint on its own (a person's shaded skin, a dark red
  // thing) is no hull: nothing strong to grow from.
  synth::paint_ellipse(f, synth::Ellipse{60.3, 60.6, 14.0, 6.0, 0.3}, cv::Scalar(19, 19, 28));
  Detector d;
  const std::vector<Candidate> &cands = d.detect(bgr_view(f), Settings(), 2, std::nullopt, true);
  const ColourGate &g = d.gate();
  // The shaded side as the gate sees it: below its value floor, above its
  // dark level, under half its chroma, of paint's saturation.
  const cv::Point in_shade(int(b.cx), int(b.cy) + 3);
  const cv::Vec3b p = d.hsv().at<cv::Vec3b>(in_shade);
  ASSERT_LT(p[2], g.value_min);
  ASSERT_GE(p[2], g.dark_max);
  ASSERT_LT(p[1] * p[2], 255 * std::ceil(0.5 * g.chroma_min));
  ASSERT_GE(p[1], 80);
  EXPECT_EQ(d.mask().at<uchar>(in_shade), kWeak);
  const Candidate *c = nullptr;
  for (const Candidate &k : cands)
    if (k.box.contains(cv::Point(int(b.cx), int(b.cy) - 2))) c = &k;
  ASSERT_TRUE(c);
  EXPECT_LE(std::hypot(c->centre.x - b.cx, c->centre.y - b.cy), 0.5)
      << "centre (" << c->centre.x << ", " << c->centre.y << ")";
  EXPECT_GE(c->breadth, 0.9 * 2 * b.b);
  for (const Candidate &k : cands) EXPECT_FALSE(k.box.contains(cv::Point(60, 60)));
}

TEST(HybridPaint, FoamTheBalanceTintsDoesNotJoinTheHull) {
  // The same foam in the wake at the boat's stern, touching the hull: weak
  // hull colour after the balance (hue 5, saturation 107), but blue as it
  // came (hue 123). It must not become part of the boat and pull its centre.
  cv::Mat f = water_frame(0);
  const synth::Ellipse b = boat(0, 3.0, 0.0);  // along x, stern at x = 66
  const cv::Rect foam(int(b.cx - b.a) - 24, int(b.cy) - 6, 26, 12);
  f(foam).setTo(cv::Scalar(200, 150, 155));
  synth::paint_ellipse(f, b, kRed);
  Detector d;
  const std::vector<Candidate> &cands = d.detect(bgr_view(f), Settings(), 2, std::nullopt, true);
  const cv::Vec3b balanced = d.hsv().at<cv::Vec3b>(foam.y + 6, foam.x + 6);
  ASSERT_TRUE(hue_in_prior(balanced[0], Settings())) << int(balanced[0]);
  ASSERT_GE(balanced[1], 40) << "saturation after the balance";
  const cv::Rect away(foam.x, foam.y, foam.width - 4, foam.height);  // off the hull's edge
  EXPECT_EQ(cv::countNonZero(d.mask()(away) == kWeak), 0);
  const Candidate *c = nullptr;
  for (const Candidate &k : cands)
    if (k.box.contains(cv::Point(int(b.cx), int(b.cy)))) c = &k;
  ASSERT_TRUE(c);
  EXPECT_LE(std::hypot(c->centre.x - b.cx, c->centre.y - b.cy), kTol)
      << "centre (" << c->centre.x << ", " << c->centre.y << ")";
  EXPECT_GE(c->box.x, foam.br().x - 3) << "the hull reaches into the foam";
}

TEST(HybridPaint, SaturationTheBalanceMadeIsNotPaint) {
  // On blue-green water the balance raises red x1.5 and lowers blue: a dull
  // pink (raw saturation 85) comes out at 175, but it was not paint.
  const cv::Scalar kDull(120, 120, 180);
  {
    cv::Mat f = water_frame(0);
    synth::paint_ellipse(f, boat(0), kDull);
    Detector d;
    const std::vector<Candidate> &cands = d.detect(bgr_view(f), Settings(), 2, std::nullopt, true);
    ASSERT_FALSE(cands.empty());
    EXPECT_LE(std::hypot(cands[0].centre.x - boat(0).cx, cands[0].centre.y - boat(0).cy), kTol);
    EXPECT_GE(d.hsv().at<cv::Vec3b>(int(boat(0).cy), int(boat(0).cx))[1], 160);  // after the balance
    EXPECT_LT(cands[0].vivid, 128);
  }
  HybridTracker tr;
  const auto steps = run(tr, 40, [&](int i) {
    cv::Mat f = water_frame(i);
    synth::paint_ellipse(f, boat(i), kDull);
    return f;
  });
  SCOPED_TRACE(describe(steps));
  EXPECT_EQ(first_in(steps, State::Tracking), -1);
}

TEST(HybridPaint, ABlobOnlyJustSaturatedEnoughIsNotTaken) {
  // Grey water, so the white balance leaves the colours as they are; a
  // pinkish beige (saturation 99) that passes the strong pixels' floor of 80
  // moves like a boat.
  auto grey_water = [](int i) {
    cv::Mat f = water_frame(i), grey;
    cv::cvtColor(f, grey, cv::COLOR_BGR2GRAY);
    cv::cvtColor(grey, f, cv::COLOR_GRAY2BGR);
    return f;
  };
  const cv::Scalar kTint(150, 140, 230);
  {
    cv::Mat f = grey_water(0);
    synth::paint_ellipse(f, boat(0), kTint);
    Detector d;
    const std::vector<Candidate> &cands = d.detect(bgr_view(f), Settings(), 2, std::nullopt, true);
    ASSERT_FALSE(cands.empty());
    EXPECT_LE(std::hypot(cands[0].centre.x - boat(0).cx, cands[0].centre.y - boat(0).cy), kTol);
    EXPECT_GE(cands[0].strong, 200);  // hull colour to the detector...
    EXPECT_LT(cands[0].vivid, 128);   // ...but not paint
  }
  HybridTracker tint;
  const auto tinted = run(tint, 40, [&](int i) {
    cv::Mat f = grey_water(i);
    synth::paint_ellipse(f, boat(i), kTint);
    return f;
  });
  SCOPED_TRACE(describe(tinted));
  EXPECT_EQ(first_in(tinted, State::Tracking), -1);
  HybridTracker paint;
  const auto painted = run(paint, 40, [&](int i) {
    cv::Mat f = grey_water(i);
    synth::paint_ellipse(f, boat(i), kRed);
    return f;
  });
  SCOPED_TRACE(describe(painted));
  const int got = first_in(painted, State::Tracking);
  EXPECT_GE(got, 0);
  EXPECT_LE(got, 10);
}

// ---------------------------------------------------------------------------
// Colour cast and exposure

TEST(HybridColour, AHullWhoseHueShiftsABinIsHeld) {
  // A small hull's hue wanders from frame to frame (its few pixels mix with
  // the water in the chroma): here it goes between hue 0 and hue 7.5, one
  // bin of the hue model over, every 3 frames. The model learned from one
  // must not turn the other away.
  const cv::Scalar kOrange(20, 70, 220);
  HybridTracker tr;
  const int n = 40;
  const auto steps = run(tr, n, [&](int i) {
    cv::Mat f = water_frame(i);
    synth::paint_ellipse(f, boat(i), (i / 3) % 2 ? kOrange : kRed);
    return f;
  });
  SCOPED_TRACE(describe(steps));
  expect_taken_and_held(steps, 5, [](int i) { return centre_of(boat(i)); });
}

TEST(HybridCast, BoatUnderAColourCastAndDimExposureIsTracked) {
  HybridTracker tr;
  const int n = 25;
  // B x1.3, G x1.1, R x0.75, all x0.6.
  const cv::Scalar gains(1.3 * 0.6, 1.1 * 0.6, 0.75 * 0.6);
  const auto steps = run(tr, n, [&](int i) { return cast(boat_frame(i, boat(i)), gains); });
  SCOPED_TRACE(describe(steps));
  expect_taken_and_held(steps, 5, [](int i) { return centre_of(boat(i)); });
  EXPECT_GE(steps[n - 1].pose.confidence, 0.5);
}

// ---------------------------------------------------------------------------
// The hull's silhouette: a hull that loses its colour but not its shape
// (against a low sun, through a codec that drops a small hull's chroma)

// A hull without its colour: as dark as a backlit one, and grey.
const cv::Scalar kSilhouette(32, 30, 34);

cv::Mat dark_frame(int i, const synth::Ellipse &e) {
  cv::Mat f = water_frame(i);
  synth::paint_ellipse(f, e, kSilhouette);
  return f;
}

TEST(Silhouette, TheDarkHullNearAPoint) {
  SilhouetteFinder finder;
  for (int k = 0; k < 8; ++k) {
    synth::Ellipse e = boat(0);
    e.cx += 17.3 * k;
    e.cy += 9.1 * k;
    e.angle = 0.4 * k - 1.5;
    const std::optional<Silhouette> s = finder.find(bgr_view(dark_frame(k, e)), {e.cx + 3.0, e.cy - 2.0}, 2 * e.a);
    ASSERT_TRUE(s) << "ellipse " << k;
    EXPECT_LE(std::hypot(s->centre.x - e.cx, s->centre.y - e.cy), 0.5) << "ellipse " << k;
    EXPECT_NEAR(s->length, 2 * e.a, 0.15 * 2 * e.a) << "ellipse " << k;
    EXPECT_LE(std::fabs(fold_axis(s->theta - e.angle)), 0.1) << "ellipse " << k;
  }
}

TEST(Silhouette, NoneOnWaterNorForAShapeOfAnotherSize) {
  SilhouetteFinder finder;
  int found = 0;
  for (int i = 0; i < 40; ++i)
    found += finder.find(bgr_view(water_frame(i)), {40.0 + 6.0 * i, 60.0 + 3.5 * i}, 28.0).has_value();
  EXPECT_EQ(found, 0) << "silhouettes on water alone";
  // Four times as long, or a third: not this hull.
  synth::Ellipse other = boat(0);
  other.cx = 160.3;
  other.cy = 120.6;
  other.a *= 4;
  EXPECT_FALSE(finder.find(bgr_view(dark_frame(0, other)), {other.cx, other.cy}, 28.0));
  other.a /= 12;
  EXPECT_FALSE(finder.find(bgr_view(dark_frame(0, other)), {other.cx, other.cy}, 28.0));
  // A hull's length across the square's side (its half side is 2 x 28 + 8
  // = 64 px: the side at x = 96): cut by the square, it is left out; the
  // same inside it is found.
  synth::Ellipse across = boat(0);
  across.cx = 102.3;
  across.cy = 120.6;
  across.angle = 0.0;
  EXPECT_FALSE(finder.find(bgr_view(dark_frame(0, across)), {160.0, 120.0}, 28.0));
  across.cx = 130.3;
  EXPECT_TRUE(finder.find(bgr_view(dark_frame(0, across)), {160.0, 120.0}, 28.0));
  // Where the square is not in the frame, however far, nothing.
  for (const cv::Point2d at : {cv::Point2d(-80.0, 120.0), cv::Point2d(160.0, 1e12), cv::Point2d(-3e14, -3e14)})
    EXPECT_FALSE(finder.find(bgr_view(dark_frame(0, across)), at, 28.0));
  // A hull longer than kMaxLength keeps its colour; none is looked for.
  other.a = 40;
  other.b = 14;
  ASSERT_GT(2 * other.a, SilhouetteFinder::kMaxLength);
  EXPECT_FALSE(finder.find(bgr_view(dark_frame(0, other)), {other.cx, other.cy}, 2 * other.a));
}

TEST(Silhouette, InAYuvFrameTheLuma) {
  // The same hull in I420: the Y plane is looked at.
  SilhouetteFinder finder;
  const synth::Ellipse e = boat(3);
  cv::Mat store;
  const FrameView v = i420(dark_frame(3, e), store);
  const std::optional<Silhouette> s = finder.find(v, {e.cx - 2.0, e.cy + 1.0}, 2 * e.a);
  ASSERT_TRUE(s);
  EXPECT_LE(std::hypot(s->centre.x - e.cx, s->centre.y - e.cy), 0.5);
}

TEST(HybridLight, ATrackIsCarriedByTheHullsSilhouetteWhileItsColourIsGone) {
  // Red for 15 frames, then a colourless dark hull for 45 (1.5 s), then red.
  constexpr int kRed = 15, kDark = 45, kBack = 15;
  const auto e = [](int i) { return boat(i, 2.0, 0.8, 60.3, 70.6); };
  HybridTracker tr;
  const auto steps = run(tr, kRed + kDark + kBack, [&](int i) {
    return i >= kRed && i < kRed + kDark ? dark_frame(i, e(i)) : boat_frame(i, e(i));
  });
  SCOPED_TRACE(describe(steps));
  expect_taken_and_held(steps, 5, [&](int i) { return centre_of(e(i)); });
  ASSERT_GE(steps[kRed - 1].pose.confidence, 0.5);
  // Tracked, but not said to be the boat, and less sure with time.
  for (int i = kRed; i < kRed + kDark; ++i) EXPECT_LT(steps[i].pose.confidence, 0.5) << "frame " << i;
  EXPECT_LT(steps[kRed + kDark - 1].pose.confidence, 0.7 * steps[kRed].pose.confidence);
  EXPECT_GE(steps.back().pose.confidence, 0.5);
}

TEST(HybridLight, ARoundSilhouetteKeepsTheHullsAxis) {
  // The hull's colour goes, and what is left is a round dark blob (a hull
  // seen end-on, a few pixels far away): its moments have no axis, and the
  // hull's last one is reported.
  constexpr int kRed = 15, n = 30;
  const auto e = [](int i) {
    synth::Ellipse b = boat(i, 2.0, 0.8, 60.3, 70.6);
    b.angle = 0.5;
    return b;
  };
  HybridTracker tr;
  const auto steps = run(tr, n, [&](int i) {
    if (i < kRed) return boat_frame(i, e(i));
    synth::Ellipse round = e(i);
    round.a = round.b = 10;
    return dark_frame(i, round);
  });
  SCOPED_TRACE(describe(steps));
  ASSERT_EQ(steps[kRed - 1].pose.state, State::Tracking);
  const double axis = steps[kRed - 1].pose.theta;
  EXPECT_LE(std::fabs(fold_axis(axis - 0.5)), 0.05);
  for (int i = kRed; i < n; ++i) {
    ASSERT_EQ(steps[i].pose.state, State::Tracking) << "frame " << i;
    EXPECT_EQ(steps[i].pose.theta, axis) << "frame " << i;
  }
}

TEST(HybridLight, AfterFiveSecondsWithoutItsColourTheTrackIsLost) {
  // Red for 10 frames, then only a dark hull, going to and fro, for 8 s:
  // carried for kDarkHoldNs after the colour was last seen, then lost, and
  // not taken again.
  constexpr int kRed = 10, kFrames = kRed + 240;
  const auto e = [](int i) {
    synth::Ellipse b = boat(0, 0.0, 0.0, 160.3 + 60.0 * std::sin(2 * M_PI * i / 160.0), 120.6);
    b.angle = 0.0;
    return b;
  };
  HybridTracker tr;
  const auto steps = run(tr, kFrames, [&](int i) { return i < kRed ? boat_frame(i, e(i)) : dark_frame(i, e(i)); });
  const int held = int(HybridTracker::kDarkHoldNs / kDt);  // frames after the last red one
  for (int i = kRed; i <= kRed - 1 + held - 2; ++i) {
    ASSERT_EQ(steps[i].pose.state, State::Tracking) << "frame " << i << "\n" << describe(steps);
    EXPECT_LE(err(steps[i].pose, e(i)), kTol) << "frame " << i;
  }
  const int lost = first_in(steps, State::Lost, kRed);
  ASSERT_GE(lost, 0) << describe(steps);
  EXPECT_LE(lost, kRed - 1 + held + 1 + HybridTracker::kMaxMisses) << describe(steps);
  for (int i = lost; i < kFrames; ++i) EXPECT_EQ(steps[i].pose.state, State::Lost) << "frame " << i;
}

TEST(HybridLight, TimeGoingBackDoesNotRaiseTheConfidence) {
  // The tracker's own timestamps going back (the estimator keeps them
  // monotonic; the tracker alone does not): frames without colour before
  // the last one with it are still below 0.5.
  const auto e = [](int i) { return boat(i, 2.0, 0.8, 60.3, 70.6); };
  HybridTracker tr;
  const auto steps = run(tr, 40, [&](int i) { return i < 20 ? boat_frame(i, e(i)) : dark_frame(i, e(i)); },
                         [](int i) { return i < 20 ? 30'000'000'000 + i * kDt : (i - 20) * kDt; });
  for (int i = 20; i < 40; ++i) {
    EXPECT_GE(steps[i].pose.confidence, 0.0) << "frame " << i;
    EXPECT_LT(steps[i].pose.confidence, 0.5) << "frame " << i;
  }
}

TEST(HybridLight, ABoatLeavingPastADarkRockIsLost) {
  // Without its colour from frame 15, the boat leaves the frame on the left,
  // passing a still dark rock 18 px off its course: the track is not handed
  // to the rock, and is lost once the boat is gone.
  const auto e = [](int i) {
    synth::Ellipse b = boat(i, -3.0, 0.0, 100.3, 121.0);
    b.angle = 0.0;
    return b;
  };
  synth::Ellipse rock = boat(0, 0.0, 0.0, 18.0, 139.0);
  rock.a = 9;
  rock.b = 4;
  rock.angle = 0.0;
  HybridTracker tr;
  const int n = 60;
  const auto steps = run(tr, n, [&](int i) {
    cv::Mat f = i < 15 ? boat_frame(i, e(i)) : dark_frame(i, e(i));
    synth::paint_ellipse(f, rock, kSilhouette);
    return f;
  });
  SCOPED_TRACE(describe(steps));
  ASSERT_EQ(steps[14].pose.state, State::Tracking);
  for (int i = 0; i < n; ++i) {
    if (steps[i].pose.state != State::Tracking) continue;
    EXPECT_GT(std::hypot(steps[i].pose.x - rock.cx, steps[i].pose.y - rock.cy), 9.0) << "frame " << i;
  }
  const int gone = 39;  // the hull's last pixel leaves the frame (x = 100.3 - 3 i + 14 < 0)
  ASSERT_LT(e(gone).cx + e(gone).a, 0.0);
  EXPECT_GE(first_in(steps, State::Lost, 15), 0);
  for (int i = gone; i < n; ++i) EXPECT_NE(steps[i].pose.state, State::Tracking) << "frame " << i;
}

TEST(HybridAcquire, AHypothesisWithoutItsColourForASecondIsDropped) {
  // Red in its first frame only, then a dark shape holding still: its
  // hypothesis lives on its silhouette for kDarkHypothesisNs, then goes.
  HybridTracker tr;
  synth::Ellipse e = boat(0);
  const int after = int(HybridTracker::kDarkHypothesisNs / kDt) + 6;
  run(tr, after, [&](int i) { return i == 0 ? boat_frame(i, e) : dark_frame(i, e); });
  EXPECT_EQ(tr.hypotheses(), 0u);
}

TEST(HybridAcquire, DarkShapesDoNotCrowdOutTheBoat) {
  // 70 small shapes red in the first frame (more than the 64 hypotheses
  // followed) and dark after it, and a red boat from frame 10: it is taken
  // as fast as on empty water.
  const cv::Size size(640, 480);
  std::vector<synth::Ellipse> shapes;
  for (int k = 0; k < 70; ++k) {
    synth::Ellipse s = boat(0, 0.0, 0.0, 30.3 + 60.0 * (k % 10), 40.6 + 60.0 * (k / 10));
    s.a = 6;
    s.b = 3;
    shapes.push_back(s);
  }
  const auto e = [](int i) { return boat(i, 3.0, 0.0, 100.3, 450.6); };
  HybridTracker tr;
  const auto steps = run(tr, 30, [&](int i) {
    cv::Mat f = synth::water(size, uint32_t(1000 + i));
    for (const synth::Ellipse &s : shapes) synth::paint_ellipse(f, s, i == 0 ? kRed : kSilhouette);
    if (i >= 10) synth::paint_ellipse(f, e(i), kRed);
    return f;
  });
  SCOPED_TRACE(describe(steps));
  const int got = first_in(steps, State::Tracking, 10);
  ASSERT_GE(got, 0) << "the boat was never taken";
  EXPECT_LE(got, 10 + 5);
  for (int i = got; i < 30; ++i) EXPECT_LE(err(steps[i].pose, e(i)), kTol) << "frame " << i;
}

TEST(HybridAcquire, ABoatWhoseColourComesAndGoesIsAcquired) {
  // A far hull whose chroma the codec keeps in one frame of four: between
  // them it is a dark shape. It is taken, on a frame that shows its colour.
  // A red buoy turns up in frame 3, when the boat's hypothesis has been
  // seen 4 times, the last 3 by its silhouette: it is not what the
  // hypothesis is taken on (the nearest candidate of a frame without the
  // boat's colour).
  HybridTracker tr;
  const auto steps = run(tr, 30, [](int i) {
    cv::Mat f = i % 4 ? dark_frame(i, boat(i)) : boat_frame(i, boat(i));
    if (i >= 3) cv::circle(f, cv::Point(260, 200), 5, kRed, cv::FILLED);
    return f;
  });
  SCOPED_TRACE(describe(steps));
  const int got = first_in(steps, State::Tracking);
  ASSERT_GE(got, 0) << "never taken";
  EXPECT_LE(got, 8);
  EXPECT_EQ(got % 4, 0);
  for (int i = got; i < 30; ++i) {
    ASSERT_EQ(steps[i].pose.state, State::Tracking) << "frame " << i;
    EXPECT_LE(err(steps[i].pose, boat(i)), kTol) << "frame " << i;
  }
}

TEST(HybridAcquire, ADarkShapeThatIsNeverRedIsNotTaken) {
  HybridTracker tr;
  const auto steps = run(tr, 40, [](int i) { return dark_frame(i, boat(i)); });
  for (int i = 0; i < 40; ++i) EXPECT_EQ(steps[i].pose.state, State::Searching) << "frame " << i;
}

// ---------------------------------------------------------------------------
// Confidence: coasting, distractors

TEST(HybridConfidence, CoastingWhileHiddenIsTheUnsurePrediction) {
  HybridTracker tr;
  constexpr int kHide = 25;  // frames 25 and 26 have no boat
  const auto frame = [&](int i) {
    return i == kHide || i == kHide + 1 ? water_frame(i) : boat_frame(i, boat(i));
  };
  const auto steps = run(tr, 32, frame);
  SCOPED_TRACE(describe(steps));
  ASSERT_EQ(steps[kHide - 1].pose.state, State::Tracking);
  ASSERT_GE(steps[kHide - 1].pose.confidence, 0.5);
  for (int i : {kHide, kHide + 1}) {
    const Pose &p = steps[i].pose;
    ASSERT_EQ(p.state, State::Tracking) << "frame " << i << " should coast";
    EXPECT_LT(p.confidence, 0.5) << "frame " << i;
    // The prediction: the constant velocity carries it to where the boat
    // would be.
    EXPECT_LE(err(p, boat(i)), 3.0) << "frame " << i;
  }
  EXPECT_LT(steps[kHide + 1].pose.confidence, steps[kHide].pose.confidence);
  // Found again, sure again (within a few frames).
  for (int i = kHide + 2; i < 32; ++i) {
    ASSERT_EQ(steps[i].pose.state, State::Tracking) << "frame " << i;
    EXPECT_LE(err(steps[i].pose, boat(i)), kTol) << "frame " << i;
  }
  EXPECT_GE(steps[31].pose.confidence, 0.5);
}

TEST(HybridConfidence, LowerOnAnOversizedBlobThanOnTheBoat) {
  // The boat is tracked; then it is hidden and a red blob 2.5x its size
  // appears inside the gate, at the prediction. That is not the boat: it is
  // either rejected (coasting, confidence < 0.5) or, if taken, less sure than
  // the boat was.
  HybridTracker tr;
  constexpr int kSwap = 25;
  const auto frame = [&](int i) {
    if (i < kSwap) return boat_frame(i, boat(i));
    synth::Ellipse big = boat(i);
    big.a *= 2.5;
    big.b *= 2.5;
    return boat_frame(i, big);
  };
  const auto steps = run(tr, kSwap + 3, frame);
  SCOPED_TRACE(describe(steps));
  ASSERT_EQ(steps[kSwap - 1].pose.state, State::Tracking);
  const double on_boat = steps[kSwap - 1].pose.confidence;
  ASSERT_GE(on_boat, 0.5);
  for (int i = kSwap; i < kSwap + 3; ++i) {
    EXPECT_LT(steps[i].pose.confidence, 0.5) << "frame " << i;
    EXPECT_LT(steps[i].pose.confidence, on_boat) << "frame " << i;
  }
}

// ---------------------------------------------------------------------------
// The motion model over timestamps

TEST(HybridMotion, BeforeItStartsTheModelIsAtTheOriginWithUnitNoise) {
  MotionModel m;
  EXPECT_FALSE(m.started());
  EXPECT_EQ(m.position(), cv::Point2d(0, 0));
  EXPECT_EQ(m.velocity(), cv::Point2d(0, 0));
  EXPECT_EQ(m.length(), 1.0);
  EXPECT_DOUBLE_EQ(m.distance2({3, 4}), 25.0);
  EXPECT_DOUBLE_EQ(m.position_sigma(), 1.0);
  m.predict(1'000'000'000);  // nothing to move
  m.correct({50, 60}, 10);
  EXPECT_EQ(m.position(), cv::Point2d(0, 0));
}

TEST(HybridMotion, KalmanPredictsAcrossATimestampGap) {
  MotionModel m;
  const double v = 300.0;  // px/s along x
  m.start({100, 100}, 20, 0);
  int64_t t = 0;
  for (int k = 1; k <= 10; ++k) {
    t = k * kDt;
    m.predict(t);
    m.correct({100 + v * t * 1e-9, 100}, 20);
  }
  EXPECT_NEAR(m.velocity().x, v, 30.0);
  EXPECT_NEAR(m.velocity().y, 0.0, 10.0);
  const int64_t later = t + 200'000'000;
  m.predict(later);
  EXPECT_EQ(m.time(), later);
  EXPECT_NEAR(m.position().x, 100 + v * later * 1e-9, 3.0);
  EXPECT_NEAR(m.position().y, 100.0, 3.0);
  EXPECT_NEAR(m.length(), 20.0, 1.0);
  // The truth after the gap is inside the gate.
  EXPECT_LT(m.distance2({100 + v * later * 1e-9, 100}), 1.0);
}

TEST(HybridMotion, GapLongerThanMaxStepForgetsTheVelocity) {
  MotionModel m;
  m.start({100, 100}, 20, 0);
  int64_t t = 0;
  for (int k = 1; k <= 10; ++k) {
    t = k * kDt;
    m.predict(t);
    m.correct({100 + 300.0 * t * 1e-9, 100}, 20);
  }
  const cv::Point2d last = m.position();
  m.predict(t + 1'500'000'000);  // 1.5 s > kMaxStep
  EXPECT_NEAR(m.position().x, last.x, 0.5);
  EXPECT_NEAR(m.position().y, last.y, 0.5);
  EXPECT_NEAR(m.velocity().x, 0.0, 1e-9);
  EXPECT_NEAR(m.velocity().y, 0.0, 1e-9);
  // ...and the uncertainty grew to cover what the boat may have done.
  EXPECT_GT(m.position_sigma(), 20.0);
}

TEST(HybridMotion, TrackerAssociatesAcrossA200msGap) {
  HybridTracker tr;
  // 10 px/frame (300 px/s): across the 200 ms gap the boat moves 60 px, twice
  // its own length (28 px). On the frame after the gap a second red hull lies
  // where a tracker counting frames, not time, would expect the boat (10 px
  // on): the track must stay on the boat.
  constexpr int kGapAt = 15, kN = 20;
  constexpr int64_t kGap = 200'000'000;
  const auto t = [&](int i) { return i * kDt + (i >= kGapAt ? kGap - kDt : 0); };
  const auto pos = [&](int i) {
    synth::Ellipse e = boat(0, 10.0, 0.0, 20.3, 120.6);
    e.cx += 10.0 * double(t(i)) / double(kDt);
    return e;
  };
  synth::Ellipse decoy = pos(kGapAt - 1);
  decoy.cx += 10.0;
  decoy.cy += 3.0;
  const auto frame = [&](int i) {
    cv::Mat f = boat_frame(i, pos(i));
    if (i == kGapAt) synth::paint_ellipse(f, decoy, kRed);
    return f;
  };
  const auto steps = run(tr, kN, frame, t);
  SCOPED_TRACE(describe(steps));
  ASSERT_EQ(steps[kGapAt - 1].pose.state, State::Tracking);
  const std::string before = steps[kGapAt - 1].reason;
  for (int i = kGapAt; i < kN; ++i) {
    ASSERT_EQ(steps[i].pose.state, State::Tracking) << "frame " << i;
    EXPECT_LE(err(steps[i].pose, pos(i)), kTol) << "frame " << i;
    EXPECT_EQ(steps[i].reason, before) << "frame " << i << ": the track restarted";
  }
  // Associated, not coasted: confident on the frame after the gap.
  EXPECT_GE(steps[kGapAt].pose.confidence, 0.5);
  const double jump = pos(kGapAt).cx - pos(kGapAt - 1).cx;
  EXPECT_NEAR(jump, 60.0, 0.01);
}

namespace {

// The boat moves at 90 px/s until frame 19, then `gap` passes and it is
// where it was last seen, with a second red hull where constant velocity
// would put it after the gap. Returns the poses of the 4 frames after the
// gap and the two hulls.
struct GapRun {
  std::vector<Step> steps;
  synth::Ellipse boat, decoy;
};

GapRun run_gap(int64_t gap) {
  constexpr int kGapAt = 20;
  GapRun g;
  g.boat = boat(kGapAt - 1);
  g.decoy = g.boat;
  g.decoy.cx += 90.0 * gap * 1e-9;
  g.decoy.cy += 30.0 * gap * 1e-9;
  HybridTracker tr;
  const auto t = [&](int i) { return i * kDt + (i >= kGapAt ? gap - kDt : 0); };
  const auto frame = [&](int i) {
    if (i < kGapAt) return boat_frame(i, boat(i));
    cv::Mat f = boat_frame(i, g.boat);
    synth::paint_ellipse(f, g.decoy, kRed);
    return f;
  };
  const auto steps = run(tr, kGapAt + 4, frame, t);
  EXPECT_EQ(steps[kGapAt - 1].pose.state, State::Tracking);
  g.steps.assign(steps.begin() + kGapAt, steps.end());
  return g;
}

}  // namespace

TEST(HybridMotion, TrackerAfterAGapLongerThanOneSecondExpectsTheBoatWhereItWas) {
  // 1.5 s > kMaxStep: the velocity is forgotten, the prediction is the last
  // position, and the boat is followed there, not the hull 135 px on.
  const GapRun g = run_gap(1'500'000'000);
  SCOPED_TRACE(describe(g.steps));
  for (size_t i = 0; i < g.steps.size(); ++i) {
    ASSERT_EQ(g.steps[i].pose.state, State::Tracking) << "frame " << i << " after the gap";
    EXPECT_LE(err(g.steps[i].pose, g.boat), kTol) << "frame " << i << " after the gap";
    EXPECT_EQ(g.steps[i].reason, "acquired") << "the track restarted";
  }
}

TEST(HybridMotion, TrackerAfterAGapShorterThanOneSecondKeepsTheVelocity) {
  // The control of the test above: 0.9 s < kMaxStep keeps the velocity, so
  // the hull at the constant-velocity prediction is taken.
  const GapRun g = run_gap(900'000'000);
  SCOPED_TRACE(describe(g.steps));
  ASSERT_EQ(g.steps[0].pose.state, State::Tracking);
  EXPECT_LE(err(g.steps[0].pose, g.decoy), kTol);
}

TEST(HybridMotion, EstimatorUsesTimestampsNotFrameCounts) {
  // The same motion in px/s, sampled at 30 fps (3 px per frame) and at 15 fps
  // with timestamps twice as far apart (6 px per frame): tracked the same.
  const auto run_at = [](int n, double scale) {
    PoseEstimator est;
    std::vector<std::pair<Pose, synth::Ellipse>> out;
    for (int i = 0; i < n; ++i) {
      const synth::Ellipse e = boat(i, 3.0 * scale, 1.0 * scale);
      const Pose p = est.process(bgr_view(boat_frame(i, e)), Settings(),
                                 int64_t(std::llround(i * kDt * scale)));
      out.push_back({p, e});
    }
    return out;
  };
  const int n = 20;
  const auto a = run_at(n, 1.0), b = run_at(n, 2.0);
  for (int i = 0; i < n; ++i) {
    EXPECT_EQ(a[i].first.state, b[i].first.state) << "frame " << i;
    if (a[i].first.tracking()) {
      EXPECT_LE(err(a[i].first, a[i].second), kTol) << "frame " << i;
    }
    if (b[i].first.tracking()) {
      EXPECT_LE(err(b[i].first, b[i].second), kTol) << "frame " << i;
    }
  }
  EXPECT_TRUE(a[n - 1].first.tracking());
  EXPECT_TRUE(b[n - 1].first.tracking());
}

TEST(HybridMotion, EstimatorWithoutTimestampsAssumes30fps) {
  // No timestamps at all: frames are taken to be 1/30 s apart; the boat is
  // acquired and followed.
  PoseEstimator est;
  Pose last;
  for (int i = 0; i < 15; ++i) last = est.process(bgr_view(boat_frame(i, boat(i))), Settings());
  ASSERT_TRUE(last.tracking());
  EXPECT_LE(err(last, boat(14)), kTol);
}

TEST(HybridMotion, EstimatorDiscontinuityKeepsTheTrack) {
  // A DISCONT (the camera jumped in time): the boat is where it was; the
  // velocity is forgotten so the track does not run off, and the boat is
  // still followed.
  PoseEstimator est;
  for (int i = 0; i < 15; ++i) est.process(bgr_view(boat_frame(i, boat(i))), Settings(), i * kDt);
  est.discontinuity();
  const int64_t t = 14 * kDt + 700'000'000;
  const Pose p = est.process(bgr_view(boat_frame(15, boat(14))), Settings(), t);
  ASSERT_TRUE(p.tracking());
  EXPECT_LE(err(p, boat(14)), kTol);
}

// ---------------------------------------------------------------------------
// Bad input

namespace {

// A frame of uniform random colour.
cv::Mat noise_frame(cv::RNG &rng) {
  cv::Mat f(kSize, CV_8UC3);
  rng.fill(f, cv::RNG::UNIFORM, 0, 256);
  return f;
}

void expect_sane(const Pose &p, const cv::Size &size, const std::string &what) {
  EXPECT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.confidence)) << what;
  EXPECT_TRUE(p.state == State::Searching || p.state == State::Lost || p.state == State::Tracking)
      << what << ": " << state_name(p.state);
  if (p.tracking()) {
    EXPECT_TRUE(p.x >= 0 && p.y >= 0 && p.x <= size.width - 1 && p.y <= size.height - 1)
        << what << ": (" << p.x << ", " << p.y << ")";
  }
  EXPECT_GE(p.confidence, 0.0) << what;
  EXPECT_LE(p.confidence, 1.0) << what;
}

}  // namespace

TEST(HybridBadInput, OneByOneFrame) {
  HybridTracker tr;
  for (int i = 0; i < 8; ++i) {
    for (const cv::Scalar &c : {cv::Scalar(0, 0, 0), cv::Scalar(30, 30, 210)}) {
      const cv::Mat f(1, 1, CV_8UC3, c);
      const Pose p = tr.step(f, i * kDt, Settings(), std::nullopt);
      expect_sane(p, f.size(), "1x1 frame " + std::to_string(i));
      EXPECT_FALSE(p.tracking());
    }
  }
  // A click on it too.
  const Pose p = tr.step(cv::Mat(1, 1, CV_8UC3, cv::Scalar(30, 30, 210)), 9 * kDt, Settings(),
                         cv::Rect(0, 0, 1, 1));
  expect_sane(p, {1, 1}, "1x1 frame with a click");
}

TEST(HybridBadInput, AllBlackFrame) {
  HybridTracker tr;
  const cv::Mat f(kSize, CV_8UC3, cv::Scalar::all(0));
  for (int i = 0; i < 10; ++i) {
    const Pose p = tr.step(f, i * kDt, Settings(), std::nullopt);
    expect_sane(p, kSize, "black frame " + std::to_string(i));
    EXPECT_EQ(p.state, State::Searching) << "frame " << i;
  }
  const Pose p = tr.step(f, 10 * kDt, Settings(), cv::Rect(100, 100, 40, 40));
  EXPECT_EQ(p.state, State::Searching);
  EXPECT_EQ(tr.last_selection(), SelectionResult::NothingThere);
}

TEST(HybridBadInput, AllRedFrameIsNoBoat) {
  // The whole frame is one red blob, larger than a plausible boat.
  HybridTracker tr;
  const cv::Mat f(kSize, CV_8UC3, kRed);
  for (int i = 0; i < 10; ++i) {
    const Pose p = tr.step(f, i * kDt, Settings(), std::nullopt);
    expect_sane(p, kSize, "red frame " + std::to_string(i));
    EXPECT_FALSE(p.tracking()) << "frame " << i << ": a frame-sized blob taken for the boat";
  }
}

TEST(HybridBadInput, AllRedFrameAfterTracking) {
  // Tracking the boat, then the whole frame turns red: no pose on it.
  HybridTracker tr;
  for (int i = 0; i < 15; ++i) tr.step(boat_frame(i, boat(i)), i * kDt, Settings(), std::nullopt);
  const cv::Mat red(kSize, CV_8UC3, kRed);
  for (int i = 15; i < 25; ++i) {
    const Pose p = tr.step(red, i * kDt, Settings(), std::nullopt);
    expect_sane(p, kSize, "red frame " + std::to_string(i));
    if (p.tracking()) {
      EXPECT_LT(p.confidence, 0.5) << "frame " << i;
    }
  }
}

TEST(HybridBadInput, RandomColourNoise) {
  HybridTracker tr;
  cv::RNG rng(12345);
  for (int i = 0; i < 20; ++i) {
    const Pose p = tr.step(noise_frame(rng), i * kDt, Settings(), std::nullopt);
    expect_sane(p, kSize, "noise frame " + std::to_string(i));
  }
  // A selection in noise: whatever it picks, the pose is inside the frame.
  expect_sane(tr.step(noise_frame(rng), 20 * kDt, Settings(), cv::Rect(150, 110, 20, 20)), kSize,
              "noise with a selection");
}

// Uniform colour noise, new every frame, once made the tracker follow random
// red specks with confidence up to 0.73: the motion proof ratcheted up on the
// jitter of unrelated blobs and the clutter in the gate did not count.
TEST(HybridBadInput, RandomColourNoiseIsNeverConfident) {
  HybridTracker tr;
  cv::RNG rng(12345);
  for (int i = 0; i < 20; ++i) {
    const Pose p = tr.step(noise_frame(rng), i * kDt, Settings(), std::nullopt);
    EXPECT_LT(p.confidence, 0.5) << "frame " << i << " (" << state_name(p.state) << " at " << p.x
                                 << ", " << p.y << ", length " << p.width << ")";
  }
}

TEST(HybridBadInput, SizeChangesAndBackwardTimestamps) {
  // Frames of changing sizes and timestamps that go back, through the
  // estimator: no crash, sane poses.
  PoseEstimator est;
  const int64_t ts[] = {0, kDt, 5 * kDt, 2 * kDt, 0, 100 * kDt, 99 * kDt};
  int k = 0;
  for (const cv::Size &size : {kSize, cv::Size(1, 1), cv::Size(3, 2), cv::Size(640, 360), kSize}) {
    for (int64_t t : ts) {
      const cv::Mat f = synth::scene(size, boat(k, 3, 1, size.width / 3.0, size.height / 2.0),
                                     uint32_t(k + 1));
      expect_sane(est.process(bgr_view(f), Settings(), t), size,
                  std::to_string(size.width) + "x" + std::to_string(size.height));
      ++k;
    }
  }
}
