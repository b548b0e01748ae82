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
  return finite(pitch) && finite(roll) && finite(hfov) && finite(altitude) && *pitch >= 0 &&
         *pitch < 90 && *hfov > 0 && *hfov < 180 && *altitude > 0;
}

bool CameraInfo::operator==(const CameraInfo &o) const {
  return pitch == o.pitch && roll == o.roll && hfov == o.hfov && altitude == o.altitude &&
         heading == o.heading && latitude == o.latitude && longitude == o.longitude &&
         distortion == o.distortion;
}

GroundCamera::GroundCamera(const CameraInfo &info, const cv::Size &frame)
    : info_(info), frame_(frame) {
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

double GroundCamera::slope(const cv::Point2d &g) const { return std::hypot(g.x, g.y) / altitude_; }

double GroundCamera::reported(double a, bool axis) const {
  if (finite(info_.heading)) a += *info_.heading * kDeg;
  return axis ? fold_axis(a) : fold_direction(a);
}

std::optional<cv::Point2d> GroundCamera::geodetic(const cv::Point2d &g) const {
  if (!finite(info_.heading) || !finite(info_.latitude) || !finite(info_.longitude))
    return std::nullopt;
  // North and east offsets of the point, then the ellipsoid's radii of
  // curvature at the drone's latitude (a local plane: exact to well under a
  // centimetre over the few hundred metres a camera sees).
  const double h = *info_.heading * kDeg;
  const double north = g.x * std::cos(h) - g.y * std::sin(h);
  const double east = g.x * std::sin(h) + g.y * std::cos(h);
  const double lat = *info_.latitude * kDeg;
  const double e2 = kFlattening * (2 - kFlattening);
  const double w = std::sqrt(1 - e2 * std::sin(lat) * std::sin(lat));
  const double meridian = kEquator * (1 - e2) / (w * w * w), normal = kEquator / w;
  const double dlat = north / meridian, dlon = east / (normal * std::cos(lat));
  return cv::Point2d(*info_.latitude + dlat / kDeg, *info_.longitude + dlon / kDeg);
}

std::optional<GroundFit> fit_on_ground(const GroundCamera &cam, const std::vector<cv::Point> &pixels) {
  // Each pixel's centre cast onto the hull's middle plane, weighted by the
  // water it covers (far pixels cover more): the blob as it lies on the sea.
  double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0;
  std::vector<cv::Vec3d> pts;
  pts.reserve(pixels.size());
  for (const cv::Point &p : pixels) {
    const std::optional<cv::Point2d> g = cam.to_ground(cv::Point2d(p), kHullMiddle);
    const std::optional<cv::Matx22d> j = g ? cam.jacobian(cv::Point2d(p), kHullMiddle) : std::nullopt;
    if (!g || !j) continue;
    const double w = std::abs(cv::determinant(*j));
    if (!std::isfinite(w) || w <= 0) continue;
    pts.emplace_back(g->x, g->y, w);
    sw += w;
    sx += w * g->x;
    sy += w * g->y;
  }
  if (pts.size() < 2 || sw <= 0) return std::nullopt;
  const cv::Point2d c(sx / sw, sy / sw);
  for (const cv::Vec3d &q : pts) {
    const double dx = q[0] - c.x, dy = q[1] - c.y;
    sxx += q[2] * dx * dx;
    sxy += q[2] * dx * dy;
    syy += q[2] * dy * dy;
  }
  sxx /= sw;
  sxy /= sw;
  syy /= sw;
  // The hull's side, from the waterline up to the deck, lies along the line
  // of sight on the water: a segment of kFreeboard * tan(view) pointing
  // away from the nadir, whose variance (length^2 / 12) the blob's second
  // moments carry along that direction on top of the hull's own.
  const double r = std::hypot(c.x, c.y);
  if (r > 1e-9) {
    const double ux = c.x / r, uy = c.y / r;
    const double k = kFreeboard * cam.slope(c);
    double smear = k * k / 12.0;
    // Never more than the blob has along that direction.
    const double along = sxx * ux * ux + 2 * sxy * ux * uy + syy * uy * uy;
    smear = std::min(smear, 0.9 * along);
    sxx -= smear * ux * ux;
    sxy -= smear * ux * uy;
    syy -= smear * uy * uy;
  }
  GroundFit fit;
  fit.position = c;
  fit.theta = fold_axis(0.5 * std::atan2(2 * sxy, sxx - syy));
  return fit;
}

}  // namespace usvpose
