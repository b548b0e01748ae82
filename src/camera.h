// The camera: image <-> water. A pinhole camera at a known height above a
// flat sea, with a known pitch (from nadir), roll and field of view, maps a
// pixel to a point on the water and back; with the drone's position and
// compass heading, a point on the water to latitude and longitude.
//
// The ground frame has its origin at the camera's nadir point (straight
// below it, on the water), x forward along the camera's horizontal look
// direction, y to the right (seen from above) and z down. Angles on the water
// are radians from +x toward +y (clockwise seen from above), like compass
// headings. Pixel centres are at integer coordinates and the principal point
// is the frame centre ((W - 1) / 2, (H - 1) / 2), square pixels.
#pragma once

#include <array>
#include <optional>

#include <opencv2/core.hpp>

namespace usvpose {

// What is known of the camera, as the user or the telemetry gives it. Unset
// is unknown.
struct CameraInfo {
  std::optional<double> pitch;     // degrees from nadir: 0 looks straight down, 90 at the horizon
  std::optional<double> roll;      // degrees about the optical axis, image x toward image y
  std::optional<double> hfov;      // degrees, horizontal field of view
  std::optional<double> altitude;  // m above the water
  std::optional<double> heading;   // degrees from north (clockwise) of the look direction
  std::optional<double> latitude, longitude;           // degrees, the drone's position
  std::optional<std::array<double, 5>> distortion;     // k1, k2, p1, p2, k3 (OpenCV's model)

  // Pitch, roll, hfov and altitude are all known and usable.
  bool complete() const;
  bool operator==(const CameraInfo &o) const;
  bool operator!=(const CameraInfo &o) const { return !(*this == o); }
};

// The hull's visible middle above the water (EMILY: half its 0.15 m
// freeboard). A blob's pixels are the hull's deck and near side, between the
// waterline and the deck: its centroid and its axis lie on this plane.
constexpr double kHullMiddle = 0.075;  // m

class GroundCamera {
 public:
  // `info` must be complete(); `frame` is the picture's size in pixels.
  GroundCamera(const CameraInfo &info, const cv::Size &frame);

  // The point on the plane `height` m above the water that pixel `px` sees,
  // in the ground frame (x, y in m); nothing when the ray does not go down to
  // it (at or above the horizon), or the pixel does not undistort.
  std::optional<cv::Point2d> to_ground(const cv::Point2d &px, double height = 0.0) const;
  // The pixel that sees ground point `g` (m) on the plane `height` m above the
  // water; nothing when it is behind the camera.
  std::optional<cv::Point2d> to_image(const cv::Point2d &g, double height = 0.0) const;
  // d(ground)/d(pixel) at `px` on that plane (m per px), by central
  // differences; nothing where to_ground() has nothing.
  std::optional<cv::Matx22d> jacobian(const cv::Point2d &px, double height = 0.0) const;
  // The direction on the water (rad from forward toward right) of the image
  // direction `a` (rad, image coordinates) at pixel `px`: where a short step
  // from `px` along `a` lands on the plane `height` m up, seen from where
  // `px` lands. Nothing where to_ground() has nothing.
  std::optional<double> direction_on_ground(const cv::Point2d &px, double a, double height) const;

  // A ground direction (rad from forward toward right) as the user wants it:
  // from north when the camera's heading is known, else unchanged. Folded
  // into (-pi, pi] (`axis`: into (-pi/2, pi/2]).
  double reported(double ground_angle, bool axis) const;
  // Latitude and longitude (degrees) of ground point `g`, when the drone's
  // position and heading are known.
  std::optional<cv::Point2d> geodetic(const cv::Point2d &g) const;

  // North and east (m) of ground point `g` from the point at `origin`
  // (latitude, longitude in degrees), on the local plane there; nothing
  // without the drone's position and heading. Differences of it are motion
  // over the water, whatever the drone did.
  std::optional<cv::Point2d> north_east(const cv::Point2d &g, const cv::Point2d &origin) const;
  // A velocity (or any vector) given north and east, in the ground frame
  // (forward, right); needs the heading (else returned unchanged).
  cv::Point2d from_north_east(const cv::Point2d &ne) const;
  // The drone's position (latitude, longitude, degrees), when known.
  std::optional<cv::Point2d> position() const;

 private:
  std::optional<cv::Point2d> undistort(const cv::Point2d &px) const;
  CameraInfo info_;
  double f_ = 1, cx_ = 0, cy_ = 0, altitude_ = 0;
  cv::Matx33d r_;  // rows: the camera's x, y, z axes in the ground frame
};

}  // namespace usvpose
