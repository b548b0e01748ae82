#include "render.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>

#include <opencv2/imgproc.hpp>

namespace usvpose::scene {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kNear = 0.02;          // m, the camera's near plane
constexpr double kCloudHeight = 1200;   // m
constexpr double kVisibility = 4000;    // m, distance haze

double clamp01(double v) { return v < 0 ? 0 : (v > 1 ? 1 : v); }
double smoothstep(double a, double b, double v) {
  const double t = clamp01((v - a) / (b - a));
  return t * t * (3 - 2 * t);
}
cv::Vec3d normalized(const cv::Vec3d &v) {
  const double n = cv::norm(v);
  return n > 0 ? v / n : v;
}
cv::Vec3f lerp(const cv::Vec3f &a, const cv::Vec3f &b, double t) {
  return a + (b - a) * float(t);
}
cv::Vec3f mul(const cv::Vec3f &a, const cv::Vec3f &b) {
  return {a[0] * b[0], a[1] * b[1], a[2] * b[2]};
}

// Counter-based hashing: every random value is a function of the seed and
// of where it is used, so rendering order and threads don't matter.
uint64_t mix64(uint64_t z) {
  z += 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}
uint64_t hash(uint64_t a, uint64_t b, uint64_t c = 0, uint64_t d = 0) {
  return mix64(a ^ mix64(b ^ mix64(c ^ mix64(d))));
}
double unit(uint64_t h) { return double(h >> 11) * (1.0 / 9007199254740992.0); }
// Roughly normal (Irwin-Hall of four 16-bit uniforms), mean 0, sigma 1.
float gauss(uint64_t h) {
  const double s = double(h & 0xffff) + double((h >> 16) & 0xffff) + double((h >> 32) & 0xffff) +
                   double((h >> 48) & 0xffff);
  return float((s / 65535.0 - 2.0) * 1.7320508075688772);
}

// A periodic 256 x 256 table of a sum of sinusoids with integer wave numbers
// (so it tiles), holding the height (unit rms) and its gradient (unit rms per
// component), sampled bilinearly in tile units.
class Table {
 public:
  static constexpr int N = 256;

  Table(uint64_t seed, int kmin, int kmax, double exponent, int components) : v_(N * N) {
    struct Wave {
      double kx, ky, a, phase;
    };
    std::vector<Wave> waves;
    for (int i = 0; waves.size() < size_t(components) && i < 100000; ++i) {
      const int kx = int(std::floor(unit(hash(seed, 1, i)) * (2 * kmax + 1))) - kmax;
      const int ky = int(std::floor(unit(hash(seed, 2, i)) * (2 * kmax + 1))) - kmax;
      const double k = std::hypot(kx, ky);
      if (k < kmin || k > kmax) continue;
      waves.push_back({double(kx), double(ky), std::pow(k, -exponent),
                       2 * kPi * unit(hash(seed, 3, i))});
    }
    double hh = 0, gg = 0;
    for (int y = 0; y < N; ++y) {
      for (int x = 0; x < N; ++x) {
        double h = 0, gx = 0, gy = 0;
        for (const Wave &w : waves) {
          const double ph = 2 * kPi * (w.kx * x + w.ky * y) / N + w.phase;
          h += w.a * std::cos(ph);
          const double s = -w.a * 2 * kPi * std::sin(ph);
          gx += s * w.kx;
          gy += s * w.ky;
        }
        v_[y * N + x] = cv::Vec3f(float(h), float(gx), float(gy));
        hh += h * h;
        gg += 0.5 * (gx * gx + gy * gy);
      }
    }
    const float sh = float(1.0 / std::sqrt(hh / (N * N) + 1e-30));
    const float sg = float(1.0 / std::sqrt(gg / (N * N) + 1e-30));
    for (cv::Vec3f &e : v_) e = cv::Vec3f(e[0] * sh, e[1] * sg, e[2] * sg);
  }

  // (height, d/du, d/dv) at tile coordinates (u, v).
  cv::Vec3f sample(double u, double v) const {
    const double x = u * N, y = v * N;
    const double fx = std::floor(x), fy = std::floor(y);
    const float ax = float(x - fx), ay = float(y - fy);
    const int x0 = int(int64_t(fx) & (N - 1)), y0 = int(int64_t(fy) & (N - 1));
    const int x1 = (x0 + 1) & (N - 1), y1 = (y0 + 1) & (N - 1);
    const cv::Vec3f &a = v_[y0 * N + x0], &b = v_[y0 * N + x1];
    const cv::Vec3f &c = v_[y1 * N + x0], &d = v_[y1 * N + x1];
    return (a * (1 - ax) + b * ax) * (1 - ay) + (c * (1 - ax) + d * ax) * ay;
  }
  float height(double u, double v) const { return sample(u, v)[0]; }

 private:
  std::vector<cv::Vec3f> v_;
};

// ---------------------------------------------------------------------------
// Meshes.

enum Material : uint8_t { kDeck, kSide, kBottom, kTransom, kMotor, kMotorTop, kBall };

struct Tri {
  cv::Vec3d p[3];
  Material mat;
  cv::Vec3d n[3];  // vertex normals (smooth shading), set by smooth_normals()
};
using Mesh = std::vector<Tri>;

void add_quad(Mesh &m, const cv::Vec3d &a, const cv::Vec3d &b, const cv::Vec3d &c,
              const cv::Vec3d &d, Material mat) {
  m.push_back({{a, b, c}, mat, {}});
  m.push_back({{a, c, d}, mat, {}});
}

// Orients every face outward (away from inside(face centroid)) and gives its
// vertices the average normal of the faces of the same smoothing group
// around them; group < 0 keeps the face flat.
void smooth_normals(Mesh &m, const std::function<cv::Vec3d(const cv::Vec3d &)> &inside,
                    const std::function<int(Material)> &group) {
  std::vector<cv::Vec3d> fn(m.size());
  for (size_t i = 0; i < m.size(); ++i) {
    const Tri &t = m[i];
    cv::Vec3d n = (t.p[1] - t.p[0]).cross(t.p[2] - t.p[0]);
    const double len = cv::norm(n);
    n = len > 0 ? n / len : cv::Vec3d(0, 0, 1);
    const cv::Vec3d c = (t.p[0] + t.p[1] + t.p[2]) / 3.0;
    if (n.dot(c - inside(c)) < 0) n = -n;
    fn[i] = n;
  }
  auto key = [](const cv::Vec3d &p) {
    return std::array<long long, 3>{std::llround(p[0] * 1e6), std::llround(p[1] * 1e6),
                                    std::llround(p[2] * 1e6)};
  };
  std::map<std::pair<int, std::array<long long, 3>>, cv::Vec3d> sum;
  for (size_t i = 0; i < m.size(); ++i) {
    const int g = group(m[i].mat);
    if (g < 0) continue;
    const Tri &t = m[i];
    const double area = cv::norm((t.p[1] - t.p[0]).cross(t.p[2] - t.p[0]));
    for (const cv::Vec3d &p : t.p) sum[{g, key(p)}] += fn[i] * area;
  }
  for (size_t i = 0; i < m.size(); ++i) {
    const int g = group(m[i].mat);
    for (int k = 0; k < 3; ++k) {
      if (g < 0) {
        m[i].n[k] = fn[i];
        continue;
      }
      cv::Vec3d v = sum[{g, key(m[i].p[k])}];
      const double len = cv::norm(v);
      m[i].n[k] = len > 0 ? v / len : fn[i];
    }
  }
}

double deck_half_width(double x) {
  const double w = kBoatBeam / 2;
  if (x <= 0.2) {
    // rounded stern corners
    const double r = 0.035, x0 = -kBoatLength / 2 + r;
    if (x < x0) return w - r + std::sqrt(std::max(0.0, r * r - (x - x0) * (x - x0)));
    return w;
  }
  const double u = (x - 0.2) / (kBoatLength / 2 - 0.2);
  return w * std::sqrt(std::max(0.0, 1 - u * u));
}
double deck_height(double x) {
  const double u = std::max(0.0, (x - 0.1) / (kBoatLength / 2 - 0.1));
  return kFreeboard + 0.06 * u * u;
}

// EMILY: a red hull with a crowned deck, slightly flared sides, a shallow
// bottom under the waterline, a transom, and the dark motor behind it.
Mesh boat_mesh() {
  Mesh m;
  constexpr int kStations = 44;
  struct Section {
    cv::Vec3d dc, dl, dr, wl, wr, bl, br;
  };
  auto section = [](double x) {
    const double wd = deck_half_width(x), zd = deck_height(x);
    const double ww = 0.86 * wd, wb = 0.55 * wd;
    return Section{{x, 0, zd + 0.012}, {x, wd, zd},     {x, -wd, zd},   {x, ww, 0},
                   {x, -ww, 0},        {x, wb, -0.07}, {x, -wb, -0.07}};
  };
  std::vector<Section> s;
  for (int i = 0; i <= kStations; ++i) {
    // denser toward both ends
    const double u = double(i) / kStations;
    const double x = -kBoatLength / 2 + kBoatLength * (u - std::sin(2 * kPi * u) / (2 * kPi) * 0.5);
    s.push_back(section(x));
  }
  for (int i = 0; i < kStations; ++i) {
    const Section &a = s[i], &b = s[i + 1];
    add_quad(m, a.dc, b.dc, b.dl, a.dl, kDeck);
    add_quad(m, a.dr, b.dr, b.dc, a.dc, kDeck);
    add_quad(m, a.dl, b.dl, b.wl, a.wl, kSide);
    add_quad(m, a.wr, b.wr, b.dr, a.dr, kSide);
    add_quad(m, a.wl, b.wl, b.bl, a.bl, kBottom);
    add_quad(m, a.br, b.br, b.wr, a.wr, kBottom);
    add_quad(m, a.bl, b.bl, b.br, a.br, kBottom);
  }
  // transom: a fan around its middle
  const Section &t = s[0];
  const cv::Vec3d mid(t.dc[0], 0, 0.04);
  const cv::Vec3d ring[] = {t.dc, t.dl, t.wl, t.bl, t.br, t.wr, t.dr, t.dc};
  for (int i = 0; i + 1 < 8; ++i) m.push_back({{mid, ring[i], ring[i + 1]}, kTransom, {}});
  // motor: a dark box behind the transom, standing above the deck
  const MotorBox mb = motor_box();
  const double x0 = mb.x0, x1 = mb.x1, y0 = -mb.w / 2, y1 = mb.w / 2, z0 = mb.z0, z1 = mb.z1;
  const cv::Vec3d c000(x0, y0, z0), c100(x1, y0, z0), c010(x0, y1, z0), c110(x1, y1, z0);
  const cv::Vec3d c001(x0, y0, z1), c101(x1, y0, z1), c011(x0, y1, z1), c111(x1, y1, z1);
  add_quad(m, c001, c101, c111, c011, kMotorTop);
  add_quad(m, c000, c100, c101, c001, kMotor);
  add_quad(m, c010, c011, c111, c110, kMotor);
  add_quad(m, c000, c001, c011, c010, kMotor);
  add_quad(m, c100, c110, c111, c101, kMotor);
  smooth_normals(
      m,
      [](const cv::Vec3d &c) {
        if (c[0] < -kBoatLength / 2 - 0.005) return cv::Vec3d(-0.655, 0, 0.14);  // the motor box
        return cv::Vec3d(std::clamp(c[0], -0.45, 0.45), 0, 0.03);
      },
      [](Material mat) { return mat == kDeck ? 0 : (mat == kSide || mat == kBottom) ? 1 : -1; });
  return m;
}

// A ball floating with a third of it under water.
Mesh ball_mesh(double r) {
  Mesh m;
  constexpr int kLat = 10, kLon = 18;
  auto p = [r](int i, int j) {
    const double th = kPi * i / kLat, ph = 2 * kPi * j / kLon;
    return cv::Vec3d(r * std::sin(th) * std::cos(ph), r * std::sin(th) * std::sin(ph),
                     r * 0.35 + r * std::cos(th));
  };
  for (int i = 0; i < kLat; ++i)
    for (int j = 0; j < kLon; ++j) add_quad(m, p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1), kBall);
  smooth_normals(
      m, [r](const cv::Vec3d &) { return cv::Vec3d(0, 0, r * 0.35); },
      [](Material) { return 0; });
  return m;
}

// BGR albedo of a point of the boat, in boat coordinates.
cv::Vec3f boat_albedo(Material mat, const cv::Vec3d &q) {
  static const cv::Vec3f kRed(0.11f, 0.10f, 0.78f), kBlack(0.045f, 0.045f, 0.05f),
      kWhite(0.80f, 0.83f, 0.84f);
  switch (mat) {
    case kDeck:
      if (q[0] > -0.33 && q[0] < -0.05 && std::abs(q[1]) < 0.085) return kWhite;
      if (q[0] > 0.12 && q[0] < 0.24 && std::abs(q[1]) < 0.05) return kBlack;
      if (std::abs(q[1]) > deck_half_width(q[0]) - 0.012) return kBlack;  // rub rail, top
      return kRed;
    case kSide:
      if (q[2] > deck_height(q[0]) - 0.022) return kBlack;  // rub rail
      return kRed;
    case kBottom:
    case kTransom:
      return kRed;
    case kMotor:
      return {0.085f, 0.085f, 0.095f};
    case kMotorTop:
      return {0.13f, 0.13f, 0.14f};
    case kBall:
      return {1, 1, 1};  // multiplied by the buoy's colour
  }
  return kRed;
}

// ---------------------------------------------------------------------------
// Rasterization into a supersampled region.

struct Object {
  const Mesh *mesh;
  BoatPose pose;
  cv::Matx33d rot;   // pose.rotation()
  int id;            // 1 boat, 2 distractor
  cv::Vec3f tint;
  double light;      // sunlight (cloud shadow) at the object
};

struct CamTri {
  cv::Vec3d a, b, c;  // camera frame
  cv::Vec3d n;        // world normal (unit)
  int object;
  Material mat;
  cv::Vec3d nv[3];    // world vertex normals, at the camera-frame a, b, c
};

// Barycentric weights of p (in the triangle's plane) in the triangle v.
cv::Vec3d barycentric(const cv::Vec3d (&v)[3], const cv::Vec3d &p) {
  const cv::Vec3d e0 = v[1] - v[0], e1 = v[2] - v[0], e2 = p - v[0];
  const double d00 = e0.dot(e0), d01 = e0.dot(e1), d11 = e1.dot(e1);
  const double d20 = e2.dot(e0), d21 = e2.dot(e1);
  const double den = d00 * d11 - d01 * d01;
  if (std::abs(den) < 1e-300) return {1, 0, 0};
  const double b = (d11 * d20 - d01 * d21) / den, c = (d00 * d21 - d01 * d20) / den;
  return {1 - b - c, b, c};
}

// Clips a camera-frame triangle to z >= kNear; appends 0..2 triangles.
void clip_near(const cv::Vec3d (&v)[3], std::vector<std::array<cv::Vec3d, 3>> &out) {
  cv::Vec3d poly[4];
  int n = 0;
  for (int i = 0; i < 3; ++i) {
    const cv::Vec3d &p = v[i], &q = v[(i + 1) % 3];
    const bool pin = p[2] >= kNear, qin = q[2] >= kNear;
    if (pin) poly[n++] = p;
    if (pin != qin) {
      const double s = (kNear - p[2]) / (q[2] - p[2]);
      poly[n++] = p + (q - p) * s;
    }
  }
  for (int i = 1; i + 1 < n; ++i) out.push_back({poly[0], poly[i], poly[i + 1]});
}

}  // namespace

// ---------------------------------------------------------------------------
// Camera and small helpers.

Camera::Camera(const cv::Size &size, double hfov, const CameraPose &p)
    : size_(size), hfov_(hfov), pose_(p) {
  f_ = (size.width / 2.0) / std::tan(hfov / 2);
  cx_ = (size.width - 1) / 2.0;
  cy_ = (size.height - 1) / 2.0;
  c_ = p.position;
  const cv::Vec3d fwd(std::cos(p.yaw), std::sin(p.yaw), 0), up(0, 0, 1);
  const double cp = std::cos(p.pitch), sp = std::sin(p.pitch);
  const cv::Vec3d z = -cp * up + sp * fwd;
  const cv::Vec3d y = -(cp * fwd + sp * up);
  const cv::Vec3d x = fwd.cross(up);
  const double cr = std::cos(p.roll), sr = std::sin(p.roll);
  const cv::Vec3d xr = cr * x + sr * y, yr = -sr * x + cr * y;
  r_ = cv::Matx33d(xr[0], xr[1], xr[2], yr[0], yr[1], yr[2], z[0], z[1], z[2]);
}

bool Camera::project(const cv::Vec3d &world, cv::Point2d *px, double *depth) const {
  const cv::Vec3d p = to_camera(world);
  if (depth) *depth = p[2];
  if (p[2] <= 1e-9) return false;
  if (px) *px = cv::Point2d(f_ * p[0] / p[2] + cx_, f_ * p[1] / p[2] + cy_);
  return true;
}

cv::Vec3d Camera::ray(const cv::Point2d &px) const {
  return r_.t() * cv::Vec3d((px.x - cx_) / f_, (px.y - cy_) / f_, 1.0);
}

bool Camera::cast_to_water(const cv::Point2d &px, cv::Vec3d *world) const {
  const cv::Vec3d d = ray(px);
  if (c_[2] <= 0 || d[2] >= -1e-12) return false;
  const double s = -c_[2] / d[2];
  if (world) *world = cv::Vec3d(c_[0] + s * d[0], c_[1] + s * d[1], 0.0);
  return true;
}

double fold_axis(double a) {
  a = std::remainder(a, kPi);  // [-pi/2, pi/2]
  if (a <= -kPi / 2) a += kPi;
  return a;
}

double fold_direction(double a) {
  a = std::remainder(a, 2 * kPi);  // [-pi, pi]
  if (a <= -kPi) a += 2 * kPi;
  return a;
}

cv::Matx33d BoatPose::rotation() const {
  const double ch = std::cos(heading), sh = std::sin(heading);
  const double cp = std::cos(pitch), sp = std::sin(pitch);
  const double cr = std::cos(roll), sr = std::sin(roll);
  const cv::Matx33d rz(ch, -sh, 0, sh, ch, 0, 0, 0, 1);
  const cv::Matx33d ry(cp, 0, -sp, 0, 1, 0, sp, 0, cp);  // bow (x) up for pitch > 0
  const cv::Matx33d rx(1, 0, 0, 0, cr, -sr, 0, sr, cr);  // port (y) up for roll > 0
  return rz * ry * rx;
}

std::vector<cv::Vec3d> deck_outline(int n) {
  // starboard edge from stern to bow, then the port edge back to the stern
  std::vector<cv::Vec3d> out;
  for (int i = 0; i < n; ++i) {
    const double x = -kBoatLength / 2 + kBoatLength * i / (n - 1);
    out.push_back({x, -deck_half_width(x), deck_height(x)});
  }
  for (int i = n - 1; i >= 0; --i) {
    const double x = -kBoatLength / 2 + kBoatLength * i / (n - 1);
    out.push_back({x, deck_half_width(x), deck_height(x)});
  }
  return out;
}

MotorBox motor_box() { return {-0.73, -0.58, 0.13, -0.02, 0.30}; }

// ---------------------------------------------------------------------------
// Path.

Path::Path(const BoatState &start, const std::vector<Leg> &legs) : start_(start) {
  for (const Leg &l : legs) duration_ += l.duration;
  const int n = int(std::ceil((duration_ + 2.0) / kDt)) + 1;
  table_.reserve(n);
  BoatState s = start;
  double w = legs.empty() ? 0.0 : legs[0].yaw_rate;
  if (!legs.empty()) s.speed = legs[0].speed;
  start_.speed = s.speed;
  const double k = 1 - std::exp(-kDt / 0.25);
  size_t leg = 0;
  double leg_end = legs.empty() ? 0 : legs[0].duration;
  for (int i = 0; i < n; ++i) {
    table_.push_back(s);
    const double t = i * kDt;
    while (leg + 1 < legs.size() && t >= leg_end) leg_end += legs[++leg].duration;
    const double vt = legs.empty() ? 0 : legs[leg].speed;
    const double wt = legs.empty() ? 0 : legs[leg].yaw_rate;
    const double v0 = s.speed;
    s.speed += (vt - s.speed) * k;
    const double w0 = w;
    w += (wt - w) * k;
    const double hm = s.heading + 0.5 * (w0 + w) / 2 * kDt;
    const double vm = 0.5 * (v0 + s.speed);
    s.x += vm * std::cos(hm) * kDt;
    s.y += vm * std::sin(hm) * kDt;
    s.heading += 0.5 * (w0 + w) * kDt;
  }
}

BoatState Path::at(double t) const {
  if (table_.empty()) return start_;
  if (t <= 0) {
    BoatState s = start_;
    s.x += start_.speed * t * std::cos(start_.heading);
    s.y += start_.speed * t * std::sin(start_.heading);
    return s;
  }
  const double u = t / kDt;
  const size_t i = size_t(u);
  if (i + 1 >= table_.size()) {
    BoatState s = table_.back();
    const double dt = t - (table_.size() - 1) * kDt;
    s.x += s.speed * dt * std::cos(s.heading);
    s.y += s.speed * dt * std::sin(s.heading);
    return s;
  }
  const double a = u - double(i);
  const BoatState &p = table_[i], &q = table_[i + 1];
  BoatState s;
  s.x = p.x + (q.x - p.x) * a;
  s.y = p.y + (q.y - p.y) * a;
  s.heading = p.heading + (q.heading - p.heading) * a;
  s.speed = p.speed + (q.speed - p.speed) * a;
  return s;
}

// ---------------------------------------------------------------------------
// Ground truth.

Truth truth_from_coverage(const cv::Mat &coverage, const Camera &cam, const BoatPose &boat) {
  CV_Assert(coverage.type() == CV_32F);
  Truth t;
  double sum = 0, sx = 0, sy = 0;
  int x0 = coverage.cols, y0 = coverage.rows, x1 = -1, y1 = -1;
  for (int y = 0; y < coverage.rows; ++y) {
    const float *row = coverage.ptr<float>(y);
    double rs = 0, rx = 0;
    for (int x = 0; x < coverage.cols; ++x) {
      const float c = row[x];
      if (c <= 0) continue;
      rs += c;
      rx += double(c) * x;
      x0 = std::min(x0, x);
      x1 = std::max(x1, x);
    }
    if (rs > 0) {
      y0 = std::min(y0, y);
      y1 = y;
      sum += rs;
      sx += rx;
      sy += rs * y;
    }
  }
  t.area = sum;
  if (sum < kMinVisibleArea) return Truth{};
  t.visible = true;
  t.x = sx / sum;
  t.y = sy / sum;
  t.bbox = cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1);
  // The bow-stern line's image direction. Lines project to lines, so any two
  // points of it in front of the camera give it; use the whole length when
  // both ends are in front, else a short piece around the middle.
  for (double half : {kBoatLength / 2, 0.05, 0.005}) {
    cv::Point2d ps, pb;
    if (cam.project(boat.to_world({-half, 0, kAxisHeight}), &ps) &&
        cam.project(boat.to_world({half, 0, kAxisHeight}), &pb)) {
      t.heading = fold_direction(std::atan2(pb.y - ps.y, pb.x - ps.x));
      t.theta = fold_axis(t.heading);
      break;
    }
  }
  return t;
}

Ground ground_truth(const Camera &cam, const BoatPose &boat, double speed) {
  Ground g;
  g.camera = cam.pose();
  g.hfov = cam.hfov();
  const cv::Vec3d c = cam.centre();
  g.altitude = c[2];
  g.camera_x = c[0];
  g.camera_y = c[1];
  g.world_x = boat.position[0];
  g.world_y = boat.position[1];
  const double yaw = g.camera.yaw;
  const double dx = boat.position[0] - c[0], dy = boat.position[1] - c[1];
  g.x = dx * std::cos(yaw) + dy * std::sin(yaw);   // . fwd = (cos yaw, sin yaw)
  g.y = dx * std::sin(yaw) - dy * std::cos(yaw);   // . right = (sin yaw, -cos yaw)
  g.heading = fold_direction(-(boat.heading - yaw));
  g.theta = fold_axis(g.heading);
  g.speed = speed;
  g.range = cv::norm(boat.position - c);
  return g;
}

std::string csv_header() {
  return "frame,visible,x,y,theta,heading,bx,by,bw,bh,area,"
         "ground_x,ground_y,ground_heading,ground_theta,speed,range,"
         "camera_pitch,camera_roll,camera_hfov,camera_altitude,camera_yaw,"
         "camera_x,camera_y,world_x,world_y\n";
}

std::string csv_row(int frame, const Truth &t, const Ground &g) {
  char buf[512];
  auto z = [](double v, double eps) { return std::abs(v) < eps ? 0.0 : v; };  // no "-0"
  int n;
  if (!t.visible)
    n = std::snprintf(buf, sizeof buf, "%d,0,,,,,,,,,,", frame);
  else
    n = std::snprintf(buf, sizeof buf, "%d,1,%.4f,%.4f,%.6f,%.6f,%d,%d,%d,%d,%.4f,", frame,
                      z(t.x, 5e-5), z(t.y, 5e-5), z(t.theta, 5e-7), z(t.heading, 5e-7), t.bbox.x,
                      t.bbox.y, t.bbox.width, t.bbox.height, t.area);
  const double deg = 180 / kPi;
  std::snprintf(buf + n, sizeof buf - size_t(n),
                "%.4f,%.4f,%.6f,%.6f,%.4f,%.4f,%.6f,%.6f,%.6f,%.4f,%.6f,%.4f,%.4f,%.4f,%.4f\n",
                z(g.x, 5e-5),
                z(g.y, 5e-5), z(g.heading, 5e-7), z(g.theta, 5e-7), z(g.speed, 5e-5),
                z(g.range, 5e-5), z(g.camera.pitch * deg, 5e-7), z(g.camera.roll * deg, 5e-7),
                z(g.hfov * deg, 5e-7), z(g.altitude, 5e-5), z(g.camera.yaw * deg, 5e-7),
                z(g.camera_x, 5e-5), z(g.camera_y, 5e-5), z(g.world_x, 5e-5), z(g.world_y, 5e-5));
  return buf;
}

// ---------------------------------------------------------------------------
// The renderer.

struct Renderer::Impl {
  Scene scene;
  cv::Size size;
  uint32_t seed;
  Mesh boat_mesh, ball;
  Table ripple, smooth;

  // long swell: three wave trains
  struct Swell {
    double kx, ky, omega, a, phase;
  };
  std::vector<Swell> swell;
  // small waves: octaves of the ripple table
  struct Octave {
    double tile, slope, cs, sn, vx, vy, ox, oy;
  };
  std::vector<Octave> octaves;
  double base_roughness = 0.0025;  // mean square slope the octaves don't hold
  cv::Vec3d sun;
  cv::Vec3f sun_colour{0.93f, 0.98f, 1.0f};
  cv::Vec3f sky_horizon, sky_zenith, water_colour, ambient;
  double cloud_dx, cloud_dy;  // cloud motion direction (unit)
  double shake_phase[9], exposure_phase[3];

  // Accumulators of one frame: colour and coverage of the objects.
  struct Accum {
    cv::Mat colour;  // CV_32FC3, premultiplied
    cv::Mat any;     // CV_32F, coverage by any object
    cv::Mat boat;    // CV_32F, coverage by the boat
  };

  // Frame buffers kept between frames (render() is not reentrant).
  mutable cv::Mat lin_buffer, cls_buffer;
  mutable Accum acc_buffer;
  mutable Occlusion occlusion = Occlusion::Full;  // boat_coverage() may change it

  Impl(const Scene &s, const cv::Size &sz, uint32_t sd)
      : scene(s),
        size(sz),
        seed(sd),
        boat_mesh(scene::boat_mesh()),
        ball(ball_mesh(1.0)),
        ripple(hash(sd, 101), 3, 28, 1.5, 56),
        smooth(hash(sd, 102), 1, 7, 1.0, 40) {
    const Conditions &c = scene.conditions;
    sun = cv::Vec3d(std::cos(c.sun_elevation) * std::cos(c.sun_azimuth),
                    std::cos(c.sun_elevation) * std::sin(c.sun_azimuth),
                    std::sin(c.sun_elevation));
    if (c.swell > 0) {
      for (int i = 0; i < 3; ++i) {
        const double len = c.swell_length * (1.0 - 0.22 * i);
        const double dir = c.wind_direction + (i - 1) * 0.35 + 0.1 * (unit(hash(sd, 7, i)) - 0.5);
        const double k = 2 * kPi / len;
        swell.push_back({k * std::cos(dir), k * std::sin(dir), std::sqrt(9.81 * k),
                         c.swell * (i == 0 ? 0.6 : 0.35), 2 * kPi * unit(hash(sd, 8, i))});
      }
    }
    const double tiles[3] = {21.0, 5.3, 1.35};
    const double slopes[3] = {0.055, 0.06, 0.05};
    for (int i = 0; i < 3; ++i) {
      const double rot = 2 * kPi * unit(hash(sd, 9, i));
      const double dir = c.wind_direction + 0.5 * (unit(hash(sd, 10, i)) - 0.5);
      const double speed = 0.25 + 0.55 * std::sqrt(tiles[i]);  // roughly gravity waves
      octaves.push_back({tiles[i], slopes[i] * c.ripple, std::cos(rot), std::sin(rot),
                         speed * std::cos(dir), speed * std::sin(dir),
                         1000 * unit(hash(sd, 11, i)), 1000 * unit(hash(sd, 12, i))});
    }
    base_roughness = 0.0025 * (0.5 + c.ripple);
    cloud_dx = std::cos(c.wind_direction + 0.3);
    cloud_dy = std::sin(c.wind_direction + 0.3);
    for (int i = 0; i < 9; ++i) shake_phase[i] = 2 * kPi * unit(hash(sd, 20, i));
    for (int i = 0; i < 3; ++i) exposure_phase[i] = 2 * kPi * unit(hash(sd, 21, i));
    const double cl = c.clouds;
    sky_horizon = lerp({0.90f, 0.84f, 0.77f}, {0.80f, 0.80f, 0.79f}, cl);
    sky_zenith = lerp({0.80f, 0.52f, 0.27f}, {0.70f, 0.66f, 0.63f}, cl * cl);
    water_colour = c.water == Water::Lake ? cv::Vec3f(0.30f, 0.28f, 0.11f)
                                          : cv::Vec3f(0.17f, 0.30f, 0.42f);
    ambient = lerp({0.42f, 0.38f, 0.34f}, {0.48f, 0.48f, 0.48f}, cl);
  }

  // --- waves -------------------------------------------------------------

  double swell_height(double x, double y, double t, double *gx = nullptr,
                      double *gy = nullptr) const {
    double h = 0, ax = 0, ay = 0;
    for (const Swell &w : swell) {
      const double ph = w.kx * x + w.ky * y - w.omega * t + w.phase;
      double sn, cs;
      ::sincos(ph, &sn, &cs);  // glibc: both for the price of one
      h += w.a * sn;
      ax += w.a * cs * w.kx;
      ay += w.a * cs * w.ky;
    }
    if (gx) *gx = ax;
    if (gy) *gy = ay;
    return h;
  }

  // Is the point (on the boat or buoy) under the water, or behind a crest as
  // seen from `eye`?
  bool under_water(const cv::Vec3d &p, const cv::Vec3d &eye, double t) const {
    if (occlusion == Occlusion::None) return false;
    if (p[2] < swell_height(p[0], p[1], t)) return true;
    if (swell.empty() || occlusion == Occlusion::Surface) return false;
    const cv::Vec3d v = eye - p;
    const double d = std::hypot(v[0], v[1]);
    for (double s : {0.1, 0.22, 0.38, 0.6, 0.9, 1.3, 1.8, 2.4, 3.1, 3.9, 4.8, 5.8, 7.0}) {
      if (s >= d) break;
      const cv::Vec3d q = p + v * (s / d);
      if (q[2] < swell_height(q[0], q[1], t)) return true;
    }
    return false;
  }

  // --- clouds ------------------------------------------------------------

  double cloud_density(double x, double y, double t) const {
    const double cl = scene.conditions.clouds;
    if (cl <= 0) return 0;
    const double m = scene.conditions.cloud_speed * t;
    x -= cloud_dx * m;
    y -= cloud_dy * m;
    const double v = 0.5 + 0.16 * smooth.height(x / 2300.0, y / 2300.0) +
                     0.08 * smooth.height(y / 760.0 + 0.37, -x / 760.0) +
                     0.035 * smooth.height(x / 260.0 + 0.61, y / 260.0 + 0.13);
    return smoothstep(1.0 - cl - 0.08, 1.0 - cl + 0.12, v);
  }

  // Sunlight reaching a point on the water plane (1 = full sun).
  double sunlight(double x, double y, double t) const {
    if (scene.conditions.clouds <= 0) return 1;
    const double k = kCloudHeight / std::max(0.05, sun[2]);
    return 1.0 - 0.62 * cloud_density(x + sun[0] * k, y + sun[1] * k, t);
  }

  // --- sky ---------------------------------------------------------------

  cv::Vec3f sky(const cv::Vec3d &d, const cv::Vec3d &eye, double t, bool detail) const {
    const double e = std::max(0.0, d[2]);
    cv::Vec3f c = lerp(sky_horizon, sky_zenith, std::sqrt(e));
    const double cg = d.dot(sun);
    const double g = 1 - cg;  // ~ angle^2 / 2
    const double cl = scene.conditions.clouds;
    c += sun_colour * float((1 - 0.7 * cl) * (0.45 * std::exp(-g * 90) + 0.14 * std::exp(-g * 7)));
    if (detail) {
      if (cl > 0 && d[2] > 0.004) {
        const double s = (kCloudHeight - eye[2]) / d[2];
        const double dens = cloud_density(eye[0] + s * d[0], eye[1] + s * d[1], t) *
                            (1 - smoothstep(6000, 30000, s));
        const cv::Vec3f cloud = cv::Vec3f(0.93f, 0.94f, 0.95f) * float(0.78 + 0.3 * std::max(0.0, cg));
        c = lerp(c, cloud, dens * 0.92);
      }
      if (cg > std::cos(0.0095)) c += sun_colour * 8.0f;  // the sun's disc
    }
    return c;
  }

  // --- the shore -----------------------------------------------------------

  // Colour of the shore wall (a vertical band of trees, beach, buildings) at
  // along-shore position `a` (m) and height z, or false above it.
  bool shore_wall(double a, double z, cv::Vec3f *out) const {
    const Conditions &c = scene.conditions;
    const double seg_len = 26;
    const int64_t seg = int64_t(std::floor(a / seg_len));
    const double in = a - seg * seg_len;
    const double r = unit(hash(seed, 31, uint64_t(seg)));
    const double beach = 0.7 + 0.35 * smooth.height(a / 90.0, 0.3);
    if (c.red_on_shore) {
      const double rr = unit(hash(seed, 33, uint64_t(seg)));
      if (rr < 0.5) {  // a red boat or kayak pulled up on the beach
        const double b0 = 4 + 12 * unit(hash(seed, 34, uint64_t(seg)));
        const double len = 2.5 + 3 * rr;
        if (in > b0 && in < b0 + len && z < 0.55 + 0.25 * std::sin((in - b0) / len * kPi)) {
          *out = {0.10f, 0.11f, 0.80f};
          return true;
        }
      }
    }
    if (r < 0.16 || (c.red_on_shore && r < 0.3)) {  // a house
      const double w = 9 + 9 * unit(hash(seed, 35, uint64_t(seg)));
      const double h = 4 + 4 * unit(hash(seed, 36, uint64_t(seg)));
      if (in > 3 && in < 3 + w && z < h + 1.6) {
        if (z > h) {
          const bool red = c.red_on_shore || unit(hash(seed, 37, uint64_t(seg))) < 0.35;
          *out = red ? cv::Vec3f(0.12f, 0.16f, 0.62f) : cv::Vec3f(0.33f, 0.33f, 0.36f);
        } else {
          *out = cv::Vec3f(0.78f, 0.80f, 0.80f) *
                 float(0.92 + 0.08 * ripple.height(in / 3.0, z / 3.0));
          if (std::fmod(in, 3.0) > 1.8 && std::fmod(z, 2.6) > 1.2) *out *= 0.35f;  // windows
        }
        return true;
      }
    }
    if (z < beach) {
      *out = cv::Vec3f(0.55f, 0.66f, 0.74f) * float(0.9 + 0.1 * ripple.height(a / 4.0, z));
      return true;
    }
    const double trees = c.tree_height * (0.8 + 0.18 * smooth.height(a / 150.0, 0.7)) +
                         0.9 * smooth.height(a / 31.0, 0.2) + 0.35 * ripple.height(a / 60.0, 0.2);
    if (z < trees) {
      const double n = ripple.height(a / 9.0, z / 9.0) * 0.5 + ripple.height(a / 2.3, z / 2.3) * 0.5;
      *out = cv::Vec3f(0.13f, 0.30f, 0.19f) * float(0.75 + 0.18 * n + 0.1 * (z / trees));
      return true;
    }
    return false;
  }

  // --- water ---------------------------------------------------------------

  struct Foam {
    double x0 = 0, y0 = 0, cell = 1;
    int nx = 0, ny = 0;
    std::vector<float> v;
    float at(double x, double y) const {
      if (nx == 0) return 0;
      const double u = (x - x0) / cell, w = (y - y0) / cell;
      if (u < 0 || w < 0 || u >= nx - 1 || w >= ny - 1) return 0;
      const int i = int(u), j = int(w);
      const float a = float(u - i), b = float(w - j);
      const float *p = &v[size_t(j) * nx + i];
      return (p[0] * (1 - a) + p[1] * a) * (1 - b) + (p[nx] * (1 - a) + p[nx + 1] * a) * b;
    }
  };

  // The wake: foam along the boat's track of the last seconds, a turbulent
  // strip behind the stern that widens and fades, and two diverging arms.
  Foam make_foam(double t) const {
    Foam f;
    const double strength = scene.conditions.wake;
    if (strength <= 0) return f;
    struct Blob {
      double x, y, w, i;
    };
    std::vector<Blob> blobs;
    for (double age = 0; age < 7.0; age += (age < 1.5 ? 0.03 : 0.08)) {
      const BoatState s = scene.boat.at(t - age);
      const double vf = clamp01((s.speed - 0.4) / 4.0);
      if (vf <= 0) continue;
      const double cx = s.x - 0.62 * std::cos(s.heading), cy = s.y - 0.62 * std::sin(s.heading);
      const double px = -std::sin(s.heading), py = std::cos(s.heading);
      const double k = strength * vf;
      blobs.push_back({cx, cy, 0.13 + 0.2 * age, k * 0.95 * std::exp(-age / 1.5)});
      const double spread = s.speed * age * 0.33 + 0.1;
      const double wa = 0.08 + 0.1 * age, ia = k * 0.32 * std::exp(-age / 0.9);
      blobs.push_back({cx + px * spread, cy + py * spread, wa, ia});
      blobs.push_back({cx - px * spread, cy - py * spread, wa, ia});
    }
    if (blobs.empty()) return f;
    double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
    for (const Blob &b : blobs) {
      x0 = std::min(x0, b.x - 2.5 * b.w);
      y0 = std::min(y0, b.y - 2.5 * b.w);
      x1 = std::max(x1, b.x + 2.5 * b.w);
      y1 = std::max(y1, b.y + 2.5 * b.w);
    }
    f.cell = std::max(0.05, std::max(x1 - x0, y1 - y0) / 420.0);
    f.x0 = x0;
    f.y0 = y0;
    f.nx = int(std::ceil((x1 - x0) / f.cell)) + 2;
    f.ny = int(std::ceil((y1 - y0) / f.cell)) + 2;
    f.v.assign(size_t(f.nx) * f.ny, 0.0f);
    for (const Blob &b : blobs) {
      const int i0 = std::max(0, int((b.x - 2.5 * b.w - x0) / f.cell));
      const int i1 = std::min(f.nx - 1, int((b.x + 2.5 * b.w - x0) / f.cell) + 1);
      const int j0 = std::max(0, int((b.y - 2.5 * b.w - y0) / f.cell));
      const int j1 = std::min(f.ny - 1, int((b.y + 2.5 * b.w - y0) / f.cell) + 1);
      const double iw = 1.0 / (b.w * b.w);
      for (int j = j0; j <= j1; ++j) {
        const double dy = y0 + j * f.cell - b.y;
        float *row = &f.v[size_t(j) * f.nx];
        for (int i = i0; i <= i1; ++i) {
          const double dx = x0 + i * f.cell - b.x;
          const double q = (dx * dx + dy * dy) * iw;
          if (q > 6.25) continue;
          row[i] = std::max(row[i], float(b.i * std::exp(-q)));
        }
      }
    }
    return f;
  }

  // Colour of the water at p (on z = 0) seen along the unit ray d from `eye`
  // at distance `dist`, the pixel's footprint being `rho` metres.
  cv::Vec3f water(const cv::Vec3d &p, const cv::Vec3d &d, double dist, double rho, double t,
                  const Foam &foam) const {
    double sx = 0, sy = 0, lost = 0;
    for (const Octave &o : octaves) {
      const double lam = o.tile / 9.0;  // the octave's typical short wavelength
      const double fade = clamp01((lam / rho - 1.0) / 2.0);
      if (fade > 0) {
        const double wx = p[0] - o.vx * t + o.ox, wy = p[1] - o.vy * t + o.oy;
        const double u = (o.cs * wx + o.sn * wy) / o.tile, v = (-o.sn * wx + o.cs * wy) / o.tile;
        const cv::Vec3f g = ripple.sample(u, v);
        const double k = o.slope * fade;
        sx += k * (o.cs * g[1] - o.sn * g[2]);
        sy += k * (o.sn * g[1] + o.cs * g[2]);
      }
      lost += (1 - fade * fade) * o.slope * o.slope;
    }
    if (!swell.empty()) {
      double gx, gy;
      swell_height(p[0], p[1], t, &gx, &gy);
      sx += gx;
      sy += gy;
    }
    const cv::Vec3d n = normalized(cv::Vec3d(-sx, -sy, 1));
    const double ci = std::max(0.02, -d.dot(n));
    const double m = 1 - ci, m2 = m * m;
    const double fres = 0.02 + 0.98 * m2 * m2 * m;
    cv::Vec3d r = d + 2 * ci * n;
    if (r[2] < 0.01) r = normalized(cv::Vec3d(r[0], r[1], 0.01));
    const cv::Vec3f sky_r = sky(r, p, t, false);
    const double light = sunlight(p[0], p[1], t);
    // sun glint (Beckmann distribution, mean square slope s2)
    const cv::Vec3d h = normalized(sun - d);
    const double nh = std::max(1e-3, n.dot(h));
    const double tan2 = (1 - nh * nh) / (nh * nh);
    const double s2 = 2 * (base_roughness + lost);
    const double q = tan2 / s2;
    const double glint =
        q > 40 ? 0.0
               : std::min(30.0, std::exp(-q) / (kPi * s2 * nh * nh * nh * nh) * fres / (4 * ci) *
                                    2.6 * light);
    // body colour: patches, lit from the sun's side of each wave
    const double slope_lit = scene.conditions.water == Water::Lake ? 1.6 : 0.9;
    const double patch = smooth.height(p[0] / 70.0, p[1] / 70.0);
    const double lit = (0.55 + 0.45 * light) * (1 + slope_lit * (sx * sun[0] + sy * sun[1]));
    cv::Vec3f body = water_colour * float(std::max(0.2, lit) * (1 + 0.09 * patch));
    if (scene.conditions.water == Water::Flood)
      body += cv::Vec3f(-0.01f, 0.01f, 0.03f) * float(smooth.height(p[1] / 23.0, p[0] / 23.0));
    cv::Vec3f c = body * float(1 - fres) + sky_r * float(fres) + sun_colour * float(glint);
    const float fo = foam.at(p[0], p[1]);
    if (fo > 0.01f) {
      const double brk = ripple.height(p[0] / 2.3, p[1] / 2.3) * 0.45 + ripple.height(p[0] / 0.9, p[1] / 0.9) * 0.25;
      const double a = clamp01(fo * (1.0 + 0.9 * brk) - 0.08) * 0.9;
      c = lerp(c, cv::Vec3f(0.86f, 0.88f, 0.88f) * float(0.65 + 0.35 * light), a);
    }
    return lerp(c, sky_horizon, 1 - std::exp(-dist / kVisibility));
  }

  // Colour seen along a pixel ray (not normalized) from the camera; `cls`
  // gets 0 water, 1 shore wall, 2 land behind it, 3 sky.
  cv::Vec3f trace(const cv::Vec3d &ray, const Camera &cam, double t, const Foam &foam,
                  int *cls) const {
    const double len = cv::norm(ray);
    const cv::Vec3d d = ray / len;
    const cv::Vec3d &e = cam.centre();
    const double tw = d[2] < -1e-9 ? -e[2] / d[2] : 1e300;  // distance to the water
    const double rs = scene.conditions.shore_distance;
    if (rs > 0) {
      const double a = d[0] * d[0] + d[1] * d[1];
      if (a > 1e-12) {
        const double b = e[0] * d[0] + e[1] * d[1];
        const double cc = e[0] * e[0] + e[1] * e[1] - rs * rs;
        const double disc = b * b - a * cc;
        if (disc >= 0) {
          const double s = (-b + std::sqrt(disc)) / a;  // the camera is inside the circle
          if (s > 0 && s < tw) {
            const double z = e[2] + s * d[2];
            const double px = e[0] + s * d[0], py = e[1] + s * d[1];
            const double along = std::atan2(py, px) * rs;
            cv::Vec3f c;
            const double haze = 1 - std::exp(-s / kVisibility);
            if (z >= 0 && shore_wall(along, z, &c)) {
              const double light = sunlight(px, py, t);
              c *= float(0.55 + 0.55 * light);
              *cls = 1;
              return lerp(c, sky_horizon, haze);
            }
            if (d[2] < 0) {  // over the tree tops onto the land behind
              const double sl = -e[2] / d[2];
              const double lx = e[0] + sl * d[0], ly = e[1] + sl * d[1];
              c = cv::Vec3f(0.14f, 0.31f, 0.22f) *
                  float(0.8 + 0.2 * smooth.height(lx / 60.0, ly / 60.0) +
                        0.1 * ripple.height(lx / 13.0, ly / 13.0));
              c *= float(0.55 + 0.55 * sunlight(lx, ly, t));
              *cls = 2;
              return lerp(c, sky_horizon, 1 - std::exp(-sl / kVisibility));
            }
            *cls = 3;
            return sky(d, e, t, true);
          }
        }
      }
    }
    if (tw < 1e299) {
      const cv::Vec3d p(e[0] + tw * d[0], e[1] + tw * d[1], 0.0);
      // footprint: the pixel's size across the ray, stretched on the plane
      const double rho = tw / (cam.focal() * len) / std::sqrt(std::max(0.03, -d[2]));
      *cls = 0;
      return water(p, d, tw, rho, t, foam);
    }
    *cls = 3;
    return sky(d, e, t, true);
  }

  // The background (water, shore, sky) for the camera at time t, CV_32FC3.
  void background(const Camera &cam, double t, const Foam &foam, cv::Mat &out) const {
    out.create(size, CV_32FC3);
    cv::Mat &cls = cls_buffer;
    cls.create(size, CV_8U);
    const cv::Matx33d rt = cam.rotation().t();
    const double f = cam.focal(), cx = cam.principal().x, cy = cam.principal().y;
    auto ray = [&](double x, double y) {
      return rt * cv::Vec3d((x - cx) / f, (y - cy) / f, 1.0);
    };
    cv::parallel_for_(cv::Range(0, size.height), [&](const cv::Range &rows) {
      for (int y = rows.start; y < rows.end; ++y) {
        cv::Vec3f *o = out.ptr<cv::Vec3f>(y);
        uchar *k = cls.ptr<uchar>(y);
        for (int x = 0; x < size.width; ++x) {
          int c = 0;
          o[x] = trace(ray(x, y), cam, t, foam, &c);
          k[x] = uchar(c);
        }
      }
    });
    // Anti-alias the edges between water, shore and sky: 3 x 3 rays there.
    cv::parallel_for_(cv::Range(0, size.height), [&](const cv::Range &rows) {
      for (int y = rows.start; y < rows.end; ++y) {
        const uchar *k = cls.ptr<uchar>(y);
        const uchar *up = cls.ptr<uchar>(std::max(0, y - 1));
        const uchar *dn = cls.ptr<uchar>(std::min(size.height - 1, y + 1));
        cv::Vec3f *o = out.ptr<cv::Vec3f>(y);
        for (int x = 0; x < size.width; ++x) {
          const int xl = std::max(0, x - 1), xr = std::min(size.width - 1, x + 1);
          if (k[x] == k[xl] && k[x] == k[xr] && k[x] == up[x] && k[x] == dn[x]) continue;
          cv::Vec3f acc(0, 0, 0);
          for (int j = 0; j < 3; ++j)
            for (int i = 0; i < 3; ++i) {
              int c = 0;
              cv::Vec3f v = trace(ray(x + (i - 1) / 3.0, y + (j - 1) / 3.0), cam, t, foam, &c);
              acc += cv::Vec3f(std::min(v[0], 2.0f), std::min(v[1], 2.0f), std::min(v[2], 2.0f));
            }
          o[x] = acc / 9.0f;
        }
      }
    });
  }

  // --- objects -----------------------------------------------------------------

  BoatPose boat_pose(double t) const {
    const BoatState s = scene.boat.at(t);
    BoatPose p;
    double gx = 0, gy = 0;
    const double h = swell_height(s.x, s.y, t, &gx, &gy);
    const double fx = std::cos(s.heading), fy = std::sin(s.heading);
    const double bob = 0.006 * std::sin(2 * kPi * 0.7 * t + shake_phase[0]);
    p.position = cv::Vec3d(s.x, s.y, h + bob);
    p.heading = s.heading;
    p.pitch = 0.8 * std::atan(gx * fx + gy * fy) + 0.05 * clamp01(s.speed / 6.0) +
              0.012 * std::sin(2 * kPi * 0.45 * t + shake_phase[1]);
    p.roll = 0.8 * std::atan(-gx * fy + gy * fx) + 0.02 * std::sin(2 * kPi * 0.55 * t + shake_phase[2]);
    return p;
  }

  BoatPose buoy_pose(const Buoy &b, double t, int i) const {
    BoatPose p;
    const cv::Vec2d at = b.at(t);
    const double h = swell_height(at[0], at[1], t);
    p.position = cv::Vec3d(at[0], at[1], h + 0.01 * std::sin(2 * kPi * 0.8 * t + i));
    p.heading = 0.3 * i;
    p.roll = 0.06 * std::sin(2 * kPi * 0.5 * t + 2 * i);
    return p;
  }

  Camera camera(double t) const {
    CameraPose p = scene.camera(t, scene.boat);
    const double a = scene.conditions.shake;
    if (a > 0) {
      const double fr[3] = {1.3, 3.1, 6.7};
      double o[3] = {0, 0, 0};
      for (int axis = 0; axis < 3; ++axis)
        for (int i = 0; i < 3; ++i)
          o[axis] += (i == 0 ? 0.6 : i == 1 ? 0.3 : 0.15) *
                     std::sin(2 * kPi * fr[i] * (1 + 0.1 * axis) * t + shake_phase[axis * 3 + i]);
      p.yaw += a * o[0];
      p.pitch += a * o[1];
      p.roll += 0.6 * a * o[2];
    }
    return Camera(size, scene.hfov, p);
  }

  // Rasterizes the objects seen by `cam` at time t with n x n samples per
  // pixel, adding weight * (colour, coverage) into `acc`.
  void draw_objects(const std::vector<Object> &objects, const Camera &cam, double t, int n,
                    double weight, Accum &acc) const {
    const cv::Rect frame(0, 0, size.width, size.height);
    const double f = cam.focal(), cx = cam.principal().x, cy = cam.principal().y;
    std::vector<CamTri> tris;
    std::vector<cv::Rect> rects(objects.size());
    std::vector<std::array<cv::Vec3d, 3>> clipped;
    for (size_t k = 0; k < objects.size(); ++k) {
      const Object &o = objects[k];
      double u0 = 1e300, v0 = 1e300, u1 = -1e300, v1 = -1e300;
      for (const Tri &tri : *o.mesh) {
        cv::Vec3d w[3], c[3];
        for (int i = 0; i < 3; ++i) {
          w[i] = o.pose.position + o.rot * tri.p[i];
          c[i] = cam.to_camera(w[i]);
        }
        cv::Vec3d nw = (w[1] - w[0]).cross(w[2] - w[0]);
        const double nn = cv::norm(nw);
        if (nn < 1e-14) continue;
        nw /= nn;
        clipped.clear();
        clip_near(c, clipped);
        for (const auto &ct : clipped) {
          CamTri t{ct[0], ct[1], ct[2], nw, int(k), tri.mat, {}};
          // vertex normals at the (possibly clipped) corners, by barycentric weights
          for (int i = 0; i < 3; ++i) {
            const cv::Vec3d wgt = barycentric(c, ct[i]);
            t.nv[i] = normalized(o.rot * (tri.n[0] * wgt[0] + tri.n[1] * wgt[1] + tri.n[2] * wgt[2]));
          }
          tris.push_back(t);
          for (const cv::Vec3d &v : ct) {
            const double u = f * v[0] / v[2] + cx, vv = f * v[1] / v[2] + cy;
            u0 = std::min(u0, u);
            u1 = std::max(u1, u);
            v0 = std::min(v0, vv);
            v1 = std::max(v1, vv);
          }
        }
      }
      if (u1 < u0) continue;
      const double lim = 1e7;
      u0 = std::max(u0, -lim), v0 = std::max(v0, -lim), u1 = std::min(u1, lim), v1 = std::min(v1, lim);
      const cv::Rect r(cv::Point(int(std::floor(u0 + 0.5)) - 1, int(std::floor(v0 + 0.5)) - 1),
                       cv::Point(int(std::floor(u1 + 0.5)) + 2, int(std::floor(v1 + 0.5)) + 2));
      rects[k] = r & frame;
    }
    // Objects whose regions overlap share a z-buffer.
    std::vector<int> group(objects.size());
    for (size_t k = 0; k < objects.size(); ++k) group[k] = int(k);
    for (bool merged = true; merged;) {
      merged = false;
      for (size_t a = 0; a < objects.size(); ++a)
        for (size_t b = a + 1; b < objects.size(); ++b)
          if (group[a] != group[b] && rects[a].area() > 0 && rects[b].area() > 0 &&
              (rects[a] & rects[b]).area() > 0) {
            const int from = group[b], to = group[a];
            for (int &g : group)
              if (g == from) g = to;
            rects[a] = rects[b] = rects[a] | rects[b];
            merged = true;
          }
    }
    for (size_t g = 0; g < objects.size(); ++g) {
      cv::Rect region;
      for (size_t k = 0; k < objects.size(); ++k)
        if (group[k] == int(g)) region |= rects[k];
      if (region.area() <= 0) continue;
      draw_region(objects, tris, group, int(g), region, cam, t, n, weight, acc);
    }
  }

  void draw_region(const std::vector<Object> &objects, const std::vector<CamTri> &tris,
                   const std::vector<int> &group, int g, const cv::Rect &region,
                   const Camera &cam, double t, int n, double weight, Accum &acc) const {
    // Keep the supersampled buffers bounded: fewer samples for huge regions.
    while (n > 1 && double(region.area()) * n * n > 12e6) --n;
    const int ws = region.width * n, hs = region.height * n;
    std::vector<float> depth(size_t(ws) * hs, std::numeric_limits<float>::infinity());
    std::vector<int> owner(size_t(ws) * hs, -1);
    const double f = cam.focal(), cx = cam.principal().x, cy = cam.principal().y;
    // subsample (gx, gy) <-> pixel coordinates
    const double inv = 1.0 / n;
    auto pu = [&](double gx) { return region.x - 0.5 + (gx + 0.5) * inv; };
    auto pv = [&](double gy) { return region.y - 0.5 + (gy + 0.5) * inv; };
    for (size_t k = 0; k < tris.size(); ++k) {
      const CamTri &tr = tris[k];
      if (group[tr.object] != g) continue;
      const cv::Vec3d *v[3] = {&tr.a, &tr.b, &tr.c};
      double gxs[3], gys[3];
      for (int i = 0; i < 3; ++i) {
        const double u = f * (*v[i])[0] / (*v[i])[2] + cx, w = f * (*v[i])[1] / (*v[i])[2] + cy;
        gxs[i] = (u - region.x + 0.5) * n - 0.5;
        gys[i] = (w - region.y + 0.5) * n - 0.5;
      }
      const double area = (gxs[1] - gxs[0]) * (gys[2] - gys[0]) - (gxs[2] - gxs[0]) * (gys[1] - gys[0]);
      if (std::abs(area) < 1e-12) continue;
      const double sgn = area > 0 ? 1 : -1;
      const int x0 = std::max(0, int(std::ceil(std::min({gxs[0], gxs[1], gxs[2]}) - 1e-9)));
      const int x1 = std::min(ws - 1, int(std::floor(std::max({gxs[0], gxs[1], gxs[2]}) + 1e-9)));
      const int y0 = std::max(0, int(std::ceil(std::min({gys[0], gys[1], gys[2]}) - 1e-9)));
      const int y1 = std::min(hs - 1, int(std::floor(std::max({gys[0], gys[1], gys[2]}) + 1e-9)));
      if (x0 > x1 || y0 > y1) continue;
      // the triangle's plane in the camera frame: nc . X = dd
      const cv::Vec3d nc = (tr.b - tr.a).cross(tr.c - tr.a);
      const double dd = nc.dot(tr.a);
      const double eps = 1e-9 * std::abs(area);
      for (int gy = y0; gy <= y1; ++gy) {
        const double yv = (pv(gy) - cy) / f;
        for (int gx = x0; gx <= x1; ++gx) {
          double e[3];
          bool inside = true;
          for (int i = 0; i < 3 && inside; ++i) {
            const int j = (i + 1) % 3;
            e[i] = sgn * ((gxs[j] - gxs[i]) * (gy - gys[i]) - (gys[j] - gys[i]) * (gx - gxs[i]));
            inside = e[i] >= -eps;
          }
          if (!inside) continue;
          const double xv = (pu(gx) - cx) / f;
          const double den = nc[0] * xv + nc[1] * yv + nc[2];
          if (std::abs(den) < 1e-300) continue;
          const double z = dd / den;
          if (!(z > kNear)) continue;
          const size_t idx = size_t(gy) * ws + gx;
          if (z < depth[idx]) {
            depth[idx] = float(z);
            owner[idx] = int(k);
          }
        }
      }
    }
    // Resolve: drop samples under the waves, shade the rest, sum per pixel.
    const cv::Matx33d rt = cam.rotation().t();
    const cv::Vec3d &eye = cam.centre();
    const float w = float(weight / (n * n));
    std::vector<cv::Matx33d> inv_rot(objects.size());
    for (size_t k = 0; k < objects.size(); ++k) inv_rot[k] = objects[k].rot.t();
    cv::parallel_for_(cv::Range(0, region.height), [&](const cv::Range &rows) {
      for (int py = rows.start; py < rows.end; ++py) {
        cv::Vec3f *col = acc.colour.ptr<cv::Vec3f>(region.y + py) + region.x;
        float *any = acc.any.ptr<float>(region.y + py) + region.x;
        float *boat = acc.boat.ptr<float>(region.y + py) + region.x;
        for (int px = 0; px < region.width; ++px) {
          cv::Vec3f c(0, 0, 0);
          int na = 0, nb = 0;
          for (int j = 0; j < n; ++j) {
            const int gy = py * n + j;
            for (int i = 0; i < n; ++i) {
              const int gx = px * n + i;
              const size_t idx = size_t(gy) * ws + gx;
              const int k = owner[idx];
              if (k < 0) continue;
              const cv::Vec3d r = rt * cv::Vec3d((pu(gx) - cx) / f, (pv(gy) - cy) / f, 1.0);
              const cv::Vec3d p = eye + r * double(depth[idx]);
              if (under_water(p, eye, t)) continue;
              const CamTri &tr = tris[k];
              const Object &o = objects[tr.object];
              c += shade(o, inv_rot[tr.object], tr, p, eye, r * double(depth[idx]), cam);
              ++na;
              if (o.id == 1) ++nb;
            }
          }
          if (na == 0) continue;
          col[px] += c * w;
          any[px] += na * w;
          boat[px] += nb * w;
        }
      }
    });
  }

  cv::Vec3f shade(const Object &o, const cv::Matx33d &inv_rot, const CamTri &tr,
                  const cv::Vec3d &p, const cv::Vec3d &eye, const cv::Vec3d &rel,
                  const Camera &cam) const {
    const cv::Vec3d v = normalized(eye - p);
    const double side = tr.n.dot(v) < 0 ? -1.0 : 1.0;  // the face seen from behind
    const cv::Vec3d w = barycentric({tr.a, tr.b, tr.c}, cam.rotation() * rel);
    cv::Vec3d n = normalized(tr.nv[0] * w[0] + tr.nv[1] * w[1] + tr.nv[2] * w[2]) * side;
    if (n.dot(v) < 0.05) n = tr.n * side;  // keep silhouettes lit like their face
    cv::Vec3f alb = boat_albedo(tr.mat, inv_rot * (p - o.pose.position));
    if (tr.mat == kBall) alb = mul(alb, o.tint);
    const double ndl = std::max(0.0, n.dot(sun));
    const cv::Vec3f light =
        ambient * float(0.55 + 0.45 * n[2]) + sun_colour * float(0.8 * ndl * o.light);
    const cv::Vec3d h = normalized(sun + v);
    const double spec = (tr.mat == kMotor || tr.mat == kMotorTop ? 0.12 : 0.06) *
                        std::pow(std::max(0.0, n.dot(h)), 30) * o.light;
    return mul(alb, light) + sun_colour * float(spec);
  }

  std::vector<Object> objects(double t, bool with_buoys) const {
    std::vector<Object> obj;
    const BoatPose bp = boat_pose(t);
    obj.push_back({&boat_mesh, bp, bp.rotation(), 1, {1, 1, 1},
                   sunlight(bp.position[0], bp.position[1], t)});
    if (with_buoys) {
      for (size_t i = 0; i < scene.buoys.size(); ++i) {
        const Buoy &b = scene.buoys[i];
        BoatPose p = buoy_pose(b, t, int(i));
        // the unit ball scaled to the buoy's radius
        obj.push_back({&ball, p, p.rotation() * b.radius, 2, b.colour,
                       sunlight(p.position[0], p.position[1], t)});
      }
    }
    return obj;
  }

  // --- the camera's picture ------------------------------------------------

  // Blurs the background along (dx, dy) pixels (the camera's motion during
  // the exposure).
  static void line_blur(cv::Mat &img, double dx, double dy) {
    const double len = std::hypot(dx, dy);
    if (len < 0.75) return;
    const int k = std::min(24, int(std::ceil(len)) + 1);
    cv::Mat acc = cv::Mat::zeros(img.size(), img.type()), shifted;
    for (int i = 0; i < k; ++i) {
      const double s = double(i) / (k - 1) - 0.5;
      const cv::Matx23d m(1, 0, s * dx, 0, 1, s * dy);
      cv::warpAffine(img, shifted, m, img.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
      acc += shifted;
    }
    img = acc / double(k);
  }

  // How strongly the sun is in view (1 inside the frame, fading to 0 at 40%
  // of the width outside) and where.
  double glare(const Camera &cam, cv::Point2d *where) const {
    cv::Point2d p;
    if (!cam.project(cam.centre() + sun * 1e6, &p)) return 0;
    const double dx = std::max({0.0, -p.x, p.x - (size.width - 1)});
    const double dy = std::max({0.0, -p.y, p.y - (size.height - 1)});
    *where = p;
    return clamp01(1 - std::hypot(dx, dy) / (0.4 * size.width));
  }

  cv::Mat develop(const cv::Mat &lin, const Camera &cam, double t, int index) const {
    const Conditions &c = scene.conditions;
    cv::Point2d sp;
    const double g = glare(cam, &sp) * c.glare_cast;
    const double drift = c.exposure_drift * (0.6 * std::sin(2 * kPi * t / 6.3 + exposure_phase[0]) +
                                             0.4 * std::sin(2 * kPi * t / 2.7 + exposure_phase[1]));
    const float gain = float((1 + drift) * (1 - 0.28 * g));
    const cv::Vec3f wb(float(1 - 0.14 * g), float(1 - 0.02 * g), float(1 + 0.1 * g));
    const float sat = float(1 - 0.5 * g);
    const float sigma = float(c.noise / 255.0);
    const double diag = std::hypot(size.width, size.height);
    cv::Mat out(size, CV_8UC3);  // handed out with the frame
    cv::parallel_for_(cv::Range(0, size.height), [&](const cv::Range &rows) {
      for (int y = rows.start; y < rows.end; ++y) {
        const cv::Vec3f *in = lin.ptr<cv::Vec3f>(y);
        cv::Vec3b *o = out.ptr<cv::Vec3b>(y);
        for (int x = 0; x < size.width; ++x) {
          cv::Vec3f v = in[x];
          const double rx = (x - cam.principal().x) / diag, ry = (y - cam.principal().y) / diag;
          const float k = gain * float(1 - 0.8 * (rx * rx + ry * ry));
          if (g > 0) {  // veiling glare around the sun
            const double r = std::hypot(x - sp.x, y - sp.y) / size.width;
            v += sun_colour * float(g * (0.45 * std::exp(-r / 0.12) + 0.1 * std::exp(-r / 0.6)));
          }
          v = mul(v, wb) * k;
          const float l = 0.114f * v[0] + 0.587f * v[1] + 0.299f * v[2];
          v = cv::Vec3f(l, l, l) + (v - cv::Vec3f(l, l, l)) * sat;
          const uint64_t hh = hash(seed, uint64_t(index), uint64_t(y) * 65536 + x);
          const float nl = gauss(hh) * 0.8f;
          for (int ch = 0; ch < 3; ++ch) {
            float a = std::max(0.0f, v[ch]);
            if (a > 0.82f) a = 0.82f + 0.18f * (1 - std::exp(-(a - 0.82f) / 0.18f));  // shoulder
            const float s = sigma * (0.7f + 0.6f * a);
            a += s * (nl + 0.6f * gauss(mix64(hh + ch + 1)));
            o[x][ch] = cv::saturate_cast<uchar>(a * 255.0f);
          }
        }
      }
    });
    return out;
  }

  Frame render(int index) const {
    const double t = double(index) / scene.fps;
    const Camera cam = camera(t);
    const Foam foam = make_foam(t);
    cv::Mat &lin = lin_buffer;  // reused: no page faults for fresh frames
    background(cam, t, foam, lin);

    // Motion blur: the exposure is sampled at ns instants; the background
    // is smeared along the camera's image motion.
    const double sh = scene.conditions.shutter;
    int ns = 1;
    if (sh > 0) {
      const Camera c0 = camera(t - sh / 2), c1 = camera(t + sh / 2);
      cv::Point2d a, b;
      const cv::Vec3d bc0 = boat_pose(t - sh / 2).position, bc1 = boat_pose(t + sh / 2).position;
      if (c0.project(bc0, &a) && c1.project(bc1, &b))
        ns = std::clamp(int(std::ceil(std::hypot(b.x - a.x, b.y - a.y) / 0.7)), 1, 16);
      cv::Vec3d gp;
      const cv::Point2d mid = cam.principal();
      if (!cam.cast_to_water(mid, &gp) || cv::norm(gp - cam.centre()) > 2000)
        gp = cam.centre() + normalized(cam.ray(mid)) * 2000.0;
      if (c0.project(gp, &a) && c1.project(gp, &b)) line_blur(lin, b.x - a.x, b.y - a.y);
    }
    Accum &acc = acc_buffer;
    acc.colour.create(size, CV_32FC3);
    acc.any.create(size, CV_32F);
    acc.boat.create(size, CV_32F);
    acc.colour.setTo(0);
    acc.any.setTo(0);
    acc.boat.setTo(0);
    for (int s = 0; s < ns; ++s) {
      const double ts = ns == 1 ? t : t + ((s + 0.5) / ns - 0.5) * sh;
      draw_objects(objects(ts, true), ns == 1 ? cam : camera(ts), ts, 4, 1.0 / ns, acc);
    }
    // composite
    for (int y = 0; y < size.height; ++y) {
      cv::Vec3f *l = lin.ptr<cv::Vec3f>(y);
      const cv::Vec3f *c = acc.colour.ptr<cv::Vec3f>(y);
      const float *a = acc.any.ptr<float>(y);
      for (int x = 0; x < size.width; ++x)
        if (a[x] > 0) l[x] = l[x] * (1 - std::min(1.0f, a[x])) + c[x];
    }
    Frame fr;
    fr.bgr = develop(lin, cam, t, index);
    fr.coverage = acc.boat.clone();
    const BoatPose bp = boat_pose(t);
    fr.truth = truth_from_coverage(acc.boat, cam, bp);
    fr.ground = ground_truth(cam, bp, scene.boat.at(t).speed);
    return fr;
  }
};

Renderer::Renderer(const Scene &scene, const cv::Size &size, uint32_t seed)
    : impl_(std::make_unique<Impl>(scene, size, seed)) {}

Renderer::~Renderer() = default;

const Scene &Renderer::scene() const { return impl_->scene; }

Frame Renderer::render(int index) const { return impl_->render(index); }

Camera Renderer::camera_at(double t) const { return impl_->camera(t); }

BoatPose Renderer::boat_at(double t) const { return impl_->boat_pose(t); }

cv::Mat Renderer::boat_coverage(const Camera &cam, const BoatPose &boat, double t, int n,
                                Occlusion occlusion) const {
  const cv::Size sz = cam.size();
  Impl::Accum acc{cv::Mat::zeros(sz, CV_32FC3), cv::Mat::zeros(sz, CV_32F),
                  cv::Mat::zeros(sz, CV_32F)};
  std::vector<Object> obj{{&impl_->boat_mesh, boat, boat.rotation(), 1, {1, 1, 1}, 1.0}};
  CV_Assert(sz == impl_->size);
  impl_->occlusion = occlusion;
  impl_->draw_objects(obj, cam, t, n, 1.0, acc);
  impl_->occlusion = Occlusion::Full;
  return acc.boat;
}

}  // namespace usvpose::scene
