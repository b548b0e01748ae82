// The benchmark scorer; see score.h.

#include "score.h"

#include <gio/gio.h>
#include <json-glib/json-glib.h>

#include <boost/math/distributions/fisher_f.hpp>
#include <boost/math/distributions/students_t.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <locale>
#include <map>
#include <memory>
#include <sstream>

namespace usvscore {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// The heading's coverage counts the frames where the boat moves faster than
// this (m/s): a still boat's bow direction is not in its motion.
constexpr double kMovingSpeed = 0.5;

[[noreturn]] void fail(const std::string &name, size_t line, const std::string &what) {
  throw InputError(name + ":" + std::to_string(line) + ": " + what);
}

std::string trim(const std::string &s) {
  size_t b = 0, e = s.size();
  while (b < e && (s[b] == ' ' || s[b] == '\t' || s[b] == '\r')) ++b;
  while (e > b && (s[e - 1] == ' ' || s[e - 1] == '\t' || s[e - 1] == '\r')) --e;
  return s.substr(b, e - b);
}

std::vector<std::string> split(const std::string &line) {
  std::vector<std::string> out;
  size_t start = 0;
  for (;;) {
    const size_t comma = line.find(',', start);
    out.push_back(trim(line.substr(start, comma == std::string::npos ? std::string::npos
                                                                     : comma - start)));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

// Locale-independent, whole-field, finite.
bool to_double(const std::string &s, double &v) {
  if (s.empty()) return false;
  const char *b = s.data(), *e = s.data() + s.size();
  if (*b == '+') ++b;
  const auto r = std::from_chars(b, e, v);
  return r.ec == std::errc() && r.ptr == e && std::isfinite(v);
}

bool to_int64(const std::string &s, int64_t &v) {
  if (s.empty()) return false;
  const char *b = s.data(), *e = s.data() + s.size();
  const auto r = std::from_chars(b, e, v);
  return r.ec == std::errc() && r.ptr == e;
}

std::ifstream open_or_throw(const std::string &path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError(path + ": cannot open for reading");
  return f;
}

}  // namespace

// ---------------------------------------------------------------------------
// Ground truth.

std::vector<TruthFrame> parse_truth(std::istream &in, const std::string &name) {
  std::string line;
  size_t lineno = 0;
  // Header: the first non-blank line.
  std::vector<std::string> header;
  while (std::getline(in, line)) {
    ++lineno;
    if (lineno == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);  // BOM
    if (trim(line).empty()) continue;
    header = split(line);
    break;
  }
  if (header.empty()) throw InputError(name + ": empty file: expected a CSV header");

  std::map<std::string, size_t> col;
  for (size_t i = 0; i < header.size(); ++i) {
    if (header[i].empty()) fail(name, lineno, "empty column name in the header");
    if (!col.emplace(header[i], i).second)
      fail(name, lineno, "column '" + header[i] + "' appears twice in the header");
  }
  for (const char *req : {"frame", "visible", "x", "y"})
    if (!col.count(req))
      fail(name, lineno, std::string("missing column '") + req +
                             "' (the header needs frame, visible, x, y; theta, heading, bx, "
                             "by, bw, bh are optional)");
  auto opt_col = [&](const char *c) -> std::optional<size_t> {
    auto it = col.find(c);
    return it == col.end() ? std::nullopt : std::optional<size_t>(it->second);
  };
  const size_t c_frame = col["frame"], c_vis = col["visible"], c_x = col["x"], c_y = col["y"];
  const auto c_theta = opt_col("theta"), c_heading = opt_col("heading");
  const auto c_bx = opt_col("bx"), c_by = opt_col("by"), c_bw = opt_col("bw"),
             c_bh = opt_col("bh");
  const auto c_gx = opt_col("ground_x"), c_gy = opt_col("ground_y"),
             c_gh = opt_col("ground_heading"), c_gt = opt_col("ground_theta"),
             c_speed = opt_col("speed"), c_range = opt_col("range");
  const auto c_wx = opt_col("world_x"), c_wy = opt_col("world_y");
  const auto c_yaw = opt_col("camera_yaw");

  std::vector<TruthFrame> rows;
  while (std::getline(in, line)) {
    ++lineno;
    if (trim(line).empty()) continue;
    const auto f = split(line);
    if (f.size() != header.size())
      fail(name, lineno, "expected " + std::to_string(header.size()) + " fields, found " +
                             std::to_string(f.size()));
    TruthFrame t;
    if (!to_int64(f[c_frame], t.frame) || t.frame < 0)
      fail(name, lineno, "frame: expected an integer >= 0, found '" + f[c_frame] + "'");
    if (f[c_vis] == "1")
      t.visible = true;
    else if (f[c_vis] == "0")
      t.visible = false;
    else
      fail(name, lineno, "visible: expected 0 or 1, found '" + f[c_vis] + "'");

    auto number = [&](size_t c, const char *what, bool required) -> std::optional<double> {
      double v;
      if (f[c].empty()) {
        if (required) fail(name, lineno, std::string(what) + ": empty, but the boat is visible");
        return std::nullopt;
      }
      if (!to_double(f[c], v))
        fail(name, lineno, std::string(what) + ": not a number: '" + f[c] + "'");
      return v;
    };
    if (t.visible) {
      t.x = *number(c_x, "x", true);
      t.y = *number(c_y, "y", true);
      if (c_theta) t.theta = number(*c_theta, "theta", false);
      if (c_heading) t.heading = number(*c_heading, "heading", false);
      if (c_bx && c_by && c_bw && c_bh) {
        const auto bx = number(*c_bx, "bx", false), by = number(*c_by, "by", false),
                   bw = number(*c_bw, "bw", false), bh = number(*c_bh, "bh", false);
        if (bx && by && bw && bh) t.box = Box{*bx, *by, *bw, *bh};
      }
    }
    // On the water: given whether or not the boat is in view.
    if (c_gx) t.ground_x = number(*c_gx, "ground_x", false);
    if (c_gy) t.ground_y = number(*c_gy, "ground_y", false);
    if (c_gh) t.ground_heading = number(*c_gh, "ground_heading", false);
    if (c_gt) t.ground_theta = number(*c_gt, "ground_theta", false);
    if (c_speed) t.speed = number(*c_speed, "speed", false);
    if (c_range) t.range = number(*c_range, "range", false);
    if (c_wx) t.world_x = number(*c_wx, "world_x", false);
    if (c_wy) t.world_y = number(*c_wy, "world_y", false);
    if (c_yaw) t.camera_yaw = number(*c_yaw, "camera_yaw", false);
    rows.push_back(t);
  }
  if (in.bad()) throw InputError(name + ": read error");
  if (rows.empty()) throw InputError(name + ": no frames after the header");
  std::stable_sort(rows.begin(), rows.end(),
                   [](const TruthFrame &a, const TruthFrame &b) { return a.frame < b.frame; });
  for (size_t i = 1; i < rows.size(); ++i)
    if (rows[i].frame == rows[i - 1].frame)
      throw InputError(name + ": frame " + std::to_string(rows[i].frame) + " appears twice");
  return rows;
}

void ground_angles_from_north(std::vector<TruthFrame> &truth) {
  for (TruthFrame &t : truth) {
    if (!t.camera_yaw) continue;
    const double turn = -*t.camera_yaw * M_PI / 180;  // the camera's compass heading
    if (t.ground_heading) t.ground_heading = std::remainder(*t.ground_heading + turn, 2 * M_PI);
    if (t.ground_theta) {
      double a = std::remainder(*t.ground_theta + turn, M_PI);
      if (a <= -M_PI / 2) a += M_PI;
      t.ground_theta = a;
    }
  }
}

std::vector<TruthFrame> read_truth(const std::string &path) {
  auto f = open_or_throw(path);
  return parse_truth(f, path);
}

// ---------------------------------------------------------------------------
// Pose log.

namespace {

struct GObjectDeleter {
  void operator()(gpointer p) const {
    if (p) g_object_unref(p);
  }
};

// json-glib's parser recurses once per nesting level, and a deep enough
// line ([[[[...) overflows the stack. A pose is a flat object: refuse lines
// nested deeper than this before parsing them.
constexpr int kMaxDepth = 64;

bool too_deep(const std::string &line) {
  int depth = 0;
  bool in_string = false, escaped = false;
  for (char c : line) {
    if (in_string) {
      if (escaped)
        escaped = false;
      else if (c == '\\')
        escaped = true;
      else if (c == '"')
        in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '{' || c == '[') {
      if (++depth > kMaxDepth) return true;
    } else if (c == '}' || c == ']') {
      --depth;
    }
  }
  return false;
}

bool is_number(JsonNode *n) {
  if (!n || JSON_NODE_TYPE(n) != JSON_NODE_VALUE) return false;
  const GType t = json_node_get_value_type(n);
  return t == G_TYPE_INT64 || t == G_TYPE_DOUBLE;
}

}  // namespace

std::vector<Pose> parse_log(std::istream &in, const std::string &name) {
  std::unique_ptr<JsonParser, GObjectDeleter> parser(json_parser_new());
  std::vector<Pose> poses;
  std::string line;
  size_t lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (trim(line).empty()) continue;
    if (too_deep(line))
      fail(name, lineno, "invalid JSON: nested more than " + std::to_string(kMaxDepth) +
                             " levels deep (a pose is a flat object)");
    GError *error = nullptr;
    if (!json_parser_load_from_data(parser.get(), line.data(), gssize(line.size()), &error)) {
      const std::string msg = error ? error->message : "unknown error";
      g_clear_error(&error);
      fail(name, lineno, "invalid JSON: " + msg);
    }
    JsonNode *root = json_parser_get_root(parser.get());
    if (!root || JSON_NODE_TYPE(root) != JSON_NODE_OBJECT)
      fail(name, lineno, "expected a JSON object (one pose per line)");
    JsonObject *o = json_node_get_object(root);

    auto member = [&](const char *key) -> JsonNode * {
      return json_object_has_member(o, key) ? json_object_get_member(o, key) : nullptr;
    };
    // A number, or nullopt for null / absent; anything else is an error.
    auto opt_number = [&](const char *key) -> std::optional<double> {
      JsonNode *n = member(key);
      if (!n || JSON_NODE_HOLDS_NULL(n)) return std::nullopt;
      if (!is_number(n)) fail(name, lineno, std::string("\"") + key + "\": expected a number or null");
      const double v = json_node_get_double(n);
      if (!std::isfinite(v)) fail(name, lineno, std::string("\"") + key + "\": not finite");
      return v;
    };

    Pose p;
    JsonNode *frame = member("frame");
    if (!frame) fail(name, lineno, "missing \"frame\"");
    if (!is_number(frame) || json_node_get_value_type(frame) != G_TYPE_INT64 ||
        json_node_get_int(frame) < 0)
      fail(name, lineno, "\"frame\": expected an integer >= 0");
    p.frame = json_node_get_int(frame);

    JsonNode *pts = member("pts");
    if (pts && !JSON_NODE_HOLDS_NULL(pts)) {
      if (!is_number(pts) || json_node_get_value_type(pts) != G_TYPE_INT64)
        fail(name, lineno, "\"pts\": expected an integer (ns) or null");
      p.pts = json_node_get_int(pts);
    }

    JsonNode *state = member("state");
    if (!state) fail(name, lineno, "missing \"state\"");
    if (JSON_NODE_TYPE(state) != JSON_NODE_VALUE ||
        json_node_get_value_type(state) != G_TYPE_STRING)
      fail(name, lineno, "\"state\": expected a string");
    p.state = json_node_get_string(state);
    if (p.state != "idle" && p.state != "searching" && p.state != "tracking" && p.state != "lost")
      fail(name, lineno, "\"state\": unknown state \"" + p.state +
                             "\" (expected idle, searching, tracking or lost)");
    p.tracking = p.state == "tracking";

    const auto x = opt_number("x"), y = opt_number("y");
    p.theta = opt_number("theta");
    p.heading = opt_number("heading");
    p.confidence = opt_number("confidence");
    p.ground_x = opt_number("ground_x");
    p.ground_y = opt_number("ground_y");
    p.ground_theta = opt_number("ground_theta");
    p.ground_heading = opt_number("ground_heading");
    p.ground_speed = opt_number("ground_speed");
    p.latitude = opt_number("latitude");
    p.longitude = opt_number("longitude");
    if (p.tracking) {
      if (!x || !y) fail(name, lineno, "state is \"tracking\" but \"x\" or \"y\" is null or absent");
      p.x = *x;
      p.y = *y;
    } else {
      p.theta.reset();
      p.heading.reset();
      p.confidence.reset();
      p.ground_x.reset();
      p.ground_y.reset();
      p.ground_theta.reset();
      p.ground_heading.reset();
      p.ground_speed.reset();
      p.latitude.reset();
      p.longitude.reset();
    }
    poses.push_back(p);
  }
  if (in.bad()) throw InputError(name + ": read error");
  if (poses.empty()) throw InputError(name + ": no poses (the log is empty)");
  std::stable_sort(poses.begin(), poses.end(),
                   [](const Pose &a, const Pose &b) { return a.frame < b.frame; });
  for (size_t i = 1; i < poses.size(); ++i)
    if (poses[i].frame == poses[i - 1].frame)
      throw InputError(name + ": frame " + std::to_string(poses[i].frame) + " appears twice");
  return poses;
}

std::vector<Pose> read_log(const std::string &path) {
  auto f = open_or_throw(path);
  return parse_log(f, path);
}

// ---------------------------------------------------------------------------
// Errors.

double axis_error(double theta_g, double theta_o) {
  double d = std::fmod(std::fabs(theta_g - theta_o), M_PI);  // [0, pi)
  return M_PI / 2 - std::fabs(d - M_PI / 2);
}

double heading_error(double heading_g, double heading_o) {
  double d = std::fmod(std::fabs(heading_g - heading_o), 2 * M_PI);  // [0, 2 pi)
  return M_PI - std::fabs(d - M_PI);
}

namespace {

// The benchmark's geodesy: the world origin and the WGS 84 radii of curvature there.
constexpr double kOriginLat = 45.0, kOriginLon = 14.0;  // degrees

struct Radii {
  double meridian, prime_vertical;  // M, N (m)
};

Radii radii_at_origin() {
  const double a = 6378137.0, f = 1 / 298.257223563, e2 = f * (2 - f);
  const double sl = std::sin(kOriginLat * M_PI / 180);
  const double w = std::sqrt(1 - e2 * sl * sl);
  return {a * (1 - e2) / (w * w * w), a / w};
}

}  // namespace

void world_to_geodetic(double x, double y, double *lat, double *lon) {
  static const Radii r = radii_at_origin();
  const double north = x, east = -y;
  *lat = kOriginLat + north / r.meridian * 180 / M_PI;
  *lon = kOriginLon + east / (r.prime_vertical * std::cos(kOriginLat * M_PI / 180)) * 180 / M_PI;
}

void geodetic_to_world(double lat, double lon, double *x, double *y) {
  static const Radii r = radii_at_origin();
  const double north = (lat - kOriginLat) * M_PI / 180 * r.meridian;
  const double east =
      (lon - kOriginLon) * M_PI / 180 * r.prime_vertical * std::cos(kOriginLat * M_PI / 180);
  *x = north;
  *y = -east;
}

Summary summarize(std::vector<double> v) {
  Summary s;
  s.n = v.size();
  if (v.empty()) {
    s.mean = s.median = s.sd = kNaN;
    return s;
  }
  double sum = 0;
  for (double x : v) sum += x;
  s.mean = sum / double(v.size());
  std::sort(v.begin(), v.end());
  const size_t h = v.size() / 2;
  s.median = v.size() % 2 ? v[h] : (v[h - 1] + v[h]) / 2;
  if (v.size() < 2) {
    s.sd = kNaN;
  } else {
    double ss = 0;
    for (double x : v) ss += (x - s.mean) * (x - s.mean);
    s.sd = std::sqrt(ss / double(v.size() - 1));
  }
  return s;
}

namespace {

struct MeanVar {
  double n, mean, var;
};

MeanVar mean_var(const std::vector<double> &v) {
  const Summary s = summarize(v);
  return {double(s.n), s.mean, s.sd * s.sd};
}

}  // namespace

FTest f_test(const std::vector<double> &a, const std::vector<double> &b) {
  FTest r;
  if (a.size() < 2 || b.size() < 2) return r;
  const MeanVar A = mean_var(a), B = mean_var(b);
  if (!(B.var > 0) || !std::isfinite(A.var)) return r;
  r.f = A.var / B.var;
  r.df1 = A.n - 1;
  r.df2 = B.n - 1;
  try {
    const boost::math::fisher_f dist(r.df1, r.df2);
    const double lower = boost::math::cdf(dist, r.f);
    const double upper = boost::math::cdf(boost::math::complement(dist, r.f));
    r.p = std::min(1.0, 2 * std::min(lower, upper));
    r.valid = std::isfinite(r.p);
  } catch (const std::exception &) {
    r.valid = false;
  }
  return r;
}

WelchTest welch_left(const std::vector<double> &a, const std::vector<double> &b) {
  WelchTest r;
  if (a.size() < 2 || b.size() < 2) return r;
  const MeanVar A = mean_var(a), B = mean_var(b);
  const double qa = A.var / A.n, qb = B.var / B.n, se2 = qa + qb;
  if (!(se2 > 0) || !std::isfinite(se2)) return r;
  r.t = (A.mean - B.mean) / std::sqrt(se2);
  r.df = se2 * se2 / (qa * qa / (A.n - 1) + qb * qb / (B.n - 1));
  try {
    const boost::math::students_t dist(r.df);
    r.p = boost::math::cdf(dist, r.t);
    r.valid = std::isfinite(r.p) && std::isfinite(r.df);
  } catch (const std::exception &) {
    r.valid = false;
  }
  return r;
}

double auroc(const std::vector<double> &positive, const std::vector<double> &negative) {
  if (positive.empty() || negative.empty()) return kNaN;
  // Mann-Whitney: sort the negatives, count for each positive the negatives
  // below it and half those equal to it.
  std::vector<double> neg(negative);
  std::sort(neg.begin(), neg.end());
  double wins = 0;
  for (double p : positive) {
    const auto lo = std::lower_bound(neg.begin(), neg.end(), p);
    const auto hi = std::upper_bound(lo, neg.end(), p);
    wins += double(lo - neg.begin()) + 0.5 * double(hi - lo);
  }
  return wins / (double(positive.size()) * double(neg.size()));
}

// ---------------------------------------------------------------------------
// Scoring.

Metrics score(const std::vector<TruthFrame> &truth, const std::vector<Pose> &log,
              std::optional<double> seconds) {
  Metrics m;
  std::map<int64_t, const Pose *> by_frame;
  for (const Pose &p : log) by_frame[p.frame] = &p;
  m.log_frames = log.size();
  for (const Pose &p : log) m.log_tracking += p.tracking ? 1 : 0;

  std::map<int64_t, bool> in_truth;
  for (const TruthFrame &t : truth) in_truth[t.frame] = true;
  for (const Pose &p : log) m.extra_frames += in_truth.count(p.frame) ? 0 : 1;

  m.truth_frames = truth.size();
  for (const Pose &p : log) {
    if (!p.tracking) continue;
    if (p.heading) m.reports_heading = true;
    if (p.ground_x || p.ground_y || p.ground_theta || p.ground_heading || p.ground_speed)
      m.reports_ground = true;
    if (p.latitude && p.longitude) m.reports_geo = true;
  }
  for (const TruthFrame &t : truth) {
    if (t.ground_x && t.ground_y) m.truth_has_ground = true;
    if (t.world_x && t.world_y) m.truth_has_world = true;
  }
  for (const TruthFrame &t : truth) {
    FrameScore fs;
    fs.frame = t.frame;
    fs.visible = t.visible;
    const auto it = by_frame.find(t.frame);
    const Pose *p = it == by_frame.end() ? nullptr : it->second;
    fs.in_log = p != nullptr;
    fs.tracking = p && p->tracking;
    if (!p) ++m.missing_frames;
    if (t.visible) ++m.visible_frames;
    if (fs.tracking) ++m.tracking_frames;
    if (t.visible && !fs.tracking) ++m.lost_frames;
    if (!t.visible && fs.tracking) ++m.false_frames;
    if (fs.tracking) fs.confidence = p->confidence;
    if (t.speed) fs.moving = *t.speed > kMovingSpeed;
    if (t.visible && fs.tracking) {
      fs.on_target = true;
      fs.ex = std::hypot(p->x - t.x, p->y - t.y);
      m.ex.push_back(*fs.ex);
      if (t.theta && p->theta) {
        fs.etheta = axis_error(*t.theta, *p->theta);
        m.etheta.push_back(*fs.etheta);
      }
      if (t.heading && p->heading) {
        fs.eheading = heading_error(*t.heading, *p->heading);
        m.eheading.push_back(*fs.eheading);
      }
      if (fs.moving && *fs.moving) {
        ++m.moving_frames;
        if (fs.eheading) ++m.moving_with_heading;
      }
      if (fs.eheading && *fs.eheading > M_PI / 2) ++m.heading_flips;
      if (t.ground_x && t.ground_y && p->ground_x && p->ground_y) {
        fs.eground = std::hypot(*p->ground_x - *t.ground_x, *p->ground_y - *t.ground_y);
        m.eground.push_back(*fs.eground);
        if (t.range && *t.range > 0) {
          fs.eground_pct = 100 * *fs.eground / *t.range;
          m.eground_pct.push_back(*fs.eground_pct);
        }
      }
      if (t.ground_theta && p->ground_theta) {
        fs.eground_theta = axis_error(*t.ground_theta, *p->ground_theta);
        m.eground_theta.push_back(*fs.eground_theta);
      }
      if (t.ground_heading && p->ground_heading) {
        fs.eground_heading = heading_error(*t.ground_heading, *p->ground_heading);
        m.eground_heading.push_back(*fs.eground_heading);
      }
      if (t.speed && p->ground_speed) {
        fs.espeed = std::fabs(*p->ground_speed - *t.speed);
        m.espeed.push_back(*fs.espeed);
      }
      if (t.world_x && t.world_y && p->latitude && p->longitude) {
        double x, y;  // north = x, east = -y
        geodetic_to_world(*p->latitude, *p->longitude, &x, &y);
        fs.egeo = std::hypot(x - *t.world_x, y - *t.world_y);
        m.egeo.push_back(*fs.egeo);
        if (t.range && *t.range > 0) {
          fs.egeo_pct = 100 * *fs.egeo / *t.range;
          m.egeo_pct.push_back(*fs.egeo_pct);
        }
      }
      if (t.box && !(p->x >= t.box->x && p->x <= t.box->x + t.box->w && p->y >= t.box->y &&
                     p->y <= t.box->y + t.box->h)) {
        ++m.off_target_frames;
        fs.on_target = false;
      }
    }
    m.frames.push_back(fs);
  }

  // Confidence over the tracking frames that give one.
  std::vector<double> conf_on, conf_off;
  for (const FrameScore &f : m.frames) {
    if (!f.tracking || !f.confidence) continue;
    ++m.conf_frames;
    (f.on_target ? conf_on : conf_off).push_back(*f.confidence);
    if (*f.confidence >= 0.5) {
      ++m.conf_ge_half_frames;
      if (f.on_target) ++m.conf_ge_half_on_target;
    }
  }
  m.conf_on_target_frames = conf_on.size();
  m.conf_off_target_frames = conf_off.size();
  m.conf_ge_half_on_target_frac =
      m.conf_ge_half_frames ? double(m.conf_ge_half_on_target) / double(m.conf_ge_half_frames)
                            : kNaN;
  m.conf_auroc = auroc(conf_on, conf_off);

  // Re-acquisition after each appearance (the first visible frame, and each
  // visible frame whose predecessor in the truth is not visible).
  for (size_t i = 0; i < m.frames.size(); ++i) {
    if (!m.frames[i].visible || (i > 0 && m.frames[i - 1].visible)) continue;
    std::optional<int64_t> after;
    for (size_t j = i; j < m.frames.size() && m.frames[j].visible; ++j) {
      if (m.frames[j].tracking) {
        after = int64_t(j - i);
        break;
      }
    }
    m.reacquire.push_back(after);
  }

  m.ex_s = summarize(m.ex);
  m.etheta_s = summarize(m.etheta);
  m.heading_s = summarize(m.eheading);
  m.heading_coverage = m.reports_heading && m.moving_frames
                           ? double(m.moving_with_heading) / double(m.moving_frames)
                           : kNaN;
  m.heading_flip_pct =
      m.eheading.empty() ? kNaN : 100.0 * double(m.heading_flips) / double(m.eheading.size());
  m.ground_s = summarize(m.eground);
  m.ground_pct_s = summarize(m.eground_pct);
  m.ground_theta_s = summarize(m.eground_theta);
  m.ground_heading_s = summarize(m.eground_heading);
  m.speed_s = summarize(m.espeed);
  m.geo_s = summarize(m.egeo);
  m.geo_pct_s = summarize(m.egeo_pct);
  m.seconds = seconds;
  if (seconds && *seconds > 0) {
    m.update_rate_hz = double(m.log_tracking) / *seconds;
    m.process_rate_hz = double(m.log_frames) / *seconds;
  } else {
    m.update_rate_hz = m.process_rate_hz = kNaN;
  }
  return m;
}

Comparison compare(const Metrics &a, const Metrics &b) {
  Comparison c;
  c.ex_f = f_test(a.ex, b.ex);
  c.ex_t = welch_left(a.ex, b.ex);
  c.etheta_f = f_test(a.etheta, b.etheta);
  c.etheta_t = welch_left(a.etheta, b.etheta);
  return c;
}

// ---------------------------------------------------------------------------
// Markdown.

namespace {

std::string fmt(double v, int decimals) {
  if (!std::isfinite(v)) return "—";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::string fmt_p(double p) {
  if (!std::isfinite(p)) return "—";
  char buf[64];
  if (p != 0 && p < 1e-4)
    std::snprintf(buf, sizeof buf, "%.2e", p);
  else
    std::snprintf(buf, sizeof buf, "%.4f", p);
  return buf;
}

std::string reacquire_text(const std::vector<std::optional<int64_t>> &r) {
  if (r.empty()) return "— (never visible)";
  std::string s;
  for (size_t i = 0; i < r.size(); ++i) {
    if (i) s += ", ";
    if (i == 12 && r.size() > 13) {
      s += "… (" + std::to_string(r.size()) + " in all)";
      break;
    }
    s += r[i] ? std::to_string(*r[i]) : "never";
  }
  return s;
}

}  // namespace

std::string markdown(const std::vector<Scored> &logs, const Comparison *cmp) {
  std::ostringstream o;
  o << "| metric |";
  for (const auto &l : logs) o << " " << l.label << " |";
  o << "\n|---|";
  for (size_t i = 0; i < logs.size(); ++i) o << "---:|";
  o << "\n";
  auto row = [&](const std::string &name, auto value) {
    o << "| " << name << " |";
    for (const auto &l : logs) o << " " << value(l.m) << " |";
    o << "\n";
  };
  auto count = [](size_t n) { return std::to_string(n); };
  row("truth frames (boat visible)", [&](const Metrics &m) {
    return count(m.truth_frames) + " (" + count(m.visible_frames) + ")";
  });
  row("log frames (tracking)", [&](const Metrics &m) {
    return count(m.log_frames) + " (" + count(m.log_tracking) + ")";
  });
  row("scored frames (visible and tracking)", [&](const Metrics &m) { return count(m.ex.size()); });
  row("e_x mean (px)", [](const Metrics &m) { return fmt(m.ex_s.mean, 2); });
  row("e_x median (px)", [](const Metrics &m) { return fmt(m.ex_s.median, 2); });
  row("e_x SD (px)", [](const Metrics &m) { return fmt(m.ex_s.sd, 2); });
  row("e_θ frames", [&](const Metrics &m) { return count(m.etheta.size()); });
  row("e_θ mean (rad)", [](const Metrics &m) { return fmt(m.etheta_s.mean, 3); });
  row("e_θ median (rad)", [](const Metrics &m) { return fmt(m.etheta_s.median, 3); });
  row("e_θ SD (rad)", [](const Metrics &m) { return fmt(m.etheta_s.sd, 3); });
  row("heading error frames", [&](const Metrics &m) { return count(m.eheading.size()); });
  row("heading error median (rad)", [](const Metrics &m) { return fmt(m.heading_s.median, 3); });
  row("lost frames (visible, not tracking)", [&](const Metrics &m) { return count(m.lost_frames); });
  row("false frames (tracking, not visible)", [&](const Metrics &m) { return count(m.false_frames); });
  row("off-target frames (centre outside the truth box)",
      [&](const Metrics &m) { return count(m.off_target_frames); });
  row("frames to re-acquire, per appearance",
      [](const Metrics &m) { return reacquire_text(m.reacquire); });
  row("confidence frames (tracking, with a confidence)",
      [&](const Metrics &m) { return count(m.conf_frames); });
  row("confidence ≥ 0.5 frames (on target)", [&](const Metrics &m) {
    return count(m.conf_ge_half_frames) + " (" + count(m.conf_ge_half_on_target) + ")";
  });
  row("on target at confidence ≥ 0.5 (%)",
      [](const Metrics &m) { return fmt(100 * m.conf_ge_half_on_target_frac, 1); });
  row("confidence AUROC, on vs off target (frames)", [&](const Metrics &m) {
    return fmt(m.conf_auroc, 3) + " (" + count(m.conf_on_target_frames) + " / " +
           count(m.conf_off_target_frames) + ")";
  });
  // Heading and the water: only when a log reports them (an older log's
  // table is as it was).
  bool any_new = false;
  for (const auto &l : logs) any_new = any_new || l.m.reports_heading || l.m.reports_ground;
  if (any_new) {
    auto heading_cell = [](const Metrics &m, const std::string &v) {
      return m.reports_heading ? v : std::string("not reported");
    };
    // A ground figure: not reported by the log, no truth to score it
    // against, or the value.
    auto ground_cell = [](const Metrics &m, const Summary &s, double v, int decimals) {
      if (!m.reports_ground) return std::string("not reported");
      if (!s.n) return std::string(m.truth_has_ground ? "— (no frame)" : "— (no ground truth)");
      return fmt(v, decimals);
    };
    row("heading error mean (rad)",
        [&](const Metrics &m) { return heading_cell(m, fmt(m.heading_s.mean, 3)); });
    row("heading coverage while moving > 0.5 m/s (%)", [&](const Metrics &m) {
      return heading_cell(m, std::isfinite(m.heading_coverage)
                                 ? fmt(100 * m.heading_coverage, 1) + " (" +
                                       count(m.moving_with_heading) + " / " +
                                       count(m.moving_frames) + ")"
                                 : "— (no moving frame, or no truth speed)");
    });
    row("heading flips, error > π/2 (% of frames with a heading)", [&](const Metrics &m) {
      return heading_cell(m, fmt(m.heading_flip_pct, 1) + " (" + count(m.heading_flips) + ")");
    });
    row("ground position frames",
        [&](const Metrics &m) { return m.reports_ground ? count(m.eground.size()) : "not reported"; });
    row("ground position error mean (m)",
        [&](const Metrics &m) { return ground_cell(m, m.ground_s, m.ground_s.mean, 3); });
    row("ground position error median (m)",
        [&](const Metrics &m) { return ground_cell(m, m.ground_s, m.ground_s.median, 3); });
    row("ground position error mean (% of range)",
        [&](const Metrics &m) { return ground_cell(m, m.ground_pct_s, m.ground_pct_s.mean, 2); });
    row("ground position error median (% of range)", [&](const Metrics &m) {
      return ground_cell(m, m.ground_pct_s, m.ground_pct_s.median, 2);
    });
    row("ground axis error mean (rad)", [&](const Metrics &m) {
      return ground_cell(m, m.ground_theta_s, m.ground_theta_s.mean, 3);
    });
    row("ground axis error median (rad)", [&](const Metrics &m) {
      return ground_cell(m, m.ground_theta_s, m.ground_theta_s.median, 3);
    });
    row("ground heading error mean (rad)", [&](const Metrics &m) {
      return ground_cell(m, m.ground_heading_s, m.ground_heading_s.mean, 3);
    });
    row("ground heading error median (rad)", [&](const Metrics &m) {
      return ground_cell(m, m.ground_heading_s, m.ground_heading_s.median, 3);
    });
    row("ground speed error mean (m/s)",
        [&](const Metrics &m) { return ground_cell(m, m.speed_s, m.speed_s.mean, 3); });
  }
  // Latitude and longitude: only when a log reports them.
  bool any_geo = false;
  for (const auto &l : logs) any_geo = any_geo || l.m.reports_geo;
  if (any_geo) {
    auto geo_cell = [](const Metrics &m, const Summary &s, double v, int decimals) {
      if (!m.reports_geo) return std::string("not reported");
      if (!s.n) return std::string(m.truth_has_world ? "— (no frame)" : "— (no world truth)");
      return fmt(v, decimals);
    };
    row("geodetic position frames",
        [&](const Metrics &m) { return m.reports_geo ? count(m.egeo.size()) : "not reported"; });
    row("geodetic position error mean (m)",
        [&](const Metrics &m) { return geo_cell(m, m.geo_s, m.geo_s.mean, 3); });
    row("geodetic position error median (m)",
        [&](const Metrics &m) { return geo_cell(m, m.geo_s, m.geo_s.median, 3); });
    row("geodetic position error mean (% of range)",
        [&](const Metrics &m) { return geo_cell(m, m.geo_pct_s, m.geo_pct_s.mean, 2); });
    row("geodetic position error median (% of range)",
        [&](const Metrics &m) { return geo_cell(m, m.geo_pct_s, m.geo_pct_s.median, 2); });
  }
  row("truth frames missing from the log", [&](const Metrics &m) { return count(m.missing_frames); });
  row("wall clock (s)", [](const Metrics &m) { return m.seconds ? fmt(*m.seconds, 2) : "—"; });
  row("update rate (poses/s)", [](const Metrics &m) { return fmt(m.update_rate_hz, 1); });
  row("processing rate (frames/s)", [](const Metrics &m) { return fmt(m.process_rate_hz, 1); });

  if (cmp && logs.size() == 2) {
    o << "\nH: " << logs[0].label << "'s error is lower than " << logs[1].label
      << "'s. F-test for equal variances (two-tailed), Welch t-test with "
         "Satterthwaite's degrees of freedom (one-tailed, left).\n\n";
    o << "| error | F | df (F) | p (F, two-tailed) | t | df (t) | p (t, one-tailed) |\n";
    o << "|---|---:|---:|---:|---:|---:|---:|\n";
    auto test_row = [&](const char *name, const FTest &f, const WelchTest &t) {
      o << "| " << name << " | ";
      if (f.valid)
        o << fmt(f.f, 3) << " | " << fmt(f.df1, 0) << ", " << fmt(f.df2, 0) << " | " << fmt_p(f.p);
      else
        o << "— | — | —";
      o << " | ";
      if (t.valid)
        o << fmt(t.t, 3) << " | " << fmt(t.df, 1) << " | " << fmt_p(t.p);
      else
        o << "— | — | —";
      o << " |\n";
    };
    test_row("e_x", cmp->ex_f, cmp->ex_t);
    test_row("e_θ", cmp->etheta_f, cmp->etheta_t);
  }
  return o.str();
}

// ---------------------------------------------------------------------------
// JSON.

namespace {

void add_double(JsonBuilder *b, const char *key, double v) {
  json_builder_set_member_name(b, key);
  if (std::isfinite(v))
    json_builder_add_double_value(b, v);
  else
    json_builder_add_null_value(b);
}

void add_int(JsonBuilder *b, const char *key, size_t v) {
  json_builder_set_member_name(b, key);
  json_builder_add_int_value(b, gint64(v));
}

void add_bool(JsonBuilder *b, const char *key, bool v) {
  json_builder_set_member_name(b, key);
  json_builder_add_boolean_value(b, v);
}

void add_string(JsonBuilder *b, const char *key, const std::string &v) {
  json_builder_set_member_name(b, key);
  json_builder_add_string_value(b, v.c_str());
}

void add_metrics(JsonBuilder *b, const Scored &s) {
  const Metrics &m = s.m;
  add_string(b, "label", s.label);
  add_string(b, "poses", s.poses);
  add_int(b, "frames", m.truth_frames);
  add_int(b, "visible_frames", m.visible_frames);
  add_int(b, "tracking_frames", m.tracking_frames);
  add_int(b, "log_frames", m.log_frames);
  add_int(b, "log_tracking_frames", m.log_tracking);
  add_int(b, "scored_frames", m.ex.size());
  add_double(b, "ex_mean", m.ex_s.mean);
  add_double(b, "ex_median", m.ex_s.median);
  add_double(b, "ex_sd", m.ex_s.sd);
  add_int(b, "etheta_frames", m.etheta.size());
  add_double(b, "etheta_mean", m.etheta_s.mean);
  add_double(b, "etheta_median", m.etheta_s.median);
  add_double(b, "etheta_sd", m.etheta_s.sd);
  add_int(b, "heading_frames", m.eheading.size());
  add_double(b, "heading_mean", m.heading_s.mean);
  add_double(b, "heading_median", m.heading_s.median);
  add_double(b, "heading_sd", m.heading_s.sd);
  // The heading's coverage and flips, and the water: null when not
  // reported by the log (or, for the water, not in the truth).
  add_bool(b, "reports_heading", m.reports_heading);
  add_int(b, "moving_frames", m.moving_frames);
  add_int(b, "moving_heading_frames", m.moving_with_heading);
  add_double(b, "heading_coverage", m.heading_coverage);
  add_int(b, "heading_flip_frames", m.heading_flips);
  add_double(b, "heading_flip_pct", m.heading_flip_pct);
  add_bool(b, "reports_ground", m.reports_ground);
  add_bool(b, "truth_has_ground", m.truth_has_ground);
  add_int(b, "ground_frames", m.eground.size());
  add_double(b, "ground_mean", m.ground_s.mean);
  add_double(b, "ground_median", m.ground_s.median);
  add_double(b, "ground_sd", m.ground_s.sd);
  add_double(b, "ground_pct_mean", m.ground_pct_s.mean);
  add_double(b, "ground_pct_median", m.ground_pct_s.median);
  add_int(b, "ground_theta_frames", m.eground_theta.size());
  add_double(b, "ground_theta_mean", m.ground_theta_s.mean);
  add_double(b, "ground_theta_median", m.ground_theta_s.median);
  add_int(b, "ground_heading_frames", m.eground_heading.size());
  add_double(b, "ground_heading_mean", m.ground_heading_s.mean);
  add_double(b, "ground_heading_median", m.ground_heading_s.median);
  add_int(b, "speed_frames", m.espeed.size());
  add_double(b, "speed_mean", m.speed_s.mean);
  add_double(b, "speed_median", m.speed_s.median);
  add_bool(b, "reports_geo", m.reports_geo);
  add_bool(b, "truth_has_world", m.truth_has_world);
  add_int(b, "geo_frames", m.egeo.size());
  add_double(b, "geo_mean", m.geo_s.mean);
  add_double(b, "geo_median", m.geo_s.median);
  add_double(b, "geo_pct_mean", m.geo_pct_s.mean);
  add_double(b, "geo_pct_median", m.geo_pct_s.median);
  add_int(b, "lost_frames", m.lost_frames);
  add_int(b, "false_frames", m.false_frames);
  add_int(b, "off_target_frames", m.off_target_frames);
  add_int(b, "missing_frames", m.missing_frames);
  add_int(b, "extra_frames", m.extra_frames);
  json_builder_set_member_name(b, "reacquire_frames");
  json_builder_begin_array(b);
  for (const auto &r : m.reacquire) {
    if (r)
      json_builder_add_int_value(b, *r);
    else
      json_builder_add_null_value(b);
  }
  json_builder_end_array(b);
  add_int(b, "conf_frames", m.conf_frames);
  add_int(b, "conf_ge_half_frames", m.conf_ge_half_frames);
  add_int(b, "conf_ge_half_on_target_frames", m.conf_ge_half_on_target);
  add_double(b, "conf_ge_half_on_target_frac", m.conf_ge_half_on_target_frac);
  add_int(b, "conf_on_target_frames", m.conf_on_target_frames);
  add_int(b, "conf_off_target_frames", m.conf_off_target_frames);
  add_double(b, "conf_auroc", m.conf_auroc);
  add_double(b, "seconds", m.seconds ? *m.seconds : kNaN);
  add_double(b, "update_rate_hz", m.update_rate_hz);
  add_double(b, "process_rate_hz", m.process_rate_hz);
}

void add_tests(JsonBuilder *b, const char *key, const FTest &f, const WelchTest &t) {
  json_builder_set_member_name(b, key);
  json_builder_begin_object(b);
  add_double(b, "f", f.valid ? f.f : kNaN);
  add_double(b, "f_df1", f.valid ? f.df1 : kNaN);
  add_double(b, "f_df2", f.valid ? f.df2 : kNaN);
  add_double(b, "f_p", f.valid ? f.p : kNaN);
  add_double(b, "t", t.valid ? t.t : kNaN);
  add_double(b, "t_df", t.valid ? t.df : kNaN);
  add_double(b, "t_p", t.valid ? t.p : kNaN);
  json_builder_end_object(b);
}

}  // namespace

std::string to_json(const std::string &truth, const Scored &a, const Scored *b,
                    const Comparison *cmp) {
  std::unique_ptr<JsonBuilder, GObjectDeleter> builder(json_builder_new());
  JsonBuilder *jb = builder.get();
  json_builder_begin_object(jb);
  add_string(jb, "truth", truth);
  add_metrics(jb, a);
  if (b && cmp) {
    json_builder_set_member_name(jb, "compare");
    json_builder_begin_object(jb);
    json_builder_set_member_name(jb, "b");
    json_builder_begin_object(jb);
    add_metrics(jb, *b);
    json_builder_end_object(jb);
    json_builder_set_member_name(jb, "hypothesis");
    json_builder_add_string_value(jb, "a lower than b");
    add_tests(jb, "ex", cmp->ex_f, cmp->ex_t);
    add_tests(jb, "etheta", cmp->etheta_f, cmp->etheta_t);
    json_builder_end_object(jb);
  }
  json_builder_end_object(jb);

  std::unique_ptr<JsonGenerator, GObjectDeleter> gen(json_generator_new());
  JsonNode *root = json_builder_get_root(jb);
  json_generator_set_root(gen.get(), root);
  gchar *text = json_generator_to_data(gen.get(), nullptr);
  std::string s = text;
  g_free(text);
  json_node_unref(root);
  return s;
}

// ---------------------------------------------------------------------------
// Per-frame CSV.

namespace {

// A CSV field: quoted when it holds a comma, a quote or a line break.
std::string csv_field(const std::string &s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string o = "\"";
  for (char c : s) {
    if (c == '"') o += '"';
    o += c;
  }
  return o + "\"";
}

std::string csv_number(const std::optional<double> &v) {
  if (!v || !std::isfinite(*v)) return "";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6f", *v);
  return buf;
}

}  // namespace

std::string frames_csv(const std::vector<Scored> &logs) {
  std::ostringstream o;
  o.imbue(std::locale::classic());
  o << "label,frame,visible,in_log,tracking,ex,etheta,eheading,on_target,confidence,moving,"
       "eground,eground_pct,eground_theta,eground_heading,espeed,egeo,egeo_pct\n";
  for (const Scored &l : logs) {
    const std::string label = csv_field(l.label);
    for (const FrameScore &f : l.m.frames)
      o << label << "," << f.frame << "," << int(f.visible) << "," << int(f.in_log) << ","
        << int(f.tracking) << "," << csv_number(f.ex) << "," << csv_number(f.etheta) << ","
        << csv_number(f.eheading) << "," << int(f.on_target) << "," << csv_number(f.confidence)
        << "," << (f.moving ? (*f.moving ? "1" : "0") : "") << "," << csv_number(f.eground)
        << "," << csv_number(f.eground_pct) << "," << csv_number(f.eground_theta) << ","
        << csv_number(f.eground_heading) << "," << csv_number(f.espeed) << ","
        << csv_number(f.egeo) << "," << csv_number(f.egeo_pct) << "\n";
  }
  return o.str();
}

// ---------------------------------------------------------------------------
// Plot.

namespace {

// A gnuplot single-quoted string: '' stands for '.
std::string gp_quote(const std::string &s) {
  std::string o = "'";
  for (char c : s) {
    if (c == '\'') o += '\'';
    if (c == '\n' || c == '\r') c = ' ';
    o += c;
  }
  return o + "'";
}

const char *const kColours[] = {"#c0392b", "#2471a3", "#229954", "#8e44ad"};

}  // namespace

void plot(const std::string &png, const std::string &title, const std::vector<Scored> &logs) {
  if (logs.empty()) throw std::runtime_error("plot: nothing to plot");
  const char *env = std::getenv("USVPOSE_GNUPLOT");
  const std::string program = env && *env ? env : "gnuplot";
  gchar *path = g_find_program_in_path(program.c_str());
  if (!path)
    throw std::runtime_error("cannot plot: '" + program +
                             "' not found on PATH (Debian: apt-get install gnuplot-nox)");
  const std::string gnuplot = path;
  g_free(path);

  int64_t first = logs[0].m.frames.empty() ? 0 : logs[0].m.frames.front().frame;
  int64_t last = logs[0].m.frames.empty() ? 1 : logs[0].m.frames.back().frame;
  if (last <= first) last = first + 1;
  double ex_max = 10;
  for (const auto &l : logs)
    for (double e : l.m.ex) ex_max = std::max(ex_max, e);
  const double ex_top = std::pow(10.0, std::ceil(std::log10(ex_max * 1.05)));
  const double ex_floor = 0.01;

  std::ostringstream s;
  s.imbue(std::locale::classic());
  s << "set terminal pngcairo noenhanced size 1100,820 font 'DejaVu Sans,10'\n";
  s << "set output " << gp_quote(png) << "\n";
  s << "set datafile missing 'NaN'\n";
  // Data: e_x and e_theta per scored frame (a blank line breaks the line
  // over frames without a score); the state strip as points.
  for (size_t i = 0; i < logs.size(); ++i) {
    const Metrics &m = logs[i].m;
    for (int kind = 0; kind < 2; ++kind) {
      s << "$" << (kind == 0 ? "ex" : "et") << i << " << EOD\n";
      int64_t prev = -2;
      for (const auto &f : m.frames) {
        const auto &v = kind == 0 ? f.ex : f.etheta;
        if (!v) continue;
        if (f.frame != prev + 1 && prev != -2) s << "\n";
        s << f.frame << " " << (kind == 0 ? std::max(*v, ex_floor) : *v) << "\n";
        prev = f.frame;
      }
      s << "EOD\n";
    }
    s << "$tr" << i << " << EOD\n";
    for (const auto &f : m.frames)
      if (f.tracking) s << f.frame << "\n";
    s << "EOD\n";
  }
  s << "$vis << EOD\n";
  for (const auto &f : logs[0].m.frames)
    if (f.visible) s << f.frame << "\n";
  s << "EOD\n";

  auto has = [](const Metrics &m, int kind) {
    return kind == 0 ? !m.ex.empty() : !m.etheta.empty();
  };
  s << "set multiplot title " << gp_quote(title) << "\n";
  s << "set lmargin at screen 0.14\nset rmargin at screen 0.97\n";
  s << "set xrange [" << first << ":" << last << "]\n";
  s << "set grid\nset key outside top right horizontal\n";
  s << "set format x ''\n";

  // Panel 1: e_x, log scale.
  s << "set tmargin at screen 0.92\nset bmargin at screen 0.55\n";
  s << "set logscale y\nset yrange [" << ex_floor << ":" << ex_top << "]\n";
  s << "set ylabel 'position error e_x (px)'\n";
  s << "plot ";
  for (size_t i = 0; i < logs.size(); ++i) {
    if (i) s << ", ";
    const std::string col = kColours[i % 4];
    if (has(logs[i].m, 0))
      s << "$ex" << i << " using 1:2 with linespoints lw 1 pt 7 ps 0.35 lc rgb '" << col
        << "' title " << gp_quote(logs[i].label);
    else
      s << "NaN lc rgb '" << col << "' title " << gp_quote(logs[i].label + " (no frame scored)");
  }
  s << "\nunset logscale y\n";

  // Panel 2: e_theta.
  s << "set tmargin at screen 0.52\nset bmargin at screen 0.25\nset key off\n";
  s << "set yrange [0:1.6]\nset ylabel 'axis error e_θ (rad)'\n";
  s << "plot ";
  for (size_t i = 0; i < logs.size(); ++i) {
    if (i) s << ", ";
    const std::string col = kColours[i % 4];
    if (has(logs[i].m, 1))
      s << "$et" << i << " using 1:2 with linespoints lw 1 pt 7 ps 0.35 lc rgb '" << col
        << "' notitle";
    else
      s << "NaN lc rgb '" << col << "' notitle";
  }
  s << "\n";

  // Panel 3: the boat's visibility and each log's tracking, per frame.
  const size_t rows = logs.size() + 1;
  s << "set tmargin at screen 0.22\nset bmargin at screen 0.07\nset format x '%g'\n";
  s << "set xlabel 'frame'\nset ylabel ''\nset grid noytics\n";
  s << "set label 1 'frames where the boat is visible / where each log tracks' at graph 0, "
       "graph 1.08 left font ',9'\n";
  s << "set yrange [0.5:" << rows + 0.5 << "]\nset ytics (";
  s << "'boat visible' " << rows;
  for (size_t i = 0; i < logs.size(); ++i)
    s << ", " << gp_quote(logs[i].label) << " " << rows - 1 - i;
  s << ")\n";
  s << "plot $vis using 1:(" << rows << ") with points pt 5 ps 0.45 lc rgb '#555555' notitle";
  for (size_t i = 0; i < logs.size(); ++i)
    s << ", $tr" << i << " using 1:(" << rows - 1 - i << ") with points pt 5 ps 0.45 lc rgb '"
      << kColours[i % 4] << "' notitle";
  s << "\nunset multiplot\nset output\n";
  const std::string script = s.str();

  GError *error = nullptr;
  std::unique_ptr<GSubprocess, GObjectDeleter> proc(g_subprocess_new(
      GSubprocessFlags(G_SUBPROCESS_FLAGS_STDIN_PIPE | G_SUBPROCESS_FLAGS_STDOUT_SILENCE |
                       G_SUBPROCESS_FLAGS_STDERR_PIPE),
      &error, gnuplot.c_str(), nullptr));
  if (!proc) {
    const std::string msg = error ? error->message : "unknown error";
    g_clear_error(&error);
    throw std::runtime_error("cannot start gnuplot: " + msg);
  }
  gchar *err_text = nullptr;
  if (!g_subprocess_communicate_utf8(proc.get(), script.c_str(), nullptr, nullptr, &err_text,
                                     &error)) {
    const std::string msg = error ? error->message : "unknown error";
    g_clear_error(&error);
    g_free(err_text);
    throw std::runtime_error("gnuplot: " + msg);
  }
  const std::string err_out = err_text ? err_text : "";
  g_free(err_text);
  if (!g_subprocess_get_if_exited(proc.get()) || g_subprocess_get_exit_status(proc.get()) != 0)
    throw std::runtime_error("gnuplot failed writing " + png + ":\n" + err_out);
  std::ifstream check(png, std::ios::binary | std::ios::ate);
  if (!check || check.tellg() <= 0) throw std::runtime_error("gnuplot wrote no " + png + "\n" + err_out);
}

// ---------------------------------------------------------------------------
// Command line.

namespace {

const char *const kSummary =
    "Scores a usvpose pose log (JSON Lines) against the ground truth (CSV:\n"
    "frame,visible,x,y[,theta,heading,bx,by,bw,bh,...]) with the metrics of\n"
    "Dufek & Murphy, section 5.1, and compares two logs (F-test, Welch t-test).\n"
    "\n"
    "Prints a Markdown table, or with --json one JSON object. e_x and e_theta\n"
    "are taken over the frames where the boat is visible and the log tracks (a\n"
    "null theta leaves e_theta out for that frame); the confidence figures over\n"
    "the tracking frames that give a confidence (on target: boat visible and\n"
    "the log's centre inside the truth's box). When a log reports them, also the\n"
    "heading's coverage while the boat moves (> 0.5 m/s) and its flips (error\n"
    "> pi/2), and, against a truth with ground_x, ground_y, ground_heading,\n"
    "ground_theta, speed, range (usvpose-scene's), the errors of ground_x/y\n"
    "(m and % of the range), ground_theta, ground_heading and ground_speed,\n"
    "and against a truth with world_x, world_y the error of the latitude and\n"
    "longitude (m and % of the range; the scenes' world is at 45 N 14 E, +x\n"
    "north, +y west).\n"
    "Exit status: 0 done, 2 bad usage or input, 1 an output could not be written.";

struct Args {
  gchar *truth = nullptr, *poses = nullptr, *label = nullptr;
  gchar *cmp = nullptr, *cmp_label = nullptr;
  gdouble seconds = kNaN, cmp_seconds = kNaN;  // NaN: not given
  gboolean json = FALSE;
  gchar *json_out = nullptr, *md_out = nullptr, *plot = nullptr, *title = nullptr;
  gchar *frames_out = nullptr;
  gboolean from_north = FALSE;
  ~Args() {
    for (gchar *p : {truth, poses, label, cmp, cmp_label, json_out, md_out, plot, title,
                     frames_out})
      g_free(p);
  }
};

bool write_file(const std::string &path, const std::string &text) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f << text;
  f.close();
  return bool(f);
}

}  // namespace

int run(int argc, char **argv, std::ostream &out, std::ostream &err) {
  Args a;
  const GOptionEntry entries[] = {
      {"truth", 't', 0, G_OPTION_ARG_FILENAME, &a.truth, "Ground truth CSV (required)", "GT.csv"},
      {"poses", 'p', 0, G_OPTION_ARG_FILENAME, &a.poses, "Pose log, JSON Lines (required)",
       "LOG.jsonl"},
      {"label", 0, 0, G_OPTION_ARG_STRING, &a.label, "Name of the log in the output (default A)",
       "NAME"},
      {"seconds", 0, 0, G_OPTION_ARG_DOUBLE, &a.seconds,
       "Wall-clock seconds of the run that wrote the log (gives the update rate)", "S"},
      {"compare", 'c', 0, G_OPTION_ARG_FILENAME, &a.cmp,
       "A second pose log to compare with (H: the first log's error is lower)", "LOG_B.jsonl"},
      {"compare-label", 0, 0, G_OPTION_ARG_STRING, &a.cmp_label,
       "Name of the second log (default B)", "NAME"},
      {"compare-seconds", 0, 0, G_OPTION_ARG_DOUBLE, &a.cmp_seconds,
       "Wall-clock seconds of the second log's run", "S"},
      {"json", 'j', 0, G_OPTION_ARG_NONE, &a.json, "Print one JSON object instead of the table",
       nullptr},
      {"json-out", 0, 0, G_OPTION_ARG_FILENAME, &a.json_out, "Also write the JSON object here",
       "FILE"},
      {"markdown-out", 0, 0, G_OPTION_ARG_FILENAME, &a.md_out, "Also write the table here",
       "FILE"},
      {"frames-out", 0, 0, G_OPTION_ARG_FILENAME, &a.frames_out,
       "Write each log's per-frame scores here (CSV: label, frame, visible, in_log, tracking, "
       "ex, etheta, eheading, on_target, confidence, moving, eground, eground_pct, "
       "eground_theta, eground_heading, espeed, egeo, egeo_pct)",
       "FILE.csv"},
      {"plot", 0, 0, G_OPTION_ARG_FILENAME, &a.plot, "Plot the error over time (PNG, gnuplot)",
       "FILE.png"},
      {"title", 0, 0, G_OPTION_ARG_STRING, &a.title, "Title of the plot", "TEXT"},
      {"from-north", 0, 0, G_OPTION_ARG_NONE, &a.from_north,
       "The log's angles on the water are from north (the element had camera-heading): score "
       "them against the truth's turned by the camera's compass heading, -camera_yaw",
       nullptr},
      {nullptr, 0, 0, G_OPTION_ARG_NONE, nullptr, nullptr, nullptr}};

  GOptionContext *ctx = g_option_context_new("--truth GT.csv --poses LOG.jsonl");
  g_option_context_set_summary(ctx, kSummary);
  g_option_context_add_main_entries(ctx, entries, nullptr);
  // GOption edits argv; give it a copy.
  std::vector<std::string> store(argv, argv + argc);
  std::vector<char *> copy;
  for (auto &s : store) copy.push_back(s.data());
  copy.push_back(nullptr);
  int n = argc;
  char **v = copy.data();
  GError *error = nullptr;
  const bool ok = g_option_context_parse(ctx, &n, &v, &error);
  g_option_context_free(ctx);
  auto usage_error = [&](const std::string &msg) {
    err << "usvpose-score: " << msg << "\n(usvpose-score --help shows the options)\n";
    return 2;
  };
  if (!ok) {
    const std::string msg = error ? error->message : "bad arguments";
    g_clear_error(&error);
    return usage_error(msg);
  }
  if (n > 1) return usage_error(std::string("unexpected argument '") + v[1] + "'");
  if (!a.truth) return usage_error("--truth GT.csv is required");
  if (!a.poses) return usage_error("--poses LOG.jsonl is required");
  auto seconds = [&](double s, const char *opt) -> std::optional<double> {
    if (std::isnan(s)) return std::nullopt;
    if (!(s > 0) || !std::isfinite(s)) throw InputError(std::string(opt) + ": must be > 0");
    return s;
  };
  if (!a.cmp && (a.cmp_label || !std::isnan(a.cmp_seconds)))
    return usage_error("--compare-label and --compare-seconds need --compare");

  Scored A, B;
  Comparison cmp;
  try {
    auto truth = read_truth(a.truth);
    if (a.from_north) ground_angles_from_north(truth);
    A.label = a.label ? a.label : "A";
    A.poses = a.poses;
    A.m = score(truth, read_log(a.poses), seconds(a.seconds, "--seconds"));
    if (a.cmp) {
      B.label = a.cmp_label ? a.cmp_label : "B";
      B.poses = a.cmp;
      B.m = score(truth, read_log(a.cmp), seconds(a.cmp_seconds, "--compare-seconds"));
      cmp = compare(A.m, B.m);
    }
  } catch (const InputError &e) {
    err << "usvpose-score: error: " << e.what() << "\n";
    return 2;
  }

  std::vector<Scored> logs{A};
  if (a.cmp) logs.push_back(B);
  const std::string md = markdown(logs, a.cmp ? &cmp : nullptr);
  const std::string js =
      to_json(a.truth, A, a.cmp ? &B : nullptr, a.cmp ? &cmp : nullptr) + "\n";
  out << (a.json ? js : md);
  out.flush();

  int status = 0;
  if (a.json_out && !write_file(a.json_out, js)) {
    err << "usvpose-score: cannot write " << a.json_out << "\n";
    status = 1;
  }
  if (a.md_out && !write_file(a.md_out, md)) {
    err << "usvpose-score: cannot write " << a.md_out << "\n";
    status = 1;
  }
  if (a.frames_out && !write_file(a.frames_out, frames_csv(logs))) {
    err << "usvpose-score: cannot write " << a.frames_out << "\n";
    status = 1;
  }
  if (a.plot) {
    try {
      plot(a.plot, a.title ? a.title : std::string(a.poses), logs);
    } catch (const std::exception &e) {
      err << "usvpose-score: " << e.what() << "\n";
      status = 1;
    }
  }
  return status;
}

}  // namespace usvscore
