#include "poselog.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>

namespace usvpose {

namespace {

// `valid` and finite: a number with `format`'s digits; otherwise null.
void number(std::string &out, const char *key, double v, bool valid, const char *format = "%.6f") {
  out += ",\"";
  out += key;
  out += "\":";
  if (!valid || !std::isfinite(v)) {
    out += "null";
    return;
  }
  char buf[G_ASCII_DTOSTR_BUF_SIZE];
  out += g_ascii_formatd(buf, sizeof buf, format, v);  // locale-independent
}

}  // namespace

std::string pose_log_line(const GstUsvPoseMeta &m, GstClockTime pts) {
  const bool tracking = m.state == GST_USV_POSE_STATE_TRACKING;
  std::string out = "{\"frame\":" + std::to_string(m.frame) + ",\"pts\":";
  out += GST_CLOCK_TIME_IS_VALID(pts) ? std::to_string(pts) : "null";
  out += ",\"state\":\"";
  out += gst_usv_pose_state_get_name(m.state);
  out += "\"";
  number(out, "x", m.x, tracking);
  number(out, "y", m.y, tracking);
  number(out, "theta", m.theta, tracking);
  number(out, "heading", m.heading, m.has_heading);
  number(out, "confidence", m.confidence, true);
  number(out, "width", m.width, tracking);
  number(out, "height", m.height, tracking);
  // Added fields go after the first ones, in this order; none is ever
  // removed or moved. The position needs more digits (1e-8 degrees is about
  // a millimetre).
  number(out, "vx", m.vx, m.has_velocity);
  number(out, "vy", m.vy, m.has_velocity);
  number(out, "ground_x", m.ground_x, m.has_ground);
  number(out, "ground_y", m.ground_y, m.has_ground);
  number(out, "ground_theta", m.ground_theta, m.has_ground);
  number(out, "ground_heading", m.ground_heading, m.has_ground_heading);
  number(out, "ground_speed", m.ground_speed, m.has_ground_speed);
  number(out, "latitude", m.latitude, m.has_geodetic, "%.8f");
  number(out, "longitude", m.longitude, m.has_geodetic, "%.8f");
  number(out, "target_bearing", m.target_bearing, m.has_target_bearing);
  number(out, "target_range", m.target_range, m.has_target_range);
  number(out, "target_range_px", m.target_range_px, m.has_target_range_px);
  out += "}";
  return out;
}

bool PoseLog::open(const std::string &path, std::string &error) {
  close();
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd_ < 0) {
    error = std::strerror(errno);
    return false;
  }
  path_ = path;
  written_ = 0;
  failure_.clear();
  return true;
}

bool PoseLog::write(const std::string &line, std::string &error) {
  if (fd_ < 0) return true;
  if (!failure_.empty()) {
    error = "an earlier write failed (" + failure_ + "); the log ends there";
    return false;
  }
  const std::string out = line + '\n';
  size_t done = 0;
  while (done < out.size()) {
    const ssize_t n = ::write(fd_, out.data() + done, out.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      failure_ = n < 0 ? std::strerror(errno) : "no progress";
      error = failure_;
      // Part of the line went out: cut it off (a regular file can be cut;
      // a device such as /dev/full has nothing to cut).
      if (done > 0 && ::ftruncate(fd_, off_t(written_)) != 0) error += "; a torn line remains";
      return false;
    }
    done += size_t(n);
  }
  written_ += (long long)out.size();
  return true;
}

bool PoseLog::close(std::string *error) {
  if (fd_ < 0) return true;
  const bool ok = ::close(fd_) == 0;
  if (!ok && error) *error = std::strerror(errno);
  fd_ = -1;
  return ok;
}

}  // namespace usvpose
