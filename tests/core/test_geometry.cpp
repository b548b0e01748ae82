// Core tests of the camera (src/camera.h: image <-> water), the pose on the
// water and the heading (src/heading.h): projection round trips for known
// cameras, the axis on the water at oblique views, the heading's sign from
// motion and from the hull, and its hysteresis.
#include <cmath>
#include <cstdint>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "camera.h"
#include "common.h"
#include "estimator.h"
#include "heading.h"
#include "tracker.h"

using namespace usvpose;

namespace {

const cv::Size kFrame(1920, 1080);

CameraInfo camera(double pitch, double roll = 0, double altitude = 20, double hfov = 78) {
  CameraInfo c;
  c.pitch = pitch;
  c.roll = roll;
  c.hfov = hfov;
  c.altitude = altitude;
  return c;
}

double direction_error(double a, double b) { return std::abs(std::remainder(a - b, 2 * M_PI)); }

}  // namespace

TEST(Camera, IncompleteIsUnknown) {
  CameraInfo c = camera(30);
  EXPECT_TRUE(c.complete());
  c.roll.reset();
  EXPECT_FALSE(c.complete());
  c = camera(30);
  c.altitude = NAN;
  EXPECT_FALSE(c.complete());
  EXPECT_FALSE(camera(90).complete());  // the horizon: no water below the centre
  EXPECT_FALSE(camera(30, 0, 0).complete());
}

TEST(Camera, NadirLooksStraightDown) {
  const GroundCamera cam(camera(0, 0, 20), kFrame);
  const cv::Point2d c((kFrame.width - 1) / 2.0, (kFrame.height - 1) / 2.0);
  const auto g = cam.to_ground(c);
  ASSERT_TRUE(g);
  EXPECT_NEAR(g->x, 0, 1e-9);
  EXPECT_NEAR(g->y, 0, 1e-9);
  // Image up is forward, image right is right; the focal length is
  // (W / 2) / tan(hfov / 2).
  const double f = 960 / std::tan(39 * M_PI / 180);
  const auto up = cam.to_ground(c + cv::Point2d(0, -100)), right = cam.to_ground(c + cv::Point2d(100, 0));
  ASSERT_TRUE(up && right);
  EXPECT_NEAR(up->x, 20 * 100 / f, 1e-9);
  EXPECT_NEAR(up->y, 0, 1e-9);
  EXPECT_NEAR(right->x, 0, 1e-9);
  EXPECT_NEAR(right->y, 20 * 100 / f, 1e-9);
}

TEST(Camera, PitchedCentreIsAltitudeTimesTanPitchAhead) {
  for (double pitch : {45.0, 85.0}) {
    const GroundCamera cam(camera(pitch, 0, 10), kFrame);
    const auto g = cam.to_ground(cv::Point2d(959.5, 539.5));
    ASSERT_TRUE(g);
    EXPECT_NEAR(g->x, 10 * std::tan(pitch * M_PI / 180), 1e-6) << pitch;
    EXPECT_NEAR(g->y, 0, 1e-9);
    // A plane 0.075 m up is seen nearer along the same ray.
    const auto h = cam.to_ground(cv::Point2d(959.5, 539.5), 0.075);
    EXPECT_NEAR(h->x, (10 - 0.075) * std::tan(pitch * M_PI / 180), 1e-6);
  }
}

TEST(Camera, AboveTheHorizonHasNoWater) {
  const GroundCamera cam(camera(85, 0, 10), kFrame);
  EXPECT_FALSE(cam.to_ground(cv::Point2d(959.5, 0)));  // 85 + 21.9 degrees: sky
  EXPECT_TRUE(cam.to_ground(cv::Point2d(959.5, 1079)));
}

TEST(Camera, RoundTripsForKnownCameras) {
  struct Case {
    double pitch, roll;
  };
  for (const Case k : {Case{0, 0}, Case{45, 0}, Case{85, 0}, Case{30, 12}, Case{60, -25}, Case{85, 5}}) {
    const GroundCamera cam(camera(k.pitch, k.roll, 15), kFrame);
    int tried = 0;
    for (int y = 0; y <= 1080; y += 120)
      for (int x = 0; x <= 1920; x += 160) {
        const cv::Point2d px(x, y);
        for (double h : {0.0, 0.075}) {
          const auto g = cam.to_ground(px, h);
          if (!g) continue;
          ++tried;
          const auto back = cam.to_image(*g, h);
          ASSERT_TRUE(back);
          EXPECT_NEAR(back->x, px.x, 1e-6) << k.pitch << " " << k.roll;
          EXPECT_NEAR(back->y, px.y, 1e-6) << k.pitch << " " << k.roll;
        }
      }
    EXPECT_GT(tried, 20) << k.pitch;
  }
}

TEST(Camera, RollTurnsThePicture) {
  // Rolled by r, a pixel right of the centre sees what an unrolled camera
  // sees at angle r (image x toward image y, the render's convention).
  const double r = 20;
  const GroundCamera flat(camera(0, 0, 10), kFrame), rolled(camera(0, r, 10), kFrame);
  const cv::Point2d c(959.5, 539.5);
  const auto a = rolled.to_ground(c + cv::Point2d(100, 0));
  const double rr = r * M_PI / 180;
  const auto b = flat.to_ground(c + cv::Point2d(100 * std::cos(rr), 100 * std::sin(rr)));
  ASSERT_TRUE(a && b);
  EXPECT_NEAR(a->x, b->x, 1e-6);
  EXPECT_NEAR(a->y, b->y, 1e-6);
}

TEST(Camera, DistortionIsUndoneOnPoints) {
  CameraInfo info = camera(40, 3, 12);
  info.distortion = std::array<double, 5>{-0.12, 0.03, 0.001, -0.0005, 0.0};
  const GroundCamera cam(info, kFrame), ideal(camera(40, 3, 12), kFrame);
  // A ground point seen through the lens lands elsewhere than through an
  // ideal one, and is cast back to the same point.
  const cv::Point2d g(14.0, -3.0);
  const auto px = cam.to_image(g), ipx = ideal.to_image(g);
  ASSERT_TRUE(px && ipx);
  EXPECT_GT(std::hypot(px->x - ipx->x, px->y - ipx->y), 1.0);
  const auto back = cam.to_ground(*px);
  ASSERT_TRUE(back);
  EXPECT_NEAR(back->x, g.x, 1e-3);
  EXPECT_NEAR(back->y, g.y, 1e-3);
}

TEST(Camera, LatitudeAndLongitudeNeedPositionAndHeading) {
  CameraInfo info = camera(30);
  EXPECT_FALSE(GroundCamera(info, kFrame).geodetic({100, 0}));
  info.latitude = 45.0;
  info.longitude = 7.0;
  EXPECT_FALSE(GroundCamera(info, kFrame).geodetic({100, 0}));
  info.heading = 0.0;  // looking north: forward is north, right is east
  const auto n = GroundCamera(info, kFrame).geodetic({1000, 0});
  ASSERT_TRUE(n);
  // A degree of latitude at 45 degrees is 111.132 km (WGS 84).
  EXPECT_NEAR((n->x - 45.0) * 111132.0, 1000.0, 1.0);
  EXPECT_NEAR(n->y, 7.0, 1e-12);
  info.heading = 90.0;  // looking east: right is south
  const auto s = GroundCamera(info, kFrame).geodetic({0, 1000});
  ASSERT_TRUE(s);
  EXPECT_NEAR((s->x - 45.0) * 111132.0, -1000.0, 1.0);
  EXPECT_NEAR(s->y, 7.0, 1e-9);
  // Directions turn with the camera's heading.
  EXPECT_NEAR(GroundCamera(info, kFrame).reported(0.1, false), M_PI / 2 + 0.1, 1e-12);
  EXPECT_NEAR(GroundCamera(info, kFrame).reported(0.1, true), M_PI / 2 + 0.1 - M_PI, 1e-12);
}

TEST(Camera, ImageDirectionsLaidOnTheWater) {
  // A line on the hull's middle plane, seen by the camera and laid back onto
  // the plane, has its own direction: for every view, roll, place and angle.
  struct Case {
    double pitch, roll;
  };
  for (const Case k : {Case{0, 0}, Case{45, 0}, Case{85, 0}, Case{30, 12}, Case{70, -20}}) {
    const double altitude = k.pitch >= 80 ? 1.8 : 6.0;
    const GroundCamera cam(camera(k.pitch, k.roll, altitude), kFrame);
    const cv::Point2d at(altitude * std::tan(k.pitch * M_PI / 180) + 0.3, 0.4);
    for (double theta : {-2.8, -1.2, -0.5, 0.3, 0.9, 1.5, 3.0}) {
      const auto a = cam.to_image(at, kHullMiddle);
      const auto b = cam.to_image(at + 0.05 * cv::Point2d(std::cos(theta), std::sin(theta)), kHullMiddle);
      ASSERT_TRUE(a && b);
      const auto back = cam.direction_on_ground(*a, std::atan2(b->y - a->y, b->x - a->x), kHullMiddle);
      ASSERT_TRUE(back);
      EXPECT_LT(direction_error(*back, theta), 2e-3) << k.pitch << " " << k.roll << " " << theta;
    }
  }
}

TEST(Course, FitsTheVelocityWithItsError) {
  Course c;
  EXPECT_FALSE(c.velocity());
  cv::RNG rng(3);
  for (int i = 0; i < 30; ++i)
    c.add(cv::Point2d(10 + 2.0 * i + rng.gaussian(0.5), 20 - 1.0 * i + rng.gaussian(0.5)),
          int64_t(i) * 33'333'333);
  const auto v = c.velocity();
  ASSERT_TRUE(v);
  EXPECT_NEAR(v->v.x, 60.0, 3.0);
  EXPECT_NEAR(v->v.y, -30.0, 3.0);
  EXPECT_LT(v->sigma, 3.0);
  EXPECT_GT(v->sigma, 0.2);
}

TEST(Heading, FromMotionPointsWhereTheBoatGoes) {
  for (double dir : {0.4, 0.4 + M_PI, -2.0, 1.2}) {
    HeadingFilter f;
    std::optional<double> h;
    for (int i = 0; i < 10; ++i) {
      HeadingCues c;
      c.axis = fold_axis(dir + 0.02);
      c.elongation = 3;
      c.length = 30;
      c.velocity = cv::Point2d(90 * std::cos(dir), 90 * std::sin(dir));
      c.velocity_sigma = 2;
      h = f.update(c, 1.0 / 30);
    }
    ASSERT_TRUE(h) << dir;
    EXPECT_LT(direction_error(*h, dir + 0.02), 1e-9) << dir;  // the axis, oriented
  }
}

TEST(Heading, SlowOrUncertainMotionSaysNothing) {
  HeadingFilter f;
  for (int i = 0; i < 60; ++i) {
    HeadingCues c;
    c.axis = 0.3;
    c.elongation = 3;
    c.length = 30;
    c.velocity = cv::Point2d(5, 1.5);  // 0.17 boat lengths per second
    c.velocity_sigma = 1;
    EXPECT_FALSE(f.update(c, 1.0 / 30));
    c.velocity = cv::Point2d(60, 18);
    c.velocity_sigma = 40;  // not above 3 sigma
    EXPECT_FALSE(f.update(c, 1.0 / 30));
  }
}

TEST(Heading, FromTheHullWithTheBoatStill) {
  HeadingFilter f;
  std::optional<double> h;
  for (int i = 0; i < 30; ++i) {
    HeadingCues c;
    c.axis = 0.7;
    c.elongation = 3;
    c.length = 40;
    c.hull = -0.8;  // the bow lies toward -axis
    h = f.update(c, 1.0 / 30);
    if (i < 5) {
      EXPECT_FALSE(h) << i;  // one look is not enough
    }
  }
  ASSERT_TRUE(h);
  EXPECT_LT(direction_error(*h, 0.7 - M_PI), 1e-9);
}

TEST(Heading, HysteresisKeepsItThroughAFewContraryFrames) {
  HeadingFilter f;
  auto cue = [](double vx) {
    HeadingCues c;
    c.axis = 0.0;
    c.elongation = 3;
    c.length = 30;
    c.velocity = cv::Point2d(vx, 0);
    c.velocity_sigma = 2;
    return c;
  };
  for (int i = 0; i < 30; ++i) f.update(cue(90), 1.0 / 30);
  // Three frames that say the opposite (a noisy velocity after a jump) do
  // not turn it round...
  std::optional<double> h;
  for (int i = 0; i < 3; ++i) h = f.update(cue(-90), 1.0 / 30);
  ASSERT_TRUE(h);
  EXPECT_LT(direction_error(*h, 0.0), 1e-9);
  // ...but a boat that really goes the other way turns it within a second.
  int turned = -1;
  for (int i = 0; i < 30 && turned < 0; ++i) {
    h = f.update(cue(-90), 1.0 / 30);
    if (h && direction_error(*h, M_PI) < 1e-9) turned = i;
  }
  EXPECT_GE(turned, 0);
}

TEST(Heading, FollowsATurningAxisWithoutFlipping) {
  HeadingFilter f;
  std::optional<double> h;
  for (int i = 0; i < 200; ++i) {
    const double dir = 0.05 * i;  // a full circle and a half in 200 frames
    HeadingCues c;
    c.axis = fold_axis(dir);
    c.elongation = 3;
    c.length = 30;
    c.velocity = cv::Point2d(90 * std::cos(dir), 90 * std::sin(dir));
    c.velocity_sigma = 2;
    h = f.update(c, 1.0 / 30);
    if (i > 5) {
      ASSERT_TRUE(h) << i;
      EXPECT_LT(direction_error(*h, dir), 1e-6) << i;
    }
  }
}

// A synthetic EMILY from above: a hull with a pointed bow and a dark motor
// off the stern, its bow toward `dir`.
cv::Mat emily(const cv::Point2d &at, double dir, double length) {
  cv::Mat f = synth::water(cv::Size(320, 240), 9);
  const double c = std::cos(dir), s = std::sin(dir), L = length / 2, B = length * 0.12;
  auto P = [&](double u, double v) {
    return cv::Point(int(std::lround(at.x + u * c - v * s)), int(std::lround(at.y + u * s + v * c)));
  };
  const std::vector<cv::Point> hull{P(-L, -B), P(0.35 * L, -B), P(L, 0), P(0.35 * L, B), P(-L, B)};
  cv::fillConvexPoly(f, hull, cv::Scalar(30, 30, 210));
  const std::vector<cv::Point> motor{P(-L - 0.15 * length, -0.3 * B), P(-L + 1, -0.3 * B),
                                     P(-L + 1, 0.3 * B), P(-L - 0.15 * length, 0.3 * B)};
  cv::fillConvexPoly(f, motor, cv::Scalar(10, 10, 12));
  return f;
}

TEST(Heading, StillSyntheticHullIsResolvedByTheTracker) {
  for (double dir : {0.5, 0.5 + M_PI, -1.3, 2.6}) {
    HybridTracker tr;
    std::optional<double> h;
    int tracked = 0;
    for (int i = 0; i < 40; ++i) {
      const Pose p = tr.step(emily({160.3, 120.6}, dir, 44), int64_t(i) * 33'333'333, Settings(),
                             i == 0 ? std::optional<cv::Rect>(cv::Rect(150, 110, 20, 20)) : std::nullopt);
      if (p.tracking()) ++tracked;
      h = p.heading;
    }
    EXPECT_GT(tracked, 30) << dir;
    ASSERT_TRUE(h) << dir;
    EXPECT_LT(direction_error(*h, dir), 0.2) << dir;
  }
}

TEST(Heading, MovingSyntheticBoatGetsHeadingAndVelocity) {
  HybridTracker tr;
  Pose p;
  const double dir = -0.6;
  for (int i = 0; i < 30; ++i) {
    const cv::Point2d at(80.2 + 3.0 * i * std::cos(dir), 180.4 + 3.0 * i * std::sin(dir));
    p = tr.step(emily(at, dir, 30), int64_t(i) * 33'333'333, Settings(), std::nullopt);
  }
  ASSERT_TRUE(p.tracking());
  ASSERT_TRUE(p.vx && p.vy);
  EXPECT_NEAR(*p.vx, 90 * std::cos(dir), 15);
  EXPECT_NEAR(*p.vy, 90 * std::sin(dir), 15);
  ASSERT_TRUE(p.heading);
  EXPECT_LT(direction_error(*p.heading, dir), 0.2);
}

TEST(Locate, GroundFieldsOnlyWithACompleteCamera) {
  PoseEstimator est;
  Geometry g;
  g.target = cv::Point2d(300, 40);
  Pose p;
  const double dir = 0.3;
  for (int i = 0; i < 30; ++i) {
    const cv::Point2d at(60.2 + 3.0 * i * std::cos(dir), 100.4 + 3.0 * i * std::sin(dir));
    if (i == 20) g.camera = camera(0, 0, 20, 60);
    p = est.process(test::bgr_view(emily(at, dir, 30)), Settings(), int64_t(i) * 33'333'333, g);
    if (i < 20) {
      EXPECT_FALSE(p.ground_x) << i;
    }
  }
  ASSERT_TRUE(p.tracking());
  ASSERT_TRUE(p.target_range_px);
  EXPECT_NEAR(*p.target_range_px, std::hypot(300 - p.x, 40 - p.y), 1e-9);
  ASSERT_TRUE(p.ground_x && p.ground_y && p.ground_theta && p.ground_heading && p.ground_speed);
  const GroundCamera cam(g.camera, cv::Size(320, 240));
  const auto at = cam.to_ground(cv::Point2d(p.x, p.y), kHullMiddle);
  EXPECT_NEAR(*p.ground_x, at->x, 0.05);
  EXPECT_NEAR(*p.ground_y, at->y, 0.05);
  // At nadir the image's x is the ground's y and the image's -y its x: an
  // image direction a is the ground direction a + pi/2.
  EXPECT_LT(direction_error(*p.ground_heading, dir + M_PI / 2), 0.2);
  // 90 px/s at 20 m with f = 160 / tan(30 deg) px.
  EXPECT_NEAR(*p.ground_speed, 90 * 20 / (160 / std::tan(M_PI / 6)), 1.0);
  ASSERT_TRUE(p.target_range && p.target_bearing);
  EXPECT_FALSE(p.latitude);
}

TEST(Locate, SpeedOverTheWaterNeedsTheDronesPosition) {
  // A drone flies north at 3 m/s over a boat that keeps pace with it: in the
  // picture the boat holds still. Relative to the nadir point its speed is
  // nil; with the drone's position in the stream it is 3 m/s over the water,
  // and the course says which way the bow is.
  const double m_per_deg = 111132.0;  // a degree of latitude at 45 N (WGS 84)
  for (bool with_position : {false, true}) {
    PoseEstimator est;
    Geometry g;
    g.camera = camera(0, 0, 20, 60);
    g.camera.heading = 0.0;  // forward is north, image up is north
    Pose p;
    for (int i = 0; i < 40; ++i) {
      const double t = i / 30.0;
      if (with_position) {
        g.camera.latitude = 45.0 + 3.0 * t / m_per_deg;
        g.camera.longitude = 14.0;
      }
      p = est.process(test::bgr_view(emily({160.3, 120.6}, -M_PI / 2, 30)), Settings(),
                      int64_t(i) * 33'333'333, g);
    }
    ASSERT_TRUE(p.tracking());
    ASSERT_TRUE(p.ground_speed) << with_position;
    if (with_position) {
      EXPECT_NEAR(*p.ground_speed, 3.0, 0.1);
      ASSERT_TRUE(p.heading && p.ground_heading && p.latitude && p.longitude);
      EXPECT_LT(direction_error(*p.heading, -M_PI / 2), 0.1);
      EXPECT_LT(direction_error(*p.ground_heading, 0.0), 0.1);  // north
      EXPECT_NEAR(*p.latitude, *g.camera.latitude, 0.5 / m_per_deg);  // under the drone
    } else {
      EXPECT_LT(*p.ground_speed, 0.1);
      EXPECT_FALSE(p.latitude);
    }
  }
}

TEST(Locate, TargetBearingAndRangeByHand) {
  // The boat at the centre of a nadir view, bow up the picture (forward);
  // 20 m up, f = 960 / tan(39 deg) px.
  const double f = 960 / std::tan(39 * M_PI / 180), d = 20 * 100 / f;
  auto pose = [] {
    Pose p;
    p.state = State::Tracking;
    p.x = 959.5;
    p.y = 539.5;
    p.theta = M_PI / 2;
    p.heading = -M_PI / 2;
    return p;
  };
  struct Case {
    cv::Point2d target;
    double bearing;  // + to starboard
  };
  auto locate_with = [](Pose &p, const Geometry &g) {
    std::optional<GroundCamera> cam;
    if (g.camera.complete()) cam.emplace(g.camera, kFrame);
    locate(p, cam ? &*cam : nullptr, g.target, std::nullopt);
  };
  for (const Case k : {Case{{1059.5, 539.5}, M_PI / 2},       // right of the bow: starboard beam
                       Case{{859.5, 639.5}, -3 * M_PI / 4},  // behind, to port
                       Case{{959.5, 339.5}, 0.0}}) {         // dead ahead
    Geometry g;
    g.target = k.target;
    Pose p = pose();
    locate_with(p, g);  // in the picture
    ASSERT_TRUE(p.target_bearing && p.target_range_px);
    EXPECT_NEAR(*p.target_bearing, k.bearing, 1e-9);
    EXPECT_NEAR(*p.target_range_px, std::hypot(k.target.x - 959.5, k.target.y - 539.5), 1e-9);
    EXPECT_FALSE(p.target_range);
    g.camera = camera(0, 0, 20);
    p = pose();
    locate_with(p, g);  // on the water
    ASSERT_TRUE(p.target_bearing && p.target_range && p.ground_heading);
    EXPECT_NEAR(*p.ground_heading, 0.0, 1e-6);  // forward
    EXPECT_NEAR(*p.target_bearing, k.bearing, 1e-6);
    EXPECT_NEAR(*p.target_range, d * std::hypot(k.target.x - 959.5, k.target.y - 539.5) / 100, 1e-6);
  }
  // No heading: a range but no bearing; not tracking: nothing.
  Geometry g;
  g.target = cv::Point2d(1059.5, 539.5);
  Pose p = pose();
  p.heading.reset();
  locate_with(p, g);
  EXPECT_FALSE(p.target_bearing);
  EXPECT_TRUE(p.target_range_px);
  p = Pose();
  p.state = State::Lost;
  locate_with(p, g);
  EXPECT_FALSE(p.target_range_px);
}

TEST(Heading, ComesSoonAfterAcquisitionFromTheHypothesisCourse) {
  // The frames a hypothesis was followed for before it became the track
  // count for its course: the heading does not wait for a new second of it.
  HybridTracker tr;
  const double dir = 0.9;
  int acquired = -1, known = -1;
  for (int i = 0; i < 40 && known < 0; ++i) {
    const cv::Point2d at(70.2 + 3.0 * i * std::cos(dir), 40.4 + 3.0 * i * std::sin(dir));
    const Pose p = tr.step(emily(at, dir, 30), int64_t(i) * 33'333'333, Settings(), std::nullopt);
    if (p.tracking() && acquired < 0) acquired = i;
    if (p.heading && known < 0) known = i;
  }
  ASSERT_GE(acquired, 0);
  ASSERT_GE(known, 0);
  EXPECT_LE(known - acquired, 6) << "acquired at " << acquired << ", heading from " << known;
}

TEST(Heading, VelocityIsUnknownAgainAfterADiscontinuity) {
  // A DISCONT forgets how the boat moved: its velocity is not reported again
  // until the track has been measured in as many frames as at its start.
  HybridTracker tr;
  const double dir = -0.6;
  auto frame = [&](int i) {
    const cv::Point2d at(80.2 + 3.0 * i * std::cos(dir), 180.4 + 3.0 * i * std::sin(dir));
    return emily(at, dir, 30);
  };
  Pose p;
  for (int i = 0; i < 25; ++i) p = tr.step(frame(i), int64_t(i) * 33'333'333, Settings(), std::nullopt);
  ASSERT_TRUE(p.tracking() && p.vx);
  tr.discontinuity();
  for (int i = 25; i < 25 + HybridTracker::kVelocityFrames; ++i) {
    p = tr.step(frame(i), int64_t(i) * 33'333'333, Settings(), std::nullopt);
    ASSERT_TRUE(p.tracking()) << i;
    EXPECT_FALSE(p.vx) << "frame " << i << " after the discontinuity";
  }
  for (int i = 25 + HybridTracker::kVelocityFrames; i < 32; ++i)
    p = tr.step(frame(i), int64_t(i) * 33'333'333, Settings(), std::nullopt);
  EXPECT_TRUE(p.vx);
}
