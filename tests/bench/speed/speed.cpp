// usvpose-speed: times the vision core (src/, through the core library) on
// raw I420 frames read from a file, one frame at a time, OpenCV on one
// thread; counts its heap allocations per frame; and times the paper's
// per-frame pipeline, reimplemented here, on the same frames as the
// reference. Run by tests/bench/speed.sh; see --help.
//
// Every allocation goes through the counting allocator below (operator new
// and delete, malloc and its family, forwarding to glibc's __libc_* entry
// points; glibc 2.36 has no malloc hooks), so OpenCV's buffers are counted
// as well as the C++ containers.
#include <sys/resource.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <new>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "estimator.h"
#include "frame.h"
#include "settings.h"

/* ---- the counting allocator ---- */

extern "C" {
void *__libc_malloc(size_t);
void *__libc_calloc(size_t, size_t);
void *__libc_realloc(void *, size_t);
void *__libc_memalign(size_t, size_t);
void *__libc_valloc(size_t);
void __libc_free(void *);
}

namespace {

constexpr size_t kBig = 64 * 1024;

struct Counts {
  uint64_t allocations = 0, bytes = 0, big = 0;
};

std::atomic<uint64_t> g_allocations{0}, g_bytes{0}, g_big{0};

inline void note(size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  g_bytes.fetch_add(n, std::memory_order_relaxed);
  if (n >= kBig) g_big.fetch_add(1, std::memory_order_relaxed);
}

Counts counts_now() {
  return {g_allocations.load(std::memory_order_relaxed), g_bytes.load(std::memory_order_relaxed),
          g_big.load(std::memory_order_relaxed)};
}

bool power_of_two(size_t a) { return a && !(a & (a - 1)); }

void *aligned(size_t align, size_t n) {
  note(n);
  return __libc_memalign(align < alignof(std::max_align_t) ? alignof(std::max_align_t) : align, n);
}

void *new_or_throw(size_t n) {
  note(n);
  if (void *p = __libc_malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}

void *new_aligned_or_throw(size_t n, std::align_val_t a) {
  if (void *p = aligned(size_t(a), n ? n : 1)) return p;
  throw std::bad_alloc();
}

}  // namespace

extern "C" {
void *malloc(size_t n) {
  note(n);
  return __libc_malloc(n);
}
void *calloc(size_t count, size_t size) {
  note(count * size);
  return __libc_calloc(count, size);
}
void *realloc(void *p, size_t n) {
  note(n);
  return __libc_realloc(p, n);
}
void free(void *p) { __libc_free(p); }
int posix_memalign(void **out, size_t align, size_t n) {
  if (!power_of_two(align) || align % sizeof(void *) != 0) return EINVAL;
  void *p = aligned(align, n);
  if (!p) return ENOMEM;
  *out = p;
  return 0;
}
void *aligned_alloc(size_t align, size_t n) { return aligned(align, n); }
void *memalign(size_t align, size_t n) { return aligned(align, n); }
void *valloc(size_t n) {
  note(n);
  return __libc_valloc(n);
}
}

void *operator new(size_t n) { return new_or_throw(n); }
void *operator new[](size_t n) { return new_or_throw(n); }
void *operator new(size_t n, const std::nothrow_t &) noexcept {
  note(n);
  return __libc_malloc(n ? n : 1);
}
void *operator new[](size_t n, const std::nothrow_t &) noexcept {
  note(n);
  return __libc_malloc(n ? n : 1);
}
void *operator new(size_t n, std::align_val_t a) { return new_aligned_or_throw(n, a); }
void *operator new[](size_t n, std::align_val_t a) { return new_aligned_or_throw(n, a); }
void operator delete(void *p) noexcept { __libc_free(p); }
void operator delete[](void *p) noexcept { __libc_free(p); }
void operator delete(void *p, size_t) noexcept { __libc_free(p); }
void operator delete[](void *p, size_t) noexcept { __libc_free(p); }
void operator delete(void *p, std::align_val_t) noexcept { __libc_free(p); }
void operator delete[](void *p, std::align_val_t) noexcept { __libc_free(p); }
void operator delete(void *p, size_t, std::align_val_t) noexcept { __libc_free(p); }
void operator delete[](void *p, size_t, std::align_val_t) noexcept { __libc_free(p); }

/* ---- the paper's pipeline, the reference ---- */

namespace {

// The paper's per-frame thresholding pipeline with the element's defaults
// (src/settings.h: blur 21, hue 160..179 and 0..10, saturation 58..255,
// value 81..255, erode 2x2 twice, dilate 16x16 twice), in OpenCV calls one
// after the other, as the paper describes it: GaussianBlur, BGR to HSV,
// equalizeHist of V, the two red inRange masks or-ed, erode, dilate,
// findContours, the largest contour, its moments and fitEllipse. The images
// are members, kept from frame to frame.
class Reference {
 public:
  explicit Reference(const usvpose::Settings &s) : s_(s) {
    erode_kernel_ = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(s.erode_size, s.erode_size));
    dilate_kernel_ =
        cv::getStructuringElement(cv::MORPH_RECT, cv::Size(s.dilate_size, s.dilate_size));
  }

  // Returns whether a boat was found (the ellipse in `found`).
  bool process(const cv::Mat &bgr, cv::RotatedRect &found) {
    cv::GaussianBlur(bgr, blurred_, cv::Size(s_.blur, s_.blur), 0);
    cv::cvtColor(blurred_, hsv_, cv::COLOR_BGR2HSV);
    cv::split(hsv_, planes_);
    cv::equalizeHist(planes_[2], planes_[2]);
    cv::merge(planes_, 3, hsv_);
    // Red wraps through hue 0: 0..hue_max and hue_min..179.
    cv::inRange(hsv_, cv::Scalar(0, s_.saturation_min, s_.value_min),
                cv::Scalar(s_.hue_max, s_.saturation_max, s_.value_max), low_);
    cv::inRange(hsv_, cv::Scalar(s_.hue_min, s_.saturation_min, s_.value_min),
                cv::Scalar(179, s_.saturation_max, s_.value_max), high_);
    cv::bitwise_or(low_, high_, mask_);
    cv::erode(mask_, mask_, erode_kernel_, cv::Point(-1, -1), s_.erode_iterations);
    cv::dilate(mask_, mask_, dilate_kernel_, cv::Point(-1, -1), s_.dilate_iterations);
    contours_.clear();
    cv::findContours(mask_, contours_, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    int best = -1;
    double best_area = 0;
    for (size_t i = 0; i < contours_.size(); ++i) {
      const double a = cv::contourArea(contours_[i]);
      if (a > best_area) {
        best_area = a;
        best = int(i);
      }
    }
    if (best < 0) return false;
    const cv::Moments m = cv::moments(contours_[best]);
    if (m.m00 <= 0 || contours_[best].size() < 5) return false;
    found = cv::fitEllipse(contours_[best]);
    found.center = cv::Point2f(float(m.m10 / m.m00), float(m.m01 / m.m00));
    return true;
  }

 private:
  usvpose::Settings s_;
  cv::Mat erode_kernel_, dilate_kernel_;
  cv::Mat blurred_, hsv_, planes_[3], low_, high_, mask_;
  std::vector<std::vector<cv::Point>> contours_;
};

/* ---- frames ---- */

struct Options {
  std::string raw, mode;
  int width = 0, height = 0, frames = 0, repeat = 3, warmup = 10;
  std::optional<cv::Rect> roi;
  bool bt709 = false;
};

// Reads the raw I420 file frame by frame into one buffer.
class FrameReader {
 public:
  FrameReader(const Options &o) : o_(o), file_(o.raw, std::ios::binary) {
    if (!file_) throw std::runtime_error("cannot open " + o.raw + ": " + std::strerror(errno));
    data_.resize(frame_bytes());
  }
  size_t frame_bytes() const { return size_t(o_.width) * o_.height * 3 / 2; }
  void rewind() {
    file_.clear();
    file_.seekg(0);
  }
  // The next frame as an I420 view over the buffer.
  usvpose::FrameView next(int index) {
    if (!file_.read(reinterpret_cast<char *>(data_.data()), std::streamsize(data_.size())))
      throw std::runtime_error(o_.raw + ": frame " + std::to_string(index) + " is missing (" +
                               std::to_string(frame_bytes()) + " bytes a frame at " +
                               std::to_string(o_.width) + "x" + std::to_string(o_.height) + ")");
    usvpose::FrameView v;
    v.format = usvpose::PixelFormat::I420;
    v.width = o_.width;
    v.height = o_.height;
    uint8_t *y = data_.data();
    uint8_t *u = y + size_t(o_.width) * o_.height;
    uint8_t *w = u + size_t(o_.width / 2) * (o_.height / 2);
    v.planes[0] = cv::Mat(o_.height, o_.width, CV_8UC1, y);
    v.planes[1] = cv::Mat(o_.height / 2, o_.width / 2, CV_8UC1, u);
    v.planes[2] = cv::Mat(o_.height / 2, o_.width / 2, CV_8UC1, w);
    if (o_.bt709) {
      v.matrix.kr = 0.2126;
      v.matrix.kb = 0.0722;
    }
    return v;
  }
  // The whole frame as one CV_8UC1 image of 3/2 the height, for cvtColor.
  cv::Mat i420() { return cv::Mat(o_.height * 3 / 2, o_.width, CV_8UC1, data_.data()); }

 private:
  const Options &o_;
  std::ifstream file_;
  std::vector<uint8_t> data_;
};

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// The calling thread's CPU time, ms: unlike the wall clock, not lengthened
// by other processes that share the core.
double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

// One pass over the frames; per frame the time and the allocations of the
// work only (reading the frame and, for the reference, converting it are
// outside).
struct Pass {
  std::vector<double> ms, cpu_ms;
  std::vector<Counts> allocs;
  int tracking = 0;
};

Pass run_pass(const Options &o, FrameReader &reader) {
  Pass pass;
  reader.rewind();
  usvpose::Settings settings;
  const std::string &m = o.mode;
  if (m == "thresholding") settings.algorithm = usvpose::Algorithm::Thresholding;
  if (m == "histogramming") settings.algorithm = usvpose::Algorithm::Histogramming;
  usvpose::PoseEstimator estimator;
  Reference reference(settings);
  cv::Mat bgr, scratch;
  if (m == "histogramming") estimator.select(*o.roi);
  for (int i = 0; i < o.frames; ++i) {
    const usvpose::FrameView view = reader.next(i);
    const int64_t t = int64_t(i) * 33'333'333;
    if (m == "reference") cv::cvtColor(reader.i420(), bgr, cv::COLOR_YUV2BGR_I420);
    if (m == "hybrid-search") estimator.reset();  // outside the timing: the work is the search
    const Counts before = counts_now();
    const double c0 = thread_cpu_ms();
    const Clock::time_point t0 = Clock::now();
    bool found = false;
    if (m == "reference") {
      cv::RotatedRect e;
      found = reference.process(bgr, e);
    } else if (m == "convert") {
      cv::cvtColor(reader.i420(), bgr, cv::COLOR_YUV2BGR_I420);
    } else if (m == "to-bgr") {
      usvpose::to_bgr(view, scratch);
    } else {
      found = estimator.process(view, settings, t).tracking();
    }
    pass.ms.push_back(ms_since(t0));
    pass.cpu_ms.push_back(thread_cpu_ms() - c0);
    const Counts after = counts_now();
    pass.allocs.push_back({after.allocations - before.allocations, after.bytes - before.bytes,
                           after.big - before.big});
    pass.tracking += found;
  }
  return pass;
}

const char *const kModes[] = {"hybrid", "hybrid-search", "thresholding", "histogramming",
                              "reference", "convert", "to-bgr"};

void usage(FILE *f) {
  std::fprintf(
      f,
      "Usage: usvpose-speed --raw FILE --width W --height H --mode MODE [options]\n"
      "\n"
      "Times MODE on the raw I420 frames of FILE (W x H, read one frame at a time),\n"
      "with OpenCV on one thread, and prints one line of key=value figures:\n"
      "ms_per_frame (the best pass's mean), ms_median, fps, cpu_ms_per_frame (the\n"
      "thread's CPU time, the least of the passes), tracking (frames with a\n"
      "pose, of the best pass), allocs_per_frame, bytes_per_frame, big_per_frame\n"
      "(allocations of 64 KiB or more), counted over the frames after the warm-up\n"
      "of the first pass, and peak_rss_kib (getrusage, the whole process).\n"
      "\n"
      "Modes:\n"
      "  hybrid          PoseEstimator::process, algorithm=hybrid (tracking)\n"
      "  hybrid-search   the same with reset() before every frame: every frame a\n"
      "                  whole-frame search, the boat never acquired\n"
      "  thresholding    algorithm=thresholding\n"
      "  histogramming   algorithm=histogramming, selection --roi on frame 0\n"
      "  reference       the paper's pipeline (GaussianBlur 21x21 ... fitEllipse) on\n"
      "                  BGR frames converted outside the timing\n"
      "  convert         cv::cvtColor I420 to BGR alone (what reference leaves out)\n"
      "  to-bgr          the core's own I420 to BGR (usvpose::to_bgr) alone\n"
      "\n"
      "Options:\n"
      "  --frames N      frames to use (default: all in FILE)\n"
      "  --repeat R      passes, the fastest kept (default 3)\n"
      "  --warmup K      frames left out of the allocation counts (default 10)\n"
      "  --roi X,Y,W,H   the selection for histogramming\n"
      "  --bt709         the frames' YUV matrix is BT.709 (default BT.601)\n");
}

int parse_int(const char *opt, const char *v, int min) {
  char *end = nullptr;
  errno = 0;
  const long n = std::strtol(v, &end, 10);
  if (errno || end == v || *end || n < min || n > 1'000'000)
    throw std::invalid_argument(std::string(opt) + ": expected a number >= " +
                                std::to_string(min) + ", got '" + v + "'");
  return int(n);
}

Options parse(int argc, char **argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "-h" || a == "--help") {
      usage(stdout);
      std::exit(0);
    }
    if (a == "--bt709") {
      o.bt709 = true;
      continue;
    }
    if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value (--help shows the options)");
    const char *v = argv[++i];
    if (a == "--raw") o.raw = v;
    else if (a == "--mode") o.mode = v;
    else if (a == "--width") o.width = parse_int("--width", v, 2);
    else if (a == "--height") o.height = parse_int("--height", v, 2);
    else if (a == "--frames") o.frames = parse_int("--frames", v, 1);
    else if (a == "--repeat") o.repeat = parse_int("--repeat", v, 1);
    else if (a == "--warmup") o.warmup = parse_int("--warmup", v, 0);
    else if (a == "--roi") {
      int x, y, w, h;
      char end;
      if (std::sscanf(v, "%d,%d,%d,%d%c", &x, &y, &w, &h, &end) != 4 || w <= 0 || h <= 0)
        throw std::invalid_argument(std::string("--roi: expected X,Y,W,H, got '") + v + "'");
      o.roi = cv::Rect(x, y, w, h);
    } else {
      throw std::invalid_argument("unknown option '" + a + "' (--help shows the options)");
    }
  }
  if (o.raw.empty() || o.mode.empty() || !o.width || !o.height)
    throw std::invalid_argument("--raw, --width, --height and --mode are needed (--help)");
  if (o.width % 2 || o.height % 2)
    throw std::invalid_argument("I420 needs an even width and height");
  if (std::find_if(std::begin(kModes), std::end(kModes), [&](const char *m) { return o.mode == m; }) ==
      std::end(kModes))
    throw std::invalid_argument("unknown mode '" + o.mode + "' (--help lists them)");
  if (o.mode == "histogramming" && !o.roi)
    throw std::invalid_argument("histogramming needs --roi X,Y,W,H");
  return o;
}

}  // namespace

int main(int argc, char **argv) {
  try {
    Options o = parse(argc, argv);
    cv::setNumThreads(1);
    FrameReader reader(o);
    {
      std::ifstream f(o.raw, std::ios::binary | std::ios::ate);
      const auto have = int64_t(f.tellg()) / int64_t(reader.frame_bytes());
      if (have <= 0) throw std::runtime_error(o.raw + " holds no whole frame at this size");
      if (!o.frames) o.frames = int(have);
      if (o.frames > have)
        throw std::runtime_error(o.raw + " holds " + std::to_string(have) + " frames, not " +
                                 std::to_string(o.frames));
    }
    if (o.warmup >= o.frames) o.warmup = 0;
    std::optional<Pass> best;
    std::vector<Counts> first_allocs;
    double best_total = 0, best_cpu = 0;
    for (int r = 0; r < o.repeat; ++r) {
      Pass p = run_pass(o, reader);
      if (r == 0) first_allocs = p.allocs;
      double total = 0, cpu = 0;
      for (double ms : p.ms) total += ms;
      for (double ms : p.cpu_ms) cpu += ms;
      if (r == 0 || cpu < best_cpu) best_cpu = cpu;
      if (!best || total < best_total) {
        best_total = total;
        best = std::move(p);
      }
    }
    std::vector<double> sorted = best->ms;
    std::sort(sorted.begin(), sorted.end());
    const double median = sorted.size() % 2 ? sorted[sorted.size() / 2]
                                            : (sorted[sorted.size() / 2 - 1] + sorted[sorted.size() / 2]) / 2;
    Counts steady;
    for (size_t i = size_t(o.warmup); i < first_allocs.size(); ++i) {
      steady.allocations += first_allocs[i].allocations;
      steady.bytes += first_allocs[i].bytes;
      steady.big += first_allocs[i].big;
    }
    const double n = double(first_allocs.size() - size_t(o.warmup));
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    const double mean = best_total / o.frames;
    std::printf("mode=%s width=%d height=%d frames=%d repeat=%d warmup=%d ms_per_frame=%.3f "
                "ms_median=%.3f fps=%.2f cpu_ms_per_frame=%.3f tracking=%d allocs_per_frame=%.1f bytes_per_frame=%.0f "
                "big_per_frame=%.2f peak_rss_kib=%ld\n",
                o.mode.c_str(), o.width, o.height, o.frames, o.repeat, o.warmup, mean, median,
                1000.0 / mean, best_cpu / o.frames, best->tracking, steady.allocations / n, steady.bytes / n,
                steady.big / n, ru.ru_maxrss);
    return 0;
  } catch (const std::exception &e) {
    std::fprintf(stderr, "usvpose-speed: %s\n", e.what());
    return 1;
  }
}
