// Times the paper's two algorithms inside PoseEstimator::process() on raw
// I420 frames, one thread, against a plain reimplementation of the paper's
// pipeline on BGR frames (the frames converted beforehand, untimed). Not a
// test: timings are the machine's. Decode a clip once, e.g.
//
//   gst-launch-1.0 filesrc location=clip.mp4 ! decodebin ! videoconvert !
//     video/x-raw,format=I420 ! filesink location=clip.i420
//   taskset -c 0 build/tests/core/usvpose-speed clip.i420 1920 1080
//     [--frames N] [--repeat R] [--roi x,y,w,h] [--stages]
//
// Prints ms per frame (the best of R passes over the first N frames; the
// thread's CPU time, and the wall clock's, which also counts whatever else
// the core runs) for thresholding, histogramming (given the roi before the
// first frame, when one is given) and the reference, and a checksum of
// every pose reported, so two builds can be shown to report the same poses. --stages also times the
// steps of the colour front end one by one. Preloaded with a malloc counter
// that exports `long usvpose_big_allocations(void)` (allocations of 64 KiB
// or more so far), it also prints how many a frame makes once running.
#include <chrono>
#include <dlfcn.h>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "color.h"
#include "estimator.h"
#include "frame.h"
#include "pose.h"
#include "settings.h"

using namespace usvpose;

namespace {

using Clock = std::chrono::steady_clock;

FrameView i420_view(std::vector<uint8_t> &buf, int w, int h) {
  FrameView v;
  v.format = PixelFormat::I420;
  v.width = w;
  v.height = h;
  const int cw = (w + 1) / 2, ch = (h + 1) / 2;
  uint8_t *p = buf.data();
  v.planes[0] = cv::Mat(h, w, CV_8UC1, p);
  v.planes[1] = cv::Mat(ch, cw, CV_8UC1, p + size_t(w) * h);
  v.planes[2] = cv::Mat(ch, cw, CV_8UC1, p + size_t(w) * h + size_t(cw) * ch);
  return v;
}

// FNV-1a over the bytes of every field of every pose.
struct Checksum {
  uint64_t h = 1469598103934665603ull;
  void add(const void *p, size_t n) {
    const auto *b = static_cast<const uint8_t *>(p);
    for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  }
  void add(const Pose &p) {
    const int state = int(p.state);
    add(&state, sizeof state);
    for (double d : {p.x, p.y, p.theta, p.width, p.height, p.confidence}) add(&d, sizeof d);
  }
};

// The paper's pipeline as one would write it from the paper, on a BGR frame.
struct Reference {
  cv::Mat blurred, hsv, planes[3], low, high, mask;
  const cv::Mat erode_k = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2, 2));
  const cv::Mat dilate_k = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(16, 16));

  cv::RotatedRect run(const cv::Mat &bgr) {
    cv::GaussianBlur(bgr, blurred, cv::Size(21, 21), 0);
    cv::cvtColor(blurred, hsv, cv::COLOR_BGR2HSV);
    cv::split(hsv, planes);
    cv::equalizeHist(planes[2], planes[2]);
    cv::merge(planes, 3, hsv);
    cv::inRange(hsv, cv::Scalar(160, 58, 81), cv::Scalar(179, 255, 255), high);
    cv::inRange(hsv, cv::Scalar(0, 58, 81), cv::Scalar(10, 255, 255), low);
    cv::bitwise_or(low, high, mask);
    cv::erode(mask, mask, erode_k, cv::Point(-1, -1), 2);
    cv::dilate(mask, mask, dilate_k, cv::Point(-1, -1), 2);
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    int best = -1;
    double best_area = 0.0;
    for (size_t i = 0; i < contours.size(); ++i) {
      const double a = cv::contourArea(contours[i]);
      if (a > best_area) best_area = a, best = int(i);
    }
    if (best < 0 || contours[best].size() < 5) return {};
    const cv::Moments m = cv::moments(contours[best]);
    cv::RotatedRect e = cv::fitEllipse(contours[best]);
    e.center = cv::Point2f(float(m.m10 / m.m00), float(m.m01 / m.m00));
    return e;
  }
};

// The thread's CPU time, ms: unlike the wall clock, it leaves out the time
// other processes on the same core take.
double cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) * 1e3 + double(t.tv_nsec) * 1e-6;
}

// ms per frame, the best of `repeat` passes over every frame: CPU time
// (and, in `wall`, the wall clock's).
double best_of(int repeat, size_t frames, const std::function<void()> &start,
               const std::function<void(size_t)> &frame, double *wall = nullptr) {
  double best = 1e300, best_wall = 1e300;
  for (int r = 0; r < repeat; ++r) {
    start();
    double total = 0.0, total_wall = 0.0;
    for (size_t i = 0; i < frames; ++i) {
      const auto t0 = Clock::now();
      const double c0 = cpu_ms();
      frame(i);
      total += cpu_ms() - c0;
      total_wall += std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    }
    best = std::min(best, total / double(frames));
    best_wall = std::min(best_wall, total_wall / double(frames));
  }
  if (wall) *wall = best_wall;
  return best;
}

}  // namespace

int main(int argc, char **argv) {
  if (argc < 4) {
    std::fprintf(stderr,
                 "usage: %s FILE.i420 WIDTH HEIGHT [--frames N] [--repeat R] [--roi x,y,w,h] "
                 "[--stages]\n",
                 argv[0]);
    return 2;
  }
  const char *path = argv[1];
  const int w = std::atoi(argv[2]), h = std::atoi(argv[3]);
  size_t want = 60;
  int repeat = 3;
  bool stages = false;
  cv::Rect roi;
  for (int i = 4; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--frames") && i + 1 < argc) want = size_t(std::atol(argv[++i]));
    else if (!std::strcmp(argv[i], "--repeat") && i + 1 < argc) repeat = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--stages")) stages = true;
    else if (!std::strcmp(argv[i], "--roi") && i + 1 < argc &&
             std::sscanf(argv[++i], "%d,%d,%d,%d", &roi.x, &roi.y, &roi.width, &roi.height) == 4) {
    } else {
      std::fprintf(stderr, "bad argument: %s\n", argv[i]);
      return 2;
    }
  }
  cv::setNumThreads(1);

  const size_t frame_bytes = size_t(w) * h + 2 * size_t((w + 1) / 2) * ((h + 1) / 2);
  std::ifstream in(path, std::ios::binary);
  std::vector<std::vector<uint8_t>> raw;
  while (raw.size() < want) {
    std::vector<uint8_t> f(frame_bytes);
    if (!in.read(reinterpret_cast<char *>(f.data()), std::streamsize(frame_bytes))) break;
    raw.push_back(std::move(f));
  }
  if (raw.empty()) {
    std::fprintf(stderr, "%s: no whole %dx%d I420 frame\n", path, w, h);
    return 1;
  }
  std::vector<FrameView> views;
  for (auto &f : raw) views.push_back(i420_view(f, w, h));
  const size_t n = views.size();
  std::printf("%zu frames %dx%d, best of %d, one thread\n", n, w, h, repeat);

  for (Algorithm alg : {Algorithm::Thresholding, Algorithm::Histogramming}) {
    if (alg == Algorithm::Histogramming && roi.empty()) continue;
    Settings s;
    s.algorithm = alg;
    PoseEstimator est;
    Checksum sum;
    using Counter = long (*)();
    const auto counter = reinterpret_cast<Counter>(dlsym(RTLD_DEFAULT, "usvpose_big_allocations"));
    long before = 0;
    double wall = 0.0;
    const double ms = best_of(
        repeat, n,
        [&] {
          est = PoseEstimator();
          sum = Checksum();
          if (alg == Algorithm::Histogramming) est.select(roi);
        },
        [&](size_t i) {
          if (i == 2 && counter) before = counter();
          sum.add(est.process(views[i], s));
        },
        &wall);
    std::printf("%-14s %7.2f ms/frame CPU (%.2f wall)  poses %016llx",
                alg == Algorithm::Thresholding ? "thresholding" : "histogramming", ms, wall,
                static_cast<unsigned long long>(sum.h));
    if (counter && n > 2)
      std::printf("  %.1f allocations >= 64 KiB a frame", double(counter() - before) / double(n - 2));
    std::printf("\n");
  }

  std::vector<cv::Mat> bgr(n);
  for (size_t i = 0; i < n; ++i) {
    cv::Mat scratch;
    bgr[i] = to_bgr(views[i], scratch).clone();
  }
  Reference ref;
  double ref_wall = 0.0;
  const double ref_ms = best_of(
      repeat, n, [] {}, [&](size_t i) { ref.run(bgr[i]); }, &ref_wall);
  std::printf("%-14s %7.2f ms/frame CPU (%.2f wall)  (BGR input)\n", "reference", ref_ms, ref_wall);

  if (stages) {
    // The steps process() takes, one by one (each on every frame).
    const Settings s;
    BgrScratch scratch;
    cv::Mat blurred, hsv, mask;
    std::vector<cv::Mat> hsvs(n);
    for (size_t i = 0; i < n; ++i) to_hsv(bgr[i], s, blurred, hsvs[i]);
    ValueRange value;
    const auto stage = [&](const char *name, const std::function<void(size_t)> &f) {
      std::printf("  %-30s %7.2f ms\n", name, best_of(repeat, n, [] {}, f));
    };
    stage("to_bgr (I420)", [&](size_t i) { to_bgr(views[i], scratch); });
    stage("GaussianBlur", [&](size_t i) {
      cv::GaussianBlur(bgr[i], blurred, cv::Size(s.blur, s.blur), 0);
    });
    stage("cvtColor BGR2HSV", [&](size_t i) { cv::cvtColor(bgr[i], hsv, cv::COLOR_BGR2HSV); });
    stage("gated_values", [&](size_t i) { value = gated_values(hsvs[i], s); });
    stage("hsv_threshold", [&](size_t i) { hsv_threshold(hsvs[i], s, value, mask); });
    stage("sv_gate", [&](size_t i) { sv_gate(hsvs[i], s, value, mask); });
  }
  return 0;
}
