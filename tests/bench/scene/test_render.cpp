// Unit tests of the scene renderer and the suite (render.h, suite.h).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>

#include "render.h"
#include "suite.h"

namespace usvpose::scene {
namespace {

constexpr double kPi = 3.14159265358979323846;
const cv::Size kSmall(320, 180);

Scene still_scene(const CameraPose &pose, double hfov = 1.2) {
  Scene s;
  s.name = "still";
  s.hfov = hfov;
  s.conditions.clouds = 0;
  s.conditions.swell = 0;
  s.boat = Path({0, 0, 0, 0}, {{10, 0, 0}});
  s.camera = [pose](double, const Path &) { return pose; };
  return s;
}

// Shoelace area and centroid of a polygon.
double polygon_area(const std::vector<cv::Point2d> &p, cv::Point2d *centroid = nullptr) {
  double a = 0, cx = 0, cy = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    const cv::Point2d &u = p[i], &v = p[(i + 1) % p.size()];
    const double c = u.x * v.y - v.x * u.y;
    a += c;
    cx += (u.x + v.x) * c;
    cy += (u.y + v.y) * c;
  }
  if (centroid) *centroid = cv::Point2d(cx / (3 * a), cy / (3 * a));
  return std::abs(a) / 2;
}

// --- geometry -----------------------------------------------------------------

TEST(Camera, PixelToWaterAndBackRoundTrips) {
  cv::RNG rng(7);
  int checked = 0;
  for (int c = 0; c < 200; ++c) {
    CameraPose p;
    p.position = {rng.uniform(-100.0, 100.0), rng.uniform(-100.0, 100.0), rng.uniform(0.5, 300.0)};
    p.yaw = rng.uniform(-kPi, kPi);
    p.pitch = rng.uniform(0.0, 1.5);
    p.roll = rng.uniform(-0.3, 0.3);
    const Camera cam(cv::Size(1920, 1080), rng.uniform(0.5, 1.8), p);
    for (int i = 0; i < 50; ++i) {
      const cv::Point2d px(rng.uniform(-0.5, 1919.5), rng.uniform(-0.5, 1079.5));
      cv::Vec3d w;
      if (!cam.cast_to_water(px, &w)) continue;
      EXPECT_EQ(w[2], 0.0);
      if (cv::norm(w - cam.centre()) > 5000) continue;  // near the horizon: ill-conditioned
      cv::Point2d back;
      ASSERT_TRUE(cam.project(w, &back));
      EXPECT_NEAR(back.x, px.x, 1e-6);
      EXPECT_NEAR(back.y, px.y, 1e-6);
      // and from the world point: project, cast back
      const cv::Vec3d q(w[0] + rng.uniform(-3.0, 3.0), w[1] + rng.uniform(-3.0, 3.0), 0);
      cv::Point2d qp;
      if (!cam.project(q, &qp)) continue;
      cv::Vec3d q2;
      ASSERT_TRUE(cam.cast_to_water(qp, &q2));
      EXPECT_LT(cv::norm(q2 - q), 1e-6) << "camera " << c << " point " << i;
      ++checked;
    }
  }
  EXPECT_GT(checked, 2000);
}

TEST(Camera, Conventions) {
  // Nadir, yaw 0: the picture's up is world +x, its right is world -y.
  CameraPose p;
  p.position = {5, 7, 20};
  const Camera cam(cv::Size(640, 360), 1.2, p);
  EXPECT_DOUBLE_EQ(cam.focal(), 320 / std::tan(0.6));
  cv::Point2d c, fwd, right;
  ASSERT_TRUE(cam.project({5, 7, 0}, &c));
  EXPECT_NEAR(c.x, 319.5, 1e-9);
  EXPECT_NEAR(c.y, 179.5, 1e-9);
  ASSERT_TRUE(cam.project({6, 7, 0}, &fwd));
  EXPECT_NEAR(fwd.x, 319.5, 1e-9);
  EXPECT_NEAR(fwd.y, 179.5 - cam.focal() / 20, 1e-9);
  ASSERT_TRUE(cam.project({5, 6, 0}, &right));
  EXPECT_NEAR(right.x, 319.5 + cam.focal() / 20, 1e-9);
  // Pitch 90 deg: the horizon runs through the principal point.
  p.pitch = kPi / 2;
  const Camera level(cv::Size(640, 360), 1.2, p);
  cv::Point2d far;
  ASSERT_TRUE(level.project({5 + 1e4, 7, 20}, &far));
  EXPECT_NEAR(far.y, 179.5, 1e-9);
  ASSERT_TRUE(level.project({5 + 1e4, 7, 0}, &far));  // 20 m down at 10 km
  EXPECT_NEAR(far.y, 179.5 + level.focal() * 20 / 1e4, 1e-6);
  EXPECT_FALSE(level.cast_to_water({319.5, 170}, nullptr));  // above the horizon
  EXPECT_TRUE(level.cast_to_water({319.5, 190}, nullptr));
  // Something behind the camera doesn't project.
  EXPECT_FALSE(level.project({-10, 7, 20}, nullptr));
}

TEST(Angles, Folding) {
  for (double a = -20; a < 20; a += 0.01) {
    const double t = fold_axis(a), h = fold_direction(a);
    EXPECT_GT(t, -kPi / 2);
    EXPECT_LE(t, kPi / 2);
    EXPECT_GT(h, -kPi);
    EXPECT_LE(h, kPi);
    EXPECT_NEAR(std::remainder(t - a, kPi), 0, 1e-9);
    EXPECT_NEAR(std::remainder(h - a, 2 * kPi), 0, 1e-9);
  }
  EXPECT_DOUBLE_EQ(fold_axis(-kPi / 2), kPi / 2);
  EXPECT_DOUBLE_EQ(fold_direction(-kPi), kPi);
}

TEST(Path, FollowsItsLegs) {
  const Path p({1, 2, 0.5, 0}, {{2, 10, 0}, {1, 10, kPi}, {2, 5, 0}});
  EXPECT_NEAR(p.at(1.9).speed, 10, 0.01);
  EXPECT_NEAR(p.at(4.9).speed, 5, 0.01);
  // the half turn: 180 deg/s for a second turns it by about pi
  EXPECT_NEAR(p.at(4.0).heading - p.at(1.9).heading, kPi, 0.15);
  // before t = 0 it came straight along its initial heading
  const BoatState a = p.at(-1), b = p.at(0);
  EXPECT_NEAR(b.x - a.x, 10 * std::cos(0.5), 1e-9);
  EXPECT_NEAR(b.y - a.y, 10 * std::sin(0.5), 1e-9);
  EXPECT_NEAR(b.x, 1, 1e-12);
  // continuity
  for (double t = 0; t < 5; t += 0.01) {
    const BoatState u = p.at(t), v = p.at(t + 0.01);
    EXPECT_LT(std::hypot(v.x - u.x, v.y - u.y), 0.11);
  }
}

// --- ground truth -----------------------------------------------------------------

TEST(Truth, NadirViewMatchesTheProjectedFootprint) {
  // Straight down from 20 m at the boat (heading +x): the visible boat is
  // the deck's outline plus the motor's top behind the transom.
  CameraPose pose;
  pose.position = {0, 0, 20};
  const cv::Size size(1920, 1080);
  const Scene s = still_scene(pose, 0.9);
  const Renderer r(s, size, 1);
  const Camera cam = r.camera_at(0);
  BoatPose boat;  // level, at the origin, heading 0
  const cv::Mat cov = r.boat_coverage(cam, boat, 0, 4);
  const Truth t = truth_from_coverage(cov, cam, boat);
  ASSERT_TRUE(t.visible);

  std::vector<cv::Point2d> deck;
  for (const cv::Vec3d &q : deck_outline(400)) {
    cv::Point2d px;
    ASSERT_TRUE(cam.project(boat.to_world(q), &px));
    deck.push_back(px);
  }
  cv::Point2d cd, cm;
  const double ad = polygon_area(deck, &cd);
  const MotorBox m = motor_box();
  std::vector<cv::Point2d> motor;
  for (const cv::Vec3d &q : {cv::Vec3d(m.x0, -m.w / 2, m.z1), cv::Vec3d(-0.6, -m.w / 2, m.z1),
                             cv::Vec3d(-0.6, m.w / 2, m.z1), cv::Vec3d(m.x0, m.w / 2, m.z1)}) {
    cv::Point2d px;
    ASSERT_TRUE(cam.project(boat.to_world(q), &px));
    motor.push_back(px);
  }
  const double am = polygon_area(motor, &cm);
  const double area = ad + am;
  const cv::Point2d centroid = (cd * ad + cm * am) / area;
  // The motor's sides and the hull's flare add a sliver in perspective.
  EXPECT_NEAR(t.area, area, 0.01 * area);
  // yaw 0: world +x (the bow) is up in the picture, the beam is along x
  EXPECT_NEAR(t.x, centroid.x, 0.02);  // symmetric across the beam
  EXPECT_NEAR(t.x, cam.principal().x, 0.02);
  EXPECT_NEAR(t.y, centroid.y, 0.3);
  // Bow toward world +x = up in the picture.
  EXPECT_NEAR(t.heading, -kPi / 2, 1e-9);
  EXPECT_NEAR(t.theta, kPi / 2, 1e-9);
  // The length in pixels: hull and motor (x from -0.73 to 0.6 m) at about
  // 20 m - deck height; the width is the beam.
  EXPECT_NEAR(t.bbox.height, (0.6 - m.x0) * cam.focal() / (20 - kFreeboard), 2);
  EXPECT_NEAR(t.bbox.width, kBoatBeam * cam.focal() / (20 - kFreeboard), 2);
  // The boat's centre (the origin) is at the principal point; the centroid
  // of its footprint a little toward the stern (the motor), i.e. down.
  EXPECT_GT(t.y, cam.principal().y);
  EXPECT_LT(t.y, cam.principal().y + 0.08 * cam.focal() / 20);
}

TEST(Truth, HeadingFollowsTheBow) {
  CameraPose pose;
  pose.position = {0, 0, 15};
  const Scene s = still_scene(pose);
  const Renderer r(s, kSmall, 1);
  const Camera cam = r.camera_at(0);
  for (double h = -3; h < 3.2; h += 0.5) {
    BoatPose boat;
    boat.heading = h;
    const Truth t = truth_from_coverage(r.boat_coverage(cam, boat, 0, 4), cam, boat);
    ASSERT_TRUE(t.visible);
    // nadir, yaw 0: world angle h shows as image angle -(h + pi/2)
    EXPECT_NEAR(std::remainder(t.heading - (-h - kPi / 2), 2 * kPi), 0, 1e-9);
    EXPECT_NEAR(std::remainder(t.theta - t.heading, kPi), 0, 1e-9);
  }
}

TEST(Truth, FrameTruthIsItsCoverage) {
  for (const char *name : {"trial4", "waves", "trial1", "distractor"}) {
    const auto s = make_scene(name, 5);
    ASSERT_TRUE(s);
    const Renderer r(*s, kSmall, 5);
    for (int i : {0, 37}) {
      const Frame f = r.render(i);
      const double t = double(i) / s->fps;
      // the frame's truth is exactly its coverage's
      const Truth a = truth_from_coverage(f.coverage, r.camera_at(t), r.boat_at(t));
      EXPECT_EQ(csv_row(i, a, f.ground), csv_row(i, f.truth, f.ground));
      // and agrees with the coverage rendered separately, 8 x 8 per pixel
      const cv::Mat fine = r.boat_coverage(r.camera_at(t), r.boat_at(t), t, 8);
      const Truth b = truth_from_coverage(fine, r.camera_at(t), r.boat_at(t));
      ASSERT_EQ(a.visible, b.visible) << name << " " << i;
      if (!a.visible) continue;
      EXPECT_NEAR(a.x, b.x, 0.1) << name << " " << i;
      EXPECT_NEAR(a.y, b.y, 0.1) << name << " " << i;
      EXPECT_NEAR(a.area, b.area, 0.02 * b.area + 0.3) << name << " " << i;
      EXPECT_LE(std::abs(a.bbox.x - b.bbox.x), 1);
      EXPECT_LE(std::abs(a.bbox.br().x - b.bbox.br().x), 1);
      EXPECT_DOUBLE_EQ(a.theta, b.theta);
      // coverage is a fraction, and the bbox holds all of it
      double lo, hi;
      cv::minMaxLoc(f.coverage, &lo, &hi);
      EXPECT_GE(lo, 0);
      EXPECT_LE(hi, 1 + 1e-6);
      EXPECT_NEAR(cv::sum(f.coverage(a.bbox))[0], a.area, 1e-3);
    }
  }
}

TEST(Truth, WavesHideTheHull) {
  // Seen low over a swell, crests in front hide parts of the hull that are
  // above the water where they are.
  auto s = make_scene("waves", 1);
  ASSERT_TRUE(s);
  const Renderer r(*s, cv::Size(960, 540), 1);
  int hidden_frames = 0, n = 0;
  double hidden = 0, total = 0;
  for (int i = 0; i < 300; i += 10, ++n) {
    const double t = i / 30.0;
    const Camera cam = r.camera_at(t);
    const BoatPose b = r.boat_at(t);
    const double all = cv::sum(r.boat_coverage(cam, b, t, 2, Occlusion::None))[0];
    const double surface = cv::sum(r.boat_coverage(cam, b, t, 2, Occlusion::Surface))[0];
    const double full = cv::sum(r.boat_coverage(cam, b, t, 2))[0];
    EXPECT_LE(surface, all + 1e-6);
    EXPECT_LE(full, surface + 1e-6);
    if (full < surface - 0.5) ++hidden_frames;
    hidden += surface - full;
    total += surface;
  }
  EXPECT_GT(hidden_frames, n / 4);
  EXPECT_GT(hidden, 0.01 * total);
  EXPECT_LT(hidden, 0.5 * total);
}

TEST(Csv, HeaderAndRows) {
  EXPECT_EQ(csv_header(),
            "frame,visible,x,y,theta,heading,bx,by,bw,bh,area,"
            "ground_x,ground_y,ground_heading,ground_theta,speed,range,"
            "camera_pitch,camera_roll,camera_hfov,camera_altitude,camera_yaw,"
            "camera_x,camera_y,world_x,world_y\n");
  Ground g;
  g.x = 12.5;
  g.y = -3.25;
  g.heading = -2.5;
  g.theta = fold_axis(-2.5);
  g.speed = 1.75;
  g.range = 20.125;
  g.camera.pitch = kPi / 4;
  g.camera.roll = -kPi / 180;
  g.camera.yaw = kPi / 2;
  g.hfov = 1.36;
  g.altitude = 10.5;
  g.camera_x = -101.25;
  g.camera_y = 0.00001;  // prints as 0, not -0 or 0.0000x
  g.world_x = 3.5;
  g.world_y = -7.125;
  const std::string ground =
      "12.5000,-3.2500,-2.500000,0.641593,1.7500,20.1250,45.000000,-1.000000,77.922260,10.5000,"
      "90.000000,-101.2500,0.0000,3.5000,-7.1250\n";
  // Not visible: the image columns are empty, the ground and camera columns are given.
  EXPECT_EQ(csv_row(7, Truth{}, g), "7,0,,,,,,,,,," + ground);
  Truth t;
  t.visible = true;
  t.x = 10.25;
  t.y = -0.0;
  t.theta = 1.5;
  t.heading = -1.6415926;
  t.bbox = cv::Rect(3, 4, 5, 6);
  t.area = 12.5;
  EXPECT_EQ(csv_row(0, t, g), "0,1,10.2500,0.0000,1.500000,-1.641593,3,4,5,6,12.5000," + ground);
  const std::string header = csv_header();
  EXPECT_EQ(std::count(header.begin(), header.end(), ','),
            std::count(ground.begin(), ground.end(), ',') + 11);
}

// --- the ground frame ---------------------------------------------------------------

TEST(Ground, NadirRightOfTheCentreIsPositiveY) {
  // Straight down from 20 m, yaw 0: forward is world +x, right is world -y.
  CameraPose p;
  p.position = {5, 7, 20};
  const Camera cam(cv::Size(640, 360), 1.2, p);
  BoatPose boat;
  boat.position = {5, 6, 0};  // 1 m toward world -y
  boat.heading = kPi / 2;     // toward world +y: to the left
  const Ground g = ground_truth(cam, boat, 2.5);
  EXPECT_NEAR(g.x, 0, 1e-12);
  EXPECT_NEAR(g.y, 1, 1e-12);
  EXPECT_NEAR(g.heading, -kPi / 2, 1e-12);
  EXPECT_NEAR(g.theta, kPi / 2, 1e-12);  // -pi/2 folds to +pi/2
  EXPECT_EQ(g.speed, 2.5);
  EXPECT_NEAR(g.range, std::sqrt(401.0), 1e-12);
  EXPECT_EQ(g.altitude, 20);
  EXPECT_EQ(g.hfov, 1.2);
  cv::Point2d px;
  ASSERT_TRUE(cam.project(boat.position, &px));
  EXPECT_GT(px.x, cam.principal().x + 10);  // right of the centre in the picture
  EXPECT_NEAR(px.y, cam.principal().y, 1e-9);
  // 3 m ahead: up in the picture, ground x = 3
  boat.position = {8, 7, 0};
  boat.heading = 0;
  const Ground a = ground_truth(cam, boat, 0);
  EXPECT_NEAR(a.x, 3, 1e-12);
  EXPECT_NEAR(a.y, 0, 1e-12);
  EXPECT_NEAR(a.heading, 0, 1e-12);
  ASSERT_TRUE(cam.project(boat.position, &px));
  EXPECT_LT(px.y, cam.principal().y - 10);
}

TEST(Ground, FollowsTheYawAndMatchesThePicture) {
  cv::RNG rng(3);
  for (int c = 0; c < 200; ++c) {
    CameraPose p;
    p.position = {rng.uniform(-50.0, 50.0), rng.uniform(-50.0, 50.0), rng.uniform(2.0, 60.0)};
    p.yaw = rng.uniform(-kPi, kPi);
    p.pitch = rng.uniform(0.0, 1.3);
    const Camera cam(cv::Size(640, 360), 1.2, p);
    BoatPose boat;
    const cv::Point2d px0(rng.uniform(0.0, 639.0), rng.uniform(0.0, 359.0));
    cv::Vec3d w;
    if (!cam.cast_to_water(px0, &w)) continue;
    boat.position = w;
    boat.heading = rng.uniform(-kPi, kPi);
    const Ground g = ground_truth(cam, boat, 1);
    // Without roll the camera's x axis is level: right of the centre
    // column in the picture is right of the look direction on the water.
    const double dx = px0.x - cam.principal().x;
    if (std::abs(dx) > 1) {
      EXPECT_EQ(dx > 0, g.y > 0) << c;
    }
    // The ground frame is the world turned by the yaw and mirrored:
    // rebuilding the world point from it gives it back.
    const double cy = std::cos(p.yaw), sy = std::sin(p.yaw);
    EXPECT_NEAR(p.position[0] + g.x * cy + g.y * sy, w[0], 1e-9);
    EXPECT_NEAR(p.position[1] + g.x * sy - g.y * cy, w[1], 1e-9);
    EXPECT_NEAR(std::remainder(g.heading + boat.heading - p.yaw, 2 * kPi), 0, 1e-9);
    EXPECT_GT(g.heading, -kPi);
    EXPECT_LE(g.heading, kPi);
    EXPECT_NEAR(std::remainder(g.theta - g.heading, kPi), 0, 1e-12);
    EXPECT_NEAR(g.range, cv::norm(w - p.position), 1e-9);
  }
  // Straight down with any yaw, the picture shows the ground frame with
  // forward up and right to the right: image angle = ground heading - pi/2.
  CameraPose pose;
  pose.position = {0, 0, 15};
  pose.yaw = 0.9;
  const Scene s = still_scene(pose);
  const Renderer r(s, kSmall, 1);
  const Camera cam = r.camera_at(0);
  for (double h = -3; h < 3.2; h += 0.5) {
    BoatPose boat;
    boat.heading = h;
    const Truth t = truth_from_coverage(r.boat_coverage(cam, boat, 0, 4), cam, boat);
    ASSERT_TRUE(t.visible);
    const Ground g = ground_truth(cam, boat, 0);
    EXPECT_NEAR(std::remainder(t.heading - (g.heading - kPi / 2), 2 * kPi), 0, 1e-9) << h;
  }
}

TEST(Ground, WorldPositionsAgreeWithTheGroundFrame) {
  // ground_x = (world - camera) . (cos yaw, sin yaw),
  // ground_y = (world - camera) . (sin yaw, -cos yaw), for any camera and boat.
  cv::RNG rng(11);
  for (int c = 0; c < 200; ++c) {
    CameraPose p;
    p.position = {rng.uniform(-300.0, 300.0), rng.uniform(-300.0, 300.0), rng.uniform(1.0, 80.0)};
    p.yaw = rng.uniform(-kPi, kPi);
    p.pitch = rng.uniform(0.0, 1.4);
    p.roll = rng.uniform(-0.2, 0.2);
    const Camera cam(cv::Size(640, 360), 1.2, p);
    BoatPose boat;
    boat.position = {rng.uniform(-300.0, 300.0), rng.uniform(-300.0, 300.0),
                     rng.uniform(-0.2, 0.2)};
    boat.heading = rng.uniform(-kPi, kPi);
    const Ground g = ground_truth(cam, boat, 1);
    EXPECT_EQ(g.camera_x, p.position[0]) << c;
    EXPECT_EQ(g.camera_y, p.position[1]) << c;
    EXPECT_EQ(g.world_x, boat.position[0]) << c;
    EXPECT_EQ(g.world_y, boat.position[1]) << c;
    const double dx = g.world_x - g.camera_x, dy = g.world_y - g.camera_y;
    const double yaw = g.camera.yaw;
    EXPECT_NEAR(g.x, dx * std::cos(yaw) + dy * std::sin(yaw), 1e-9) << c;
    EXPECT_NEAR(g.y, dx * std::sin(yaw) - dy * std::cos(yaw), 1e-9) << c;
  }
  // The same from the CSV's rounded columns (4 decimals, yaw 6 decimals in degrees),
  // on rendered frames of moving cameras.
  for (const char *name : {"trial2", "flyby"}) {
    const auto s = make_scene(name, 3);
    ASSERT_TRUE(s);
    const Renderer r(*s, kSmall, 3);
    for (int i : {0, 40}) {
      const Frame f = r.render(i);
      const std::string row = csv_row(i, f.truth, f.ground);
      std::vector<double> v;
      size_t a = 0;
      for (int col = 0; col < 26; ++col) {
        const size_t b = row.find_first_of(",\n", a);
        ASSERT_NE(b, std::string::npos);
        const std::string cell = row.substr(a, b - a);
        v.push_back(cell.empty() ? NAN : std::stod(cell));
        a = b + 1;
      }
      ASSERT_EQ(a, row.size()) << "26 columns";
      const double gx = v[11], gy = v[12], yaw = v[21] * kPi / 180;
      const double cx = v[22], cy = v[23], wx = v[24], wy = v[25];
      EXPECT_NEAR(gx, (wx - cx) * std::cos(yaw) + (wy - cy) * std::sin(yaw), 5e-4) << name << i;
      EXPECT_NEAR(gy, (wx - cx) * std::sin(yaw) - (wy - cy) * std::cos(yaw), 5e-4) << name << i;
      EXPECT_GT(std::hypot(wx - cx, wy - cy), 1.0) << name << i;
    }
  }
}

TEST(Ground, FramesCarryTheCameraAsRendered) {
  // waves: a shaking camera 1.5 m up over a steep swell (the boat heaves).
  for (const char *name : {"waves", "trial2", "fast"}) {
    const auto s = make_scene(name, 2);
    ASSERT_TRUE(s);
    const Renderer r(*s, kSmall, 2);
    double shake = 0, heave = 0;
    for (int i : {0, 11, 23}) {
      const Frame f = r.render(i);
      const double t = double(i) / s->fps;
      const Camera cam = r.camera_at(t);
      const BoatPose b = r.boat_at(t);
      const Ground &g = f.ground;
      EXPECT_EQ(g.camera.pitch, cam.pose().pitch);
      EXPECT_EQ(g.camera.roll, cam.pose().roll);
      EXPECT_EQ(g.camera.yaw, cam.pose().yaw);
      EXPECT_EQ(g.hfov, s->hfov);
      EXPECT_EQ(g.altitude, cam.centre()[2]);
      EXPECT_NEAR(g.range, cv::norm(b.position - cam.centre()), 1e-12);
      EXPECT_EQ(g.speed, s->boat.at(t).speed);
      // the shake is in it: not the scene's camera before the shake
      const CameraPose still = s->camera(t, s->boat);
      shake = std::max({shake, std::abs(g.camera.pitch - still.pitch),
                        std::abs(g.camera.roll - still.roll), std::abs(g.camera.yaw - still.yaw)});
      heave = std::max(heave, std::abs(b.position[2]));
      // the ground point is the hull centre's x, y
      const Ground e = ground_truth(cam, b, s->boat.at(t).speed);
      EXPECT_EQ(g.x, e.x);
      EXPECT_EQ(g.y, e.y);
      EXPECT_EQ(g.heading, e.heading);
      // the world positions are the camera centre's and the hull centre's
      EXPECT_EQ(g.camera_x, cam.centre()[0]);
      EXPECT_EQ(g.camera_y, cam.centre()[1]);
      EXPECT_EQ(g.world_x, b.position[0]);
      EXPECT_EQ(g.world_y, b.position[1]);
    }
    EXPECT_GT(shake, 1e-4) << name;
    if (std::string(name) == "waves") {
      EXPECT_GT(heave, 0.01);
    }
  }
}

// --- determinism -----------------------------------------------------------------

TEST(Determinism, SameSeedSameFramesOtherSeedOthers) {
  for (const char *name : {"trial2", "fast"}) {
    const auto s1 = make_scene(name, 11), s1b = make_scene(name, 11), s2 = make_scene(name, 12);
    const Renderer a(*s1, kSmall, 11), b(*s1b, kSmall, 11), c(*s2, kSmall, 12);
    std::string csv_a, csv_b, csv_c;
    int differing = 0;
    for (int i = 0; i < 6; ++i) {
      const Frame fa = a.render(i), fc = c.render(i);
      // b renders frames in another order: no state carries over
      const Frame fb = b.render(5 - i);
      const Frame fa2 = a.render(5 - i);
      EXPECT_EQ(cv::norm(fb.bgr, fa2.bgr, cv::NORM_INF), 0) << name << " frame " << 5 - i;
      EXPECT_EQ(csv_row(5 - i, fb.truth, fb.ground), csv_row(5 - i, fa2.truth, fa2.ground));
      csv_a += csv_row(i, fa.truth, fa.ground);
      csv_c += csv_row(i, fc.truth, fc.ground);
      if (cv::norm(fa.bgr, fc.bgr, cv::NORM_INF) > 0) ++differing;
    }
    EXPECT_EQ(differing, 6) << name;
    EXPECT_NE(csv_a, csv_c) << name;
  }
}

// --- the suite -----------------------------------------------------------------

TEST(Suite, HasTheRequiredScenes) {
  const std::vector<std::string> names = scene_names();
  EXPECT_GE(names.size(), 10u);
  const std::set<std::string> set(names.begin(), names.end());
  EXPECT_EQ(set.size(), names.size());
  for (const char *n : {"trial1", "trial2", "trial3", "trial4", "range", "glare", "distractor",
                        "fast", "exit"})
    EXPECT_TRUE(set.count(n)) << n;
  for (const std::string &n : names) {
    const auto s = make_scene(n, 1);
    ASSERT_TRUE(s) << n;
    EXPECT_EQ(s->name, n);
    EXPECT_GE(s->frames, 200);
    EXPECT_LE(s->frames, 600);
    EXPECT_GE(s->bitrate_kbps, 2000);
    EXPECT_LE(s->bitrate_kbps, 8000);
    EXPECT_FALSE(s->summary.empty());
  }
  EXPECT_FALSE(make_scene("no-such-scene", 1));
}

// Where the boat is, per scene, sampled every 10th frame at 1080p (coverage
// only, 2 x 2 per pixel, which is cheap).
struct Track {
  int frames = 0, visible = 0;
  double min_range = 1e9, max_range = 0, max_speed = 0, max_turn = 0, max_camera_speed = 0;
  bool sun_in_view = false, left_and_came_back = false;
  int people_passed = 0;      // distractors the hull's centre comes within 1.2 m of (its half length and
                              // 0.6 m) in the benchmark's 150 frames
  double least_drift = 1e9;   // m, the least a distractor moves over the scene
};

Track track(const std::string &name) {
  const auto s = make_scene(name, 1);
  const Renderer r(*s, cv::Size(1920, 1080), 1);
  Track k;
  int state = 0;  // 0 not seen, 1 seen, 2 seen then lost
  for (int i = 0; i < s->frames; i += 10) {
    const double t = double(i) / s->fps;
    const Camera cam = r.camera_at(t);
    const BoatPose b = r.boat_at(t);
    const Truth tr = truth_from_coverage(r.boat_coverage(cam, b, t, 2), cam, b);
    ++k.frames;
    if (tr.visible) {
      ++k.visible;
      if (state == 2) k.left_and_came_back = true;
      state = 1;
      const double range = cv::norm(b.position - cam.centre());
      k.min_range = std::min(k.min_range, range);
      k.max_range = std::max(k.max_range, range);
    } else if (state == 1) {
      state = 2;
    }
    const BoatState p = s->boat.at(t), q = s->boat.at(t + 0.05);
    k.max_speed = std::max(k.max_speed, p.speed);
    k.max_turn = std::max(k.max_turn, std::abs(q.heading - p.heading) / 0.05);
    k.max_camera_speed = std::max(
        k.max_camera_speed, cv::norm(r.camera_at(t + 0.05).centre() - cam.centre()) / 0.05);
    cv::Point2d sun;
    const Conditions &c = s->conditions;
    const cv::Vec3d dir(std::cos(c.sun_elevation) * std::cos(c.sun_azimuth),
                        std::cos(c.sun_elevation) * std::sin(c.sun_azimuth), std::sin(c.sun_elevation));
    if (cam.project(cam.centre() + dir * 1e6, &sun) && sun.x >= 0 && sun.x < 1920 && sun.y >= 0 &&
        sun.y < 1080)
      k.sun_in_view = true;
  }
  const double end = double(s->frames - 1) / s->fps;
  for (const Buoy &b : s->buoys) {
    k.least_drift = std::min(k.least_drift, cv::norm(b.at(end) - b.at(0)));
    double nearest = 1e9;
    for (int i = 0; i < std::min(s->frames, 150); ++i) {
      const double t = double(i) / s->fps;
      const BoatPose p = r.boat_at(t);
      nearest = std::min(nearest, cv::norm(cv::Vec2d(p.position[0], p.position[1]) - b.at(t)) - b.radius);
    }
    if (nearest < 1.2) ++k.people_passed;
  }
  return k;
}

TEST(Suite, ScenesAreWhatTheySay) {
  for (const std::string &n : scene_names()) {
    const Track k = track(n);
    SCOPED_TRACE(n);
    if (n == "exit") {
      EXPECT_TRUE(k.left_and_came_back);
      EXPECT_LT(k.visible, k.frames);
      EXPECT_GE(k.visible, k.frames / 3);
    } else {
      EXPECT_EQ(k.visible, k.frames);
    }
    if (n == "trial1") {
      EXPECT_LT(k.min_range, 5.5);
      EXPECT_GT(k.max_range, 20);
      EXPECT_LT(k.max_range, 25);
    }
    if (n == "trial2") {
      EXPECT_LT(k.min_range, 20);
      EXPECT_GT(k.max_range, 60);
      EXPECT_LT(k.max_range, 75);
      EXPECT_GT(k.max_camera_speed, 2);
    }
    if (n == "trial3") {
      EXPECT_GT(k.max_range, 90);
      EXPECT_LT(k.max_range, 110);
      EXPECT_LT(k.max_camera_speed, 0.5);
    }
    if (n == "trial4") {
      EXPECT_LT(k.max_range, 8);
      EXPECT_LT(k.max_speed, 0.1);
    }
    if (n == "range") {
      EXPECT_GT(k.min_range, 145);
      EXPECT_LT(k.max_range, 185);
      EXPECT_GT(k.max_range, 165);
    }
    if (n == "fast") {
      EXPECT_NEAR(k.max_speed, 10, 0.3);
      EXPECT_GT(k.max_turn, 170 * kPi / 180);
    }
    if (n == "flyby") {
      EXPECT_NEAR(k.max_camera_speed, 22, 0.5);
      EXPECT_LT(k.min_range, 35);
    }
    if (n == "rescue") {
      // Among people in the water who drift, and close to some of them.
      EXPECT_GT(k.least_drift, 0.3);
      EXPECT_GE(k.people_passed, 2);
    }
    if (n == "glare") {
      EXPECT_TRUE(k.sun_in_view);
    } else {
      EXPECT_FALSE(k.sun_in_view);
    }
  }
}

}  // namespace
}  // namespace usvpose::scene
