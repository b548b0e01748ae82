// The benchmark scene renderer: the rescue boat EMILY (1.2 m x 0.28 m, red
// flotation, dark motor, white and black patches) as a 3D hull on water,
// seen by a pinhole camera on a drone, with its ground truth. OpenCV core
// and imgproc only; no GStreamer. See docs/scenes.md.
//
// World frame: x and y on the water plane, z up, water at z = 0 (the long
// swell moves the boat and hides its low parts, but the water is drawn on
// z = 0). Angles in the world are radians from +x toward +y.
//
// Camera frame (OpenCV's): x right, y down, z along the optical axis.
// Pixel coordinates: x right, y down, pixel centres at integers, so pixel
// (i, j) covers [i - 0.5, i + 0.5] x [j - 0.5, j + 0.5]; the principal point
// is the frame centre ((W - 1) / 2, (H - 1) / 2).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace usvpose::scene {

// ---------------------------------------------------------------------------
// Geometry.

struct CameraPose {
  cv::Vec3d position{0, 0, 10};  // m
  double yaw = 0;    // compass direction the camera looks toward
  double pitch = 0;  // from nadir: 0 looks straight down, pi/2 at the horizon
  double roll = 0;   // about the optical axis: x_cam' = cos r x_cam + sin r y_cam
};

class Camera {
 public:
  Camera() = default;
  // Focal length f = (W / 2) / tan(hfov / 2), square pixels.
  Camera(const cv::Size &size, double hfov, const CameraPose &pose);

  const cv::Size &size() const { return size_; }
  double focal() const { return f_; }
  double hfov() const { return hfov_; }
  // The pose it was made from (yaw, pitch and roll as given, shake included
  // when the renderer made it).
  const CameraPose &pose() const { return pose_; }
  cv::Point2d principal() const { return {cx_, cy_}; }
  const cv::Vec3d &centre() const { return c_; }
  // Rows: the camera's x (right), y (down) and z (forward) axes in the world.
  const cv::Matx33d &rotation() const { return r_; }

  cv::Vec3d to_camera(const cv::Vec3d &world) const { return r_ * (world - c_); }
  // Pixel of a world point; false when it is not in front of the camera
  // (camera z <= 1e-9). `depth` gets the camera z.
  bool project(const cv::Vec3d &world, cv::Point2d *px, double *depth = nullptr) const;
  // World direction of the ray through a pixel (camera z component 1, so
  // centre() + d * ray(px) is the point at depth d).
  cv::Vec3d ray(const cv::Point2d &px) const;
  // Where the pixel's ray meets the water plane z = 0; false above the
  // horizon (or when the camera is not above the water).
  bool cast_to_water(const cv::Point2d &px, cv::Vec3d *world) const;

 private:
  cv::Size size_;
  double f_ = 1, cx_ = 0, cy_ = 0, hfov_ = 0;
  CameraPose pose_;
  cv::Vec3d c_;
  cv::Matx33d r_ = cv::Matx33d::eye();
};

// Folds an angle into (-pi/2, pi/2] (an axis) and into (-pi, pi] (a direction).
double fold_axis(double a);
double fold_direction(double a);

// ---------------------------------------------------------------------------
// The boat.

struct BoatState {        // the boat's path at one time (from a Path)
  double x = 0, y = 0;     // m
  double heading = 0;      // bow direction, rad from +x toward +y
  double speed = 0;        // m/s
};

struct BoatPose {         // where the hull is: boat frame -> world
  // Boat frame: x toward the bow, y to port, z up; the static waterline is
  // z = 0 and the hull's centre (midway between bow and stern) is the origin.
  cv::Vec3d position;     // world position of the boat frame's origin
  double heading = 0;     // rad, from +x toward +y
  double pitch = 0;       // bow up positive
  double roll = 0;        // port side up positive
  cv::Matx33d rotation() const;  // boat frame -> world
  cv::Vec3d to_world(const cv::Vec3d &local) const { return position + rotation() * local; }
};

// EMILY's measures (m).
constexpr double kBoatLength = 1.2;
constexpr double kBoatBeam = 0.28;
constexpr double kFreeboard = 0.15;   // deck height above the waterline, midships
// The bow-stern axis used for theta and heading: the centreline at half the
// freeboard, from (-L/2, 0, kAxisHeight) (stern) to (+L/2, 0, kAxisHeight).
constexpr double kAxisHeight = 0.075;

// The deck's edge (the boat's outline seen from straight above, without the
// motor), boat coordinates, n points per side from stern to bow.
std::vector<cv::Vec3d> deck_outline(int n);
// The motor: a box behind the transom, [x0, x1] x [-w/2, w/2] x [z0, z1].
struct MotorBox {
  double x0, x1, w, z0, z1;
};
MotorBox motor_box();

// A boat path from a sequence of legs, each holding a target speed and yaw
// rate for some seconds; speed and yaw rate follow their targets with a
// 0.25 s lag. Before t = 0 the boat came along a straight line at its
// initial speed (so the wake exists at frame 0).
class Path {
 public:
  struct Leg {
    double duration;  // s
    double speed;     // m/s
    double yaw_rate;  // rad/s, positive from +x toward +y
  };
  Path() = default;
  Path(const BoatState &start, const std::vector<Leg> &legs);
  BoatState at(double t) const;
  double duration() const { return duration_; }

 private:
  static constexpr double kDt = 1.0 / 240.0;
  std::vector<BoatState> table_;
  BoatState start_;
  double duration_ = 0;
};

// ---------------------------------------------------------------------------
// The scene.

enum class Water { Lake, Flood };

struct Conditions {
  Water water = Water::Lake;
  double ripple = 1.0;          // slope of the small waves (1: light breeze)
  double swell = 0.0;           // amplitude of the long waves, m
  double swell_length = 12.0;   // their wavelength, m
  double wind_direction = 0.4;  // rad, where the waves go
  double sun_elevation = 0.75;  // rad above the horizon
  double sun_azimuth = 2.4;     // rad, from +x toward +y
  double clouds = 0.15;         // cover 0..1 (shadows on the water, clouds in the sky)
  double cloud_speed = 5.0;     // m/s
  double shore_distance = 350;  // m from the world origin (a circle); <= 0: none
  double tree_height = 14;      // m
  bool red_on_shore = false;    // red boats, kayaks and roofs on the shore
  double wake = 1.0;            // wake foam strength
  double exposure_drift = 0.06; // relative amplitude of slow exposure changes
  double noise = 1.8;           // sensor noise, sigma in 8-bit levels
  double shutter = 0.0;         // exposure time, s; > 0 renders motion blur
  double shake = 0.0;           // camera shake, rad (amplitude of the angular jitter)
  double glare_cast = 1.0;      // white-balance cast and desaturation when the sun is in view
};

struct Buoy {                   // a distractor: a red or orange floating ball
  cv::Vec2d position;           // m, at t = 0
  double radius = 0.22;         // m
  cv::Vec3f colour{0.08f, 0.30f, 0.92f};  // BGR albedo (orange)
  cv::Vec2d drift{0, 0};        // m/s: a moored buoy holds still; a person in the water drifts
  cv::Vec2d at(double t) const { return position + drift * t; }
};

struct Scene {
  std::string name;
  std::string summary;          // one line
  int frames = 300;
  int fps = 30;
  int bitrate_kbps = 4000;
  double hfov = 1.36;           // horizontal field of view, rad (78 degrees)
  Conditions conditions;
  Path boat;
  std::vector<Buoy> buoys;
  // The camera at time t (before shake); may look at the boat's path.
  std::function<CameraPose(double t, const Path &boat)> camera;
};

// ---------------------------------------------------------------------------
// Ground truth.

// The boat is counted as visible from this much visible area on.
constexpr double kMinVisibleArea = 1.0;  // px

struct Truth {
  bool visible = false;
  double x = 0, y = 0;     // centroid of the visible coverage, px
  double theta = 0;        // image axis of the projected bow-stern line, (-pi/2, pi/2]
  double heading = 0;      // image direction stern -> bow, (-pi, pi]
  cv::Rect bbox;           // pixels with any coverage
  double area = 0;         // sum of the coverage, px
};

// Centroid, bbox and area of a coverage map (CV_32F, values 0..1); theta and
// heading from the boat's bow-stern axis as projected by `cam`.
Truth truth_from_coverage(const cv::Mat &coverage, const Camera &cam, const BoatPose &boat);

// The boat on the water and the camera, whether or not the boat is in view.
// The ground frame: origin at the camera's nadir point N (the point of z = 0
// straight below the camera centre), x forward along the camera's yaw,
// y to the RIGHT of it seen from above (the camera's right axis on the
// water, (sin yaw, -cos yaw, 0)), angles from +x toward +y. So a world
// point P maps to ((P - N) . fwd, (P - N) . right) and a world direction h
// to -(h - yaw).
struct Ground {
  double x = 0, y = 0;     // the hull centre's point on the water (the boat frame's origin, z = 0), m
  double heading = 0;      // the bow's direction on the water, (-pi, pi]
  double theta = 0;        // its axis, (-pi/2, pi/2]
  double speed = 0;        // the boat's speed over the water, m/s
  double range = 0;        // camera centre to the boat frame's origin (heave included), m
  CameraPose camera;       // the camera as rendered (shake included)
  double hfov = 0;         // rad
  double altitude = 0;     // the camera centre's z above z = 0, m
  double camera_x = 0, camera_y = 0;  // the camera centre's world x, y, m
  double world_x = 0, world_y = 0;    // the boat frame's origin's world x, y, m
};
Ground ground_truth(const Camera &cam, const BoatPose &boat, double speed);

// The CSV the generator writes.
std::string csv_header();  // "frame,visible,...,area,ground_x,...,camera_yaw,camera_x,...,world_y\n"
// One line, with '\n': the image truth (empty when not visible), then the
// ground and camera columns (always given).
std::string csv_row(int frame, const Truth &t, const Ground &g);

// ---------------------------------------------------------------------------
// Rendering.

// What hides parts of the boat: nothing; the water surface where the part
// is (its low parts); or also the crests between it and the camera.
enum class Occlusion { None, Surface, Full };

struct Frame {
  cv::Mat bgr;       // CV_8UC3
  Truth truth;
  Ground ground;     // at the middle of the exposure, like truth
  cv::Mat coverage;  // CV_32F, the boat's visible coverage (0..1) per pixel
};

class Renderer {
 public:
  Renderer(const Scene &scene, const cv::Size &size, uint32_t seed);
  ~Renderer();
  Renderer(const Renderer &) = delete;
  Renderer &operator=(const Renderer &) = delete;

  const Scene &scene() const;
  // Frame `index` (time index / fps). Deterministic: the same scene, size,
  // seed and index give the same bytes, whatever was rendered before. One
  // frame at a time (it reuses buffers; it uses all cores itself).
  Frame render(int index) const;

  // The camera (with shake) and the hull (on the waves) at time t.
  Camera camera_at(double t) const;
  BoatPose boat_at(double t) const;

  // The boat's visible coverage seen by `cam`, by n x n supersampling of
  // each pixel, hidden where the long waves cover it at time t (the
  // distractors are not drawn, so unlike a frame's coverage nothing hides
  // the boat behind a buoy). The renderer uses 4 x 4 (fewer when the boat
  // is very large in the frame) and Occlusion::Full.
  cv::Mat boat_coverage(const Camera &cam, const BoatPose &boat, double t, int n,
                        Occlusion occlusion = Occlusion::Full) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace usvpose::scene
