#include "suite.h"

#include <cmath>
#include <functional>
#include <utility>

namespace usvpose::scene {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180;

double smooth01(double v) {
  v = v < 0 ? 0 : (v > 1 ? 1 : v);
  return v * v * (3 - 2 * v);
}

// The boat's position averaged over the last `tau` seconds or so
// (exponential weights): where a following camera that lags looks.
cv::Vec3d lagged(const Path &p, double t, double tau) {
  double sx = 0, sy = 0, sw = 0;
  for (int i = 0; i < 90; ++i) {
    const double age = i * tau / 30.0;
    const double w = std::exp(-age / tau);
    const BoatState s = p.at(t - age);
    sx += w * s.x;
    sy += w * s.y;
    sw += w;
  }
  return {sx / sw, sy / sw, 0.1};
}

using Builder = std::function<Scene(cv::RNG &)>;

// Small seeded variations.
double jitter(cv::RNG &rng, double a) { return rng.uniform(-a, a); }

Scene trial1(cv::RNG &rng) {
  Scene s;
  s.summary = "paper trial 1: camera 1.8 m up at 85 deg from nadir, the boat goes from 4 m to 23 m away";
  s.conditions.swell = 0.05;
  s.conditions.swell_length = 8;
  s.conditions.ripple = 0.8;
  s.conditions.sun_elevation = 38 * kDeg;
  s.conditions.sun_azimuth = 2.3 + jitter(rng, 0.2);
  s.conditions.clouds = 0.25;
  s.conditions.shore_distance = 300;
  s.conditions.shake = 0.002;
  s.boat = Path({4.0, -0.8 + jitter(rng, 0.3), 0.15 + jitter(rng, 0.05), 0},
                {{2.0, 1.9, 0.22}, {2.5, 2.0, -0.3}, {2.5, 2.1, 0.25}, {3.0, 2.1, -0.12}});
  const double ph = rng.uniform(0.0, 2 * kPi);
  s.camera = [ph](double t, const Path &) {
    CameraPose p;
    p.position = {0.05 * std::sin(0.7 * t + ph), 0.08 * std::sin(0.45 * t + 2 * ph), 1.8};
    p.yaw = 0.0;
    p.pitch = 85 * kDeg;
    return p;
  };
  return s;
}

Scene trial2(cv::RNG &rng) {
  Scene s;
  s.summary = "paper trial 2: a moving drone climbing from 5 to 15 m follows the boat, which draws away from 14 m to 70 m";
  s.conditions.swell = 0.06;
  s.conditions.sun_elevation = 48 * kDeg;
  s.conditions.sun_azimuth = -2.0 + jitter(rng, 0.2);
  s.conditions.clouds = 0.3;
  s.conditions.shore_distance = 420;
  s.conditions.shake = 0.004;
  s.boat = Path({0, 0, jitter(rng, 0.1), 0},
                {{2.5, 8.0, 0.12}, {2.5, 8.5, -0.2}, {2.5, 8.5, 0.15}, {2.5, 8.0, -0.05}});
  const double swing = jitter(rng, 0.3);
  s.camera = [swing](double t, const Path &boat) {
    const double T = 10.0, u = smooth01(t / T);
    const double dist = 14 + 56 * u;  // horizontal distance to the boat
    const BoatState b = boat.at(t);
    const double dir = 0.0 + swing + 0.5 * std::sin(2 * kPi * t / T);  // behind and aside
    const cv::Vec3d eye(b.x - dist * std::cos(dir), b.y - dist * std::sin(dir), 5 + 10 * t / T);
    cv::Vec3d target = lagged(boat, t, 0.35);
    target[0] += 2.5 * std::sin(0.9 * t);
    return look_at(eye, target, 0.02 * std::sin(0.5 * t));
  };
  return s;
}

Scene trial3(cv::RNG &rng) {
  Scene s;
  s.summary = "paper trial 3: a static drone 30 m up, the boat goes from 30 m out to 100 m, moving cloud shadows";
  s.conditions.sun_elevation = 55 * kDeg;
  s.conditions.sun_azimuth = 1.0 + jitter(rng, 0.2);
  s.conditions.clouds = 0.55;
  s.conditions.cloud_speed = 9;
  s.conditions.shore_distance = 480;
  s.conditions.shake = 0.0015;
  s.boat = Path({30, -8 + jitter(rng, 1.0), 0.3 + jitter(rng, 0.05), 0},
                {{3.0, 7.5, 0.12}, {3.0, 8.0, -0.22}, {4.0, 8.5, 0.08}});
  s.camera = [](double t, const Path &) {
    CameraPose p;
    p.position = {0.1 * std::sin(0.4 * t), 0.1 * std::cos(0.3 * t), 30};
    p.yaw = 0.12;
    p.pitch = 63 * kDeg;
    return p;
  };
  return s;
}

Scene trial4(cv::RNG &rng) {
  Scene s;
  s.frames = 360;
  s.summary = "paper trial 4: close viewpoints all around a still boat (3-6 m away, 1-4.5 m up, a full circle)";
  s.conditions.sun_elevation = 42 * kDeg;
  s.conditions.sun_azimuth = 0.6 + jitter(rng, 0.3);
  s.conditions.clouds = 0.2;
  s.conditions.shore_distance = 220;
  s.conditions.swell = 0.03;
  s.conditions.shake = 0.003;
  s.boat = Path({0, 0, 0.4 + jitter(rng, 0.5), 0}, {{12.0, 0.05, 0.02}});
  const double phase = rng.uniform(0.0, 2 * kPi);
  s.camera = [phase](double t, const Path &boat) {
    const BoatState b = boat.at(t);
    const double a = phase + 2 * kPi * t / 12.0;
    const double r = 4.5 + 1.5 * std::sin(2 * kPi * t / 5.0);
    const double h = 2.75 + 1.75 * std::sin(2 * kPi * t / 7.0 + 1.0);
    const cv::Vec3d eye(b.x + r * std::cos(a), b.y + r * std::sin(a), h);
    cv::Vec3d target(b.x + 0.4 * std::sin(1.3 * t), b.y + 0.3 * std::cos(0.9 * t), 0.1);
    return look_at(eye, target, 0.03 * std::sin(0.8 * t));
  };
  return s;
}

Scene range(cv::RNG &rng) {
  Scene s;
  s.summary = "extreme range: a drone 25 m up watches the boat go from 150 m to 180 m away (about 8 px long at 1080p)";
  s.bitrate_kbps = 2500;
  s.conditions.sun_elevation = 50 * kDeg;
  s.conditions.sun_azimuth = 2.8 + jitter(rng, 0.2);
  s.conditions.clouds = 0.2;
  s.conditions.shore_distance = 420;
  s.conditions.shake = 0.0012;
  s.boat = Path({146, -24 + jitter(rng, 2.0), 0.45 + jitter(rng, 0.05), 0},
                {{4.0, 4.8, 0.0}, {2.5, 4.8, 0.3}, {3.5, 5.0, 0.0}});
  s.camera = [](double t, const Path &) {
    CameraPose p;
    p.position = {0.2 * std::sin(0.3 * t), 0.2 * std::sin(0.5 * t), 25};
    p.yaw = 0.0;
    p.pitch = 81.5 * kDeg;
    return p;
  };
  return s;
}

Scene glare(cv::RNG &rng) {
  Scene s;
  s.summary = "glare: looking into the low sun (in the picture), a glitter path on the water, white-balance cast, low saturation";
  s.bitrate_kbps = 6000;
  s.conditions.sun_elevation = 11 * kDeg;
  s.conditions.sun_azimuth = jitter(rng, 0.05);
  s.conditions.clouds = 0.1;
  s.conditions.ripple = 1.3;
  s.conditions.shore_distance = 900;
  s.conditions.exposure_drift = 0.12;
  s.conditions.noise = 2.5;
  s.conditions.shake = 0.002;
  s.boat = Path({34, -22 + jitter(rng, 1.0), kPi / 2 + 0.15, 0},
                {{3.5, 4.2, 0.0}, {2.5, 4.2, -0.25}, {4.0, 4.5, 0.05}});
  s.camera = [](double t, const Path &) {
    CameraPose p;
    p.position = {0, 0.1 * std::sin(0.3 * t), 10};
    p.yaw = 0.02 * std::sin(0.2 * t);
    p.pitch = 80.5 * kDeg;
    return p;
  };
  return s;
}

Scene distractor(cv::RNG &rng) {
  Scene s;
  s.summary = "distractors: the boat passes a red and an orange buoy, with red boats and roofs on the near shore";
  s.conditions.sun_elevation = 45 * kDeg;
  s.conditions.sun_azimuth = 2.6 + jitter(rng, 0.2);
  s.conditions.clouds = 0.3;
  s.conditions.shore_distance = 110;
  s.conditions.red_on_shore = true;
  s.conditions.tree_height = 9;
  s.conditions.shake = 0.002;
  s.buoys.push_back({{27.0, 1.6}, 0.24, {0.10f, 0.10f, 0.82f}});  // red
  s.buoys.push_back({{38.0, -5.5}, 0.22, {0.06f, 0.36f, 0.95f}});  // orange
  s.boat = Path({13, -7 + jitter(rng, 0.5), 0.55, 0},
                {{3.0, 3.2, 0.0}, {4.0, 3.2, 0.3}, {3.0, 3.2, -0.05}});
  s.camera = [](double t, const Path &) {
    CameraPose p;
    p.position = {0.1 * std::sin(0.5 * t), 0.1 * std::sin(0.35 * t), 9};
    p.yaw = 0.05;
    p.pitch = 74 * kDeg;
    return p;
  };
  return s;
}

Scene fast(cv::RNG &rng) {
  Scene s;
  s.summary = "fast manoeuvres on flood water: 10 m/s with 180 deg/s turns, a following drone 18 m up, motion blur";
  s.bitrate_kbps = 6000;
  s.conditions.water = Water::Flood;
  s.conditions.swell = 0.08;
  s.conditions.ripple = 1.2;
  s.conditions.sun_elevation = 52 * kDeg;
  s.conditions.sun_azimuth = -1.0 + jitter(rng, 0.2);
  s.conditions.clouds = 0.35;
  s.conditions.shore_distance = 260;
  s.conditions.wake = 1.3;
  s.conditions.shutter = 1.0 / 60;
  s.conditions.shake = 0.004;
  const double sg = rng.uniform(0.0, 1.0) < 0.5 ? 1 : -1;
  s.boat = Path({0, 0, 0, 0}, {{1.2, 10, 0},
                               {1.0, 10, sg * kPi},
                               {1.3, 10, 0},
                               {1.0, 10, -sg * kPi},
                               {0.8, 10, 0},
                               {2.0, 9, sg * kPi},
                               {1.2, 10, 0},
                               {1.5, 10, -sg * kPi}});
  s.camera = [](double t, const Path &boat) {
    const cv::Vec3d c = lagged(boat, t, 0.8);
    const cv::Vec3d eye(c[0] - 14, c[1] - 8, 18);
    return look_at(eye, lagged(boat, t, 0.25), 0.01 * std::sin(t));
  };
  return s;
}

Scene exit_reentry(cv::RNG &rng) {
  Scene s;
  s.summary = "exit and re-entry: a static drone 12 m up; the boat drives out of the picture, turns outside it and comes back";
  s.conditions.water = Water::Flood;
  s.conditions.swell = 0.05;
  s.conditions.sun_elevation = 40 * kDeg;
  s.conditions.sun_azimuth = 2.0 + jitter(rng, 0.2);
  s.conditions.clouds = 0.2;
  s.conditions.shore_distance = 200;
  s.conditions.shake = 0.002;
  s.boat = Path({24, 4 + jitter(rng, 0.5), 1.35, 0},
                {{3.2, 5.0, 0.0}, {3.6, 5.0, 0.88}, {3.2, 5.0, 0.0}});
  s.camera = [](double t, const Path &) {
    CameraPose p;
    p.position = {0.1 * std::sin(0.6 * t), 0.1 * std::sin(0.4 * t), 12};
    p.yaw = 0.0;
    p.pitch = 58 * kDeg;
    return p;
  };
  return s;
}

Scene waves(cv::RNG &rng) {
  Scene s;
  s.summary = "rough water: a steep 0.25 m swell seen from 1.5 m up at 85 deg, the boat 9-25 m away; crests hide parts of it";
  s.conditions.swell = 0.25;
  s.conditions.swell_length = 6;
  s.conditions.ripple = 1.7;
  s.conditions.sun_elevation = 30 * kDeg;
  s.conditions.sun_azimuth = 2.0 + jitter(rng, 0.2);
  s.conditions.clouds = 0.45;
  s.conditions.shore_distance = 350;
  s.conditions.shake = 0.005;
  s.boat = Path({9, -2 + jitter(rng, 0.5), 0.2, 0}, {{4.0, 1.8, 0.1}, {6.0, 1.6, -0.12}});
  s.camera = [](double t, const Path &) {
    CameraPose p;
    p.position = {0, 0.15 * std::sin(0.5 * t), 1.5 + 0.08 * std::sin(0.8 * t)};
    p.yaw = 0.1;
    p.pitch = 85 * kDeg;
    return p;
  };
  return s;
}

Scene nadir(cv::RNG &rng) {
  Scene s;
  s.summary = "nadir: looking straight down while climbing from 6 m to 40 m over the boat, which circles";
  s.conditions.sun_elevation = 62 * kDeg;
  s.conditions.sun_azimuth = 0.5 + jitter(rng, 0.3);
  s.conditions.clouds = 0.15;
  s.conditions.shake = 0.003;
  s.boat = Path({1.6, 0, kPi / 2, 0}, {{10.0, 1.8, 1.1}});
  const double yaw0 = rng.uniform(0.0, 2 * kPi);
  s.camera = [yaw0](double t, const Path &) {
    CameraPose p;
    p.position = {0.3 * std::sin(0.3 * t), 0.3 * std::cos(0.4 * t), 6 + 34 * smooth01(t / 10.0)};
    p.yaw = yaw0 + 0.08 * t;
    p.pitch = 0;
    return p;
  };
  return s;
}

Scene flyby(cv::RNG &rng) {
  Scene s;
  s.summary = "fly-by: a drone passes at 22 m/s, 15 m up, turning to keep the boat in view (90 m -> 28 m -> 80 m), motion blur";
  s.bitrate_kbps = 8000;
  s.conditions.sun_elevation = 58 * kDeg;
  s.conditions.sun_azimuth = 1.6 + jitter(rng, 0.2);
  s.conditions.clouds = 0.25;
  s.conditions.shore_distance = 500;
  s.conditions.shutter = 1.0 / 100;
  s.conditions.shake = 0.004;
  s.boat = Path({0, jitter(rng, 1.0), 0.2, 0}, {{5.0, 6.0, 0.1}, {5.0, 6.0, -0.1}});
  s.camera = [](double t, const Path &boat) {
    const cv::Vec3d eye(-85 + 22 * t, -10, 15);
    return look_at(eye, lagged(boat, t, 0.2));
  };
  return s;
}

Scene rescue(cv::RNG &rng) {
  Scene s;
  s.summary = "rescue: the boat goes to eight people in red and orange life vests drifting in the water, and passes within a metre of some";
  s.conditions.swell = 0.1;
  s.conditions.swell_length = 10;
  s.conditions.sun_elevation = 50 * kDeg;
  s.conditions.sun_azimuth = 2.2 + jitter(rng, 0.3);
  s.conditions.clouds = 0.3;
  s.conditions.shore_distance = 400;
  s.conditions.shake = 0.002;
  // A person in a vest, seen from above: the collar and shoulders, about
  // half a metre across (the boat is 1.2 m long). They drift with the
  // current, each a little differently (swimming, treading water).
  const cv::Vec2d current(0.12 * std::cos(rng.uniform(0.0, 2 * kPi)), 0.12 * std::sin(rng.uniform(0.0, 2 * kPi)));
  const cv::Vec2d spots[8] = {{29.5, -2.2}, {31.0, 0.6}, {33.5, -3.5}, {34.0, 2.5},
                              {36.5, -0.8}, {37.0, 4.5}, {39.5, 1.5}, {40.5, -4.0}};
  const cv::Vec3f red{0.10f, 0.10f, 0.82f}, orange{0.06f, 0.36f, 0.95f};
  for (int i = 0; i < 8; ++i) {
    Buoy b;
    b.position = spots[i] + cv::Vec2d(jitter(rng, 0.6), jitter(rng, 0.6));
    b.radius = 0.24 + jitter(rng, 0.04);
    b.colour = i % 2 ? orange : red;
    b.drift = current + cv::Vec2d(jitter(rng, 0.15), jitter(rng, 0.15));
    s.buoys.push_back(b);
  }
  // In fast, slows down among them, weaving from one to the next.
  s.boat = Path({24, -5.5 + jitter(rng, 0.5), 0.45 + jitter(rng, 0.05), 3.0},
                {{1.5, 3.0, 0.0}, {2.0, 1.4, 0.45}, {3.0, 1.2, -0.35}, {3.5, 1.8, 0.25}});
  s.camera = [](double t, const Path &) {
    CameraPose p;
    p.position = {0.15 * std::sin(0.4 * t), 0.2 * std::sin(0.3 * t), 20};
    p.yaw = 0.03 * std::sin(0.25 * t);
    p.pitch = 62 * kDeg;
    return p;
  };
  return s;
}

const std::vector<std::pair<std::string, Builder>> &registry() {
  static const std::vector<std::pair<std::string, Builder>> r = {
      {"trial1", trial1}, {"trial2", trial2}, {"trial3", trial3},   {"trial4", trial4},
      {"range", range},   {"glare", glare},   {"distractor", distractor}, {"fast", fast},
      {"exit", exit_reentry}, {"waves", waves}, {"nadir", nadir},   {"flyby", flyby},
      {"rescue", rescue},
  };
  return r;
}

}  // namespace

CameraPose look_at(const cv::Vec3d &eye, const cv::Vec3d &target, double roll) {
  const cv::Vec3d d = target - eye;
  CameraPose p;
  p.position = eye;
  p.yaw = std::atan2(d[1], d[0]);
  p.pitch = std::atan2(std::hypot(d[0], d[1]), -d[2]);
  p.roll = roll;
  return p;
}

std::vector<std::string> scene_names() {
  std::vector<std::string> n;
  for (const auto &e : registry()) n.push_back(e.first);
  return n;
}

std::optional<Scene> make_scene(const std::string &name, uint32_t seed) {
  for (size_t i = 0; i < registry().size(); ++i) {
    const auto &e = registry()[i];
    if (e.first != name) continue;
    cv::RNG rng(uint64_t(seed) * 0x9e3779b97f4a7c15ull + i + 1);
    Scene s = e.second(rng);
    s.name = name;
    return s;
  }
  return std::nullopt;
}

}  // namespace usvpose::scene
