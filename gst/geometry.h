// The geometry the element hands to the estimator each frame: the camera,
// from two sources (the camera-* properties and the stream's usvpose-camera
// events), and the target point. Plain C++, no GStreamer: the tests check
// these rules directly.
//
// The rule: per field, the value set last wins, whichever source set it. A
// property set updates that field; an event updates the fields it carries
// and leaves the others as they were. A field set to "unknown" (NaN for a
// property or in an event, `<>` for the distortion) is unknown, whatever the
// other source said before. The stream's values are forgotten on flush-stop
// and on stop (then the properties' values apply again); a caps change keeps
// them (the camera did not change because the picture's size did).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include "camera.h"

namespace usvpose {

enum class CameraField : int {
  Pitch,
  Roll,
  Hfov,
  Altitude,
  Heading,
  Latitude,
  Longitude,
  Distortion,
};
constexpr int kCameraFields = 8;
constexpr int kScalarCameraFields = 7;  // all but the distortion

// A scalar field's name (the property's and the event field's) and range.
struct CameraFieldSpec {
  const char *name;
  double min, max;
  bool min_open, max_open;  // the bound itself is outside the range
  const char *unit;
};

inline const CameraFieldSpec &camera_field_spec(CameraField f) {
  static const CameraFieldSpec specs[kCameraFields] = {
      {"camera-pitch", -90, 90, true, true, "degrees"},
      {"camera-roll", -180, 180, false, false, "degrees"},
      {"camera-hfov", 0, 180, true, true, "degrees"},
      {"camera-altitude", 0, 100000, true, false, "m"},
      {"camera-heading", 0, 360, false, true, "degrees"},
      {"camera-latitude", -90, 90, false, false, "degrees"},
      {"camera-longitude", -180, 180, false, false, "degrees"},
      {"camera-distortion", 0, 0, false, false, ""},
  };
  return specs[int(f)];
}

// Whether `v` may be given for scalar field `f`: within its range, or NaN
// (unknown). Infinities are never allowed.
inline bool camera_value_ok(CameraField f, double v) {
  if (std::isnan(v)) return true;
  if (!std::isfinite(v)) return false;
  const CameraFieldSpec &s = camera_field_spec(f);
  if (s.min_open ? v <= s.min : v < s.min) return false;
  if (s.max_open ? v >= s.max : v > s.max) return false;
  return true;
}

// A scalar field's range as a person reads it: "(0, 180)".
inline std::string camera_range_text(CameraField f) {
  const CameraFieldSpec &r = camera_field_spec(f);
  char buf[96];
  std::snprintf(buf, sizeof buf, "%s%g, %g%s", r.min_open ? "(" : "[", r.min, r.max,
                r.max_open ? ")" : "]");
  return buf;
}

inline std::optional<double> *camera_slot(CameraInfo &c, CameraField f) {
  switch (f) {
    case CameraField::Pitch: return &c.pitch;
    case CameraField::Roll: return &c.roll;
    case CameraField::Hfov: return &c.hfov;
    case CameraField::Altitude: return &c.altitude;
    case CameraField::Heading: return &c.heading;
    case CameraField::Latitude: return &c.latitude;
    case CameraField::Longitude: return &c.longitude;
    case CameraField::Distortion: return nullptr;
  }
  return nullptr;
}

inline const std::optional<double> *camera_slot(const CameraInfo &c, CameraField f) {
  return camera_slot(const_cast<CameraInfo &>(c), f);
}

// The camera values of one source, each with when it was set (a stamp from
// one counter shared by both sources; 0: never set by this source).
struct CameraValues {
  CameraInfo info;
  std::array<uint64_t, kCameraFields> stamp{};

  // Sets scalar field `f` (NaN: unknown) at `when`.
  void set(CameraField f, double v, uint64_t when) {
    std::optional<double> *slot = camera_slot(info, f);
    if (!slot) return;
    if (std::isnan(v))
      slot->reset();
    else
      *slot = v;
    stamp[size_t(f)] = when;
  }
  void set_distortion(const std::optional<std::array<double, 5>> &d, uint64_t when) {
    info.distortion = d;
    stamp[size_t(CameraField::Distortion)] = when;
  }
  // Forgets every value (as if never set).
  void clear() { *this = CameraValues(); }
};

// The camera the estimator sees: per field, the value of the source that
// set it last (a field neither set is unknown).
inline CameraInfo effective_camera(const CameraValues &properties, const CameraValues &stream) {
  CameraInfo out;
  auto stream_wins = [&](CameraField f) {
    return stream.stamp[size_t(f)] > properties.stamp[size_t(f)];
  };
  for (int i = 0; i < kScalarCameraFields; ++i) {
    const auto f = CameraField(i);
    *camera_slot(out, f) = *camera_slot(stream_wins(f) ? stream.info : properties.info, f);
  }
  out.distortion = stream_wins(CameraField::Distortion) ? stream.info.distortion
                                                        : properties.info.distortion;
  return out;
}


// "camera-pitch=30 camera-roll=unknown ... target=(x, y)", for the debug log.
inline std::string describe_geometry(const CameraInfo &c, const std::optional<cv::Point2d> &target) {
  std::string out;
  char buf[128];
  for (int i = 0; i < kScalarCameraFields; ++i) {
    const auto f = CameraField(i);
    const std::optional<double> &v = *camera_slot(c, f);
    if (v)
      std::snprintf(buf, sizeof buf, "%g", *v);
    else
      std::snprintf(buf, sizeof buf, "unknown");
    out += std::string(i ? " " : "") + camera_field_spec(f).name + "=" + buf;
  }
  out += " camera-distortion=";
  if (c.distortion) {
    const auto &d = *c.distortion;
    std::snprintf(buf, sizeof buf, "<%g, %g, %g, %g, %g>", d[0], d[1], d[2], d[3], d[4]);
    out += buf;
  } else {
    out += "unknown";
  }
  out += " target=";
  if (target) {
    std::snprintf(buf, sizeof buf, "(%g, %g)", target->x, target->y);
    out += buf;
  } else {
    out += "none";
  }
  return out;
}

}  // namespace usvpose
