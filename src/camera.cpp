#include "camera.h"

#include <cmath>

#include <opencv2/calib3d.hpp>

#include "pose.h"

namespace usvpose {

namespace {

constexpr double kDeg = M_PI / 180.0;

bool finite(const std::optional<double> &v) { return v && std::isfinite(*v); }

// WGS 84.
constexpr double kEquator = 6378137.0, kFlattening = 1.0 / 298.257223563;

}  // namespace

bool CameraInfo::complete() const {
  return finite(pitch) && finite(roll) && finite(hfov) && finite(altitude) && *pitch > -90 &&
         *pitch < 90 && *hfov > 0 && *hfov < 180 && *altitude > 0;
}

bool CameraInfo::operator==(const CameraInfo &o) const {
  return pitch == o.pitch && roll == o.roll && hfov == o.hfov && altitude == o.altitude &&
         heading == o.heading && latitude == o.latitude && longitude == o.longitude &&
         distortion == o.distortion;
}

GroundCamera::GroundCamera(const CameraInfo &info, const cv::Size &frame)
    : info_(info) {
  CV_Assert(info.complete() && frame.width > 0 && frame.height > 0);
  f_ = (frame.width / 2.0) / std::tan(*info.hfov * kDeg / 2);
  cx_ = (frame.width - 1) / 2.0;
  cy_ = (frame.height - 1) / 2.0;
  altitude_ = *info.altitude;
  // Ground axes: x forward, y right, z down. At nadir the camera's z looks
  // down, its image-down (y) points back and its x right; pitching up turns
  // z toward forward.
  const double p = *info.pitch * kDeg, r = *info.roll * kDeg;
  const cv::Vec3d z(std::sin(p), 0, std::cos(p)), y(-std::cos(p), 0, std::sin(p)), x(0, 1, 0);
  const cv::Vec3d xr = std::cos(r) * x + std::sin(r) * y, yr = -std::sin(r) * x + std::cos(r) * y;
  r_ = cv::Matx33d(xr[0], xr[1], xr[2], yr[0], yr[1], yr[2], z[0], z[1], z[2]);
}

std::optional<cv::Point2d> GroundCamera::undistort(const cv::Point2d &px) const {
  if (!info_.distortion) return px;
  const cv::Matx33d k(f_, 0, cx_, 0, f_, cy_, 0, 0, 1);
  const std::array<double, 5> &d = *info_.distortion;
  std::vector<cv::Point2d> in{px}, out;
  cv::undistortPoints(in, out, k, cv::Mat(1, 5, CV_64F, const_cast<double *>(d.data())),
                      cv::noArray(), k);
  if (out.size() != 1 || !std::isfinite(out[0].x) || !std::isfinite(out[0].y)) return std::nullopt;
  return out[0];
}

std::optional<cv::Point2d> GroundCamera::to_ground(const cv::Point2d &px, double height) const {
  const std::optional<cv::Point2d> u = undistort(px);
  if (!u) return std::nullopt;
  const cv::Vec3d d = r_.t() * cv::Vec3d((u->x - cx_) / f_, (u->y - cy_) / f_, 1.0);
  const double drop = altitude_ - height;  // camera above the plane
  if (drop <= 0 || d[2] <= 1e-9) return std::nullopt;
  const double s = drop / d[2];
  return cv::Point2d(s * d[0], s * d[1]);
}

std::optional<cv::Point2d> GroundCamera::to_image(const cv::Point2d &g, double height) const {
  const cv::Vec3d c = r_ * cv::Vec3d(g.x, g.y, altitude_ - height);
  if (c[2] <= 1e-9) return std::nullopt;
  cv::Point2d px(f_ * c[0] / c[2] + cx_, f_ * c[1] / c[2] + cy_);
  if (info_.distortion) {
    const std::array<double, 5> &d = *info_.distortion;
    const double x = c[0] / c[2], y = c[1] / c[2], r2 = x * x + y * y;
    const double radial = 1 + d[0] * r2 + d[1] * r2 * r2 + d[4] * r2 * r2 * r2;
    const double xd = x * radial + 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x);
    const double yd = y * radial + d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y;
    px = cv::Point2d(f_ * xd + cx_, f_ * yd + cy_);
  }
  return px;
}

std::optional<cv::Matx22d> GroundCamera::jacobian(const cv::Point2d &px, double height) const {
  constexpr double h = 0.5;
  const auto xp = to_ground(px + cv::Point2d(h, 0), height), xm = to_ground(px - cv::Point2d(h, 0), height);
  const auto yp = to_ground(px + cv::Point2d(0, h), height), ym = to_ground(px - cv::Point2d(0, h), height);
  if (!xp || !xm || !yp || !ym) return std::nullopt;
  const cv::Point2d dx = (*xp - *xm) / (2 * h), dy = (*yp - *ym) / (2 * h);
  return cv::Matx22d(dx.x, dy.x, dx.y, dy.y);
}

double GroundCamera::reported(double a, bool axis) const {
  if (finite(info_.heading)) a += *info_.heading * kDeg;
  return axis ? fold_axis(a) : fold_direction(a);
}

namespace {

// WGS 84's meridian and prime-vertical radii of curvature at `lat` (rad).
void radii(double lat, double *meridian, double *normal) {
  const double e2 = kFlattening * (2 - kFlattening);
  const double w = std::sqrt(1 - e2 * std::sin(lat) * std::sin(lat));
  *meridian = kEquator * (1 - e2) / (w * w * w);
  *normal = kEquator / w;
}

}  // namespace

std::optional<cv::Point2d> GroundCamera::position() const {
  if (!finite(info_.heading) || !finite(info_.latitude) || !finite(info_.longitude))
    return std::nullopt;
  return cv::Point2d(*info_.latitude, *info_.longitude);
}

std::optional<cv::Point2d> GroundCamera::north_east(const cv::Point2d &g, const cv::Point2d &origin) const {
  const std::optional<cv::Point2d> ll = geodetic(g);
  if (!ll) return std::nullopt;
  double m, n;
  radii(origin.x * kDeg, &m, &n);
  return cv::Point2d((ll->x - origin.x) * kDeg * m, (ll->y - origin.y) * kDeg * n * std::cos(origin.x * kDeg));
}

cv::Point2d GroundCamera::from_north_east(const cv::Point2d &ne) const {
  if (!finite(info_.heading)) return ne;
  const double h = *info_.heading * kDeg;
  return cv::Point2d(ne.x * std::cos(h) + ne.y * std::sin(h), -ne.x * std::sin(h) + ne.y * std::cos(h));
}

std::optional<cv::Point2d> GroundCamera::geodetic(const cv::Point2d &g) const {
  if (!position()) return std::nullopt;
  // North and east offsets of the point, then the ellipsoid's radii of
  // curvature at the drone's latitude (a local plane: exact to well under a
  // centimetre over the few hundred metres a camera sees).
  const double h = *info_.heading * kDeg;
  const double north = g.x * std::cos(h) - g.y * std::sin(h);
  const double east = g.x * std::sin(h) + g.y * std::cos(h);
  const double lat = *info_.latitude * kDeg;
  double meridian, normal;
  radii(lat, &meridian, &normal);
  const double dlat = north / meridian, dlon = east / (normal * std::cos(lat));
  return cv::Point2d(*info_.latitude + dlat / kDeg, *info_.longitude + dlon / kDeg);
}

std::optional<double> GroundCamera::direction_on_ground(const cv::Point2d &px, double a,
                                                       double height) const {
  const std::optional<cv::Matx22d> j = jacobian(px, height);
  if (!j) return std::nullopt;
  const cv::Vec2d d = *j * cv::Vec2d(std::cos(a), std::sin(a));
  if (!std::isfinite(d[0]) || !std::isfinite(d[1]) || (d[0] == 0 && d[1] == 0)) return std::nullopt;
  return std::atan2(d[1], d[0]);
}

}  // namespace usvpose
