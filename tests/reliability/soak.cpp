// Soak: many small synthetic frames through usvpose with every output on
// (the pose meta, the ROI meta, a bus message per frame, the pose log, the
// overlay), sampling the process's resident memory. Not timed: it prints RSS
// at intervals and the growth per 10k frames, which must be about zero.
//
//   meson test -C BUILD soak-short                # the gate: 40k frames, in CI
//   meson test -C BUILD --benchmark soak          # the benchmark: 100k frames
//   BUILD/tests/reliability/usvpose-soak [FRAMES [WARMUP]]  # default 100000 10000
//
// Two halves: the overlay drawn into the pixels, then (downstream announcing
// it) as a GstVideoOverlayComposition meta. In each half the algorithm
// changes every 5000 frames (hybrid, the default, which loses and finds the
// boat again as the clip loops; histogramming with a roi set again, which
// rebuilds the hue model; thresholding) and one frame in 8 has no boat.
// Growth is the least-squares slope of RSS over the samples of each half
// after its first WARMUP frames (allocator warm-up), sampled every 1000
// frames (more often in a short run: at least 20 samples after the
// warm-up). Exits 1 when the log does not have one line per frame, a
// message went missing, fewer than half the frames track, or the growth
// exceeds 256 KiB per 10k frames (26 bytes a frame) in either half.
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "synth.h"

#include <glib/gstdio.h>
#include <gst/check/gstharness.h>
#include <gst/gst.h>
#include <gst/video/video.h>
#include <gst/video/video-overlay-composition.h>
#include <gst/usvpose/usvposemeta.h>

namespace {

constexpr int kW = 96, kH = 72;
constexpr GstClockTime kDur = GST_SECOND / 30;
constexpr double kMaxGrowthKiB = 256;

double rss_mib() {
  long pages = 0, resident = 0;
  FILE *f = fopen("/proc/self/statm", "r");
  if (!f || fscanf(f, "%ld %ld", &pages, &resident) != 2) {
    if (f) fclose(f);
    return -1;
  }
  fclose(f);
  return double(resident) * double(sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

GstBuffer *buffer_of(const cv::Mat &bgr, guint64 i) {
  GstVideoInfo info;
  gst_video_info_set_format(&info, GST_VIDEO_FORMAT_BGR, kW, kH);
  GstBuffer *buf = gst_buffer_new_allocate(nullptr, info.size, nullptr);
  GstVideoFrame f;
  gst_video_frame_map(&f, &info, buf, GST_MAP_WRITE);
  for (int y = 0; y < kH; ++y)
    memcpy(static_cast<guint8 *>(GST_VIDEO_FRAME_PLANE_DATA(&f, 0)) +
               size_t(y) * size_t(GST_VIDEO_FRAME_PLANE_STRIDE(&f, 0)),
           bgr.ptr(y), size_t(kW) * 3);
  gst_video_frame_unmap(&f);
  GST_BUFFER_PTS(buf) = i * kDur;
  GST_BUFFER_DURATION(buf) = kDur;
  return buf;
}

void set_roi(GstElement *e, int x, int y, int w, int h) {
  GValue array = G_VALUE_INIT;
  g_value_init(&array, GST_TYPE_ARRAY);
  for (int v : {x, y, w, h}) {
    GValue item = G_VALUE_INIT;
    g_value_init(&item, G_TYPE_INT);
    g_value_set_int(&item, v);
    gst_value_array_append_and_take_value(&array, &item);
  }
  g_object_set_property(G_OBJECT(e), "roi", &array);
  g_value_unset(&array);
}

struct Sample {
  guint64 frame;
  double rss;
};

// Least-squares slope of RSS (MiB) per frame over the samples from `from`.
double slope(const std::vector<Sample> &s, guint64 from, guint64 to) {
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (const Sample &p : s) {
    if (p.frame < from || p.frame > to) continue;
    n += 1;
    sx += double(p.frame);
    sy += p.rss;
    sxx += double(p.frame) * double(p.frame);
    sxy += double(p.frame) * p.rss;
  }
  if (n < 2) return 0;
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

}  // namespace

int main(int argc, char **argv) {
  gst_init(&argc, &argv);
  const guint64 total = argc > 1 ? g_ascii_strtoull(argv[1], nullptr, 10) : 100000;
  const guint64 warmup = argc > 2 ? g_ascii_strtoull(argv[2], nullptr, 10) : 10000;
  const guint64 half = total / 2;
  if (half < warmup + 2000) {
    fprintf(stderr, "soak: %" G_GUINT64_FORMAT " frames leave too few after a warm-up of %"
            G_GUINT64_FORMAT " per half\n", total, warmup);
    return 2;
  }
  const guint64 step = std::max<guint64>(100, std::min<guint64>(1000, (half - warmup) / 20));

  // 64 distinct frames: the boat moving and turning, every 8th water only.
  std::vector<cv::Mat> frames;
  for (int i = 0; i < 64; ++i) {
    usvpose::synth::Ellipse e;
    e.cx = 30 + 0.5 * i;
    e.cy = 30 + 0.2 * i;
    e.a = 14;
    e.b = 6;
    e.angle = 0.05 * i;
    frames.push_back(i % 8 == 7 ? usvpose::synth::water(cv::Size(kW, kH), i)
                                : usvpose::synth::scene(cv::Size(kW, kH), e, i));
  }

  gchar *dir = g_dir_make_tmp("usvpose-soak-XXXXXX", nullptr);
  const std::string log = std::string(dir) + "/soak.jsonl";
  std::vector<Sample> samples;
  guint64 messages = 0, frame = 0;
  bool ok = true;
  const gint64 t0 = g_get_monotonic_time();
  printf("soak: %" G_GUINT64_FORMAT " frames of %dx%d BGR, every output on; warm-up %"
         G_GUINT64_FORMAT " frames per half, RSS every %" G_GUINT64_FORMAT " frames\n",
         total, kW, kH, warmup, step);
  printf("%10s %10s %12s %10s\n", "frames", "RSS MiB", "delta KiB", "fps");
  samples.push_back({0, rss_mib()});
  double last_print = samples.back().rss;
  gint64 last_t = t0;

  for (int phase = 0; phase < 2; ++phase) {
    GstElement *e = gst_element_factory_make("usvpose", nullptr);
    if (!e) {
      fprintf(stderr, "soak: usvpose not found (GST_PLUGIN_PATH?)\n");
      return 2;
    }
    gst_object_ref_sink(e);
    // Blur and dilation sized for the small frames; the log is appended
    // by the second phase after the first's (it truncates at start: one
    // file per phase, counted separately).
    const std::string path = log + (phase ? ".2" : ".1");
    g_object_set(e, "post-messages", TRUE, "pose-log", path.c_str(), "blur", 5, "dilate-size", 4,
                 nullptr);
    GstBus *bus = gst_bus_new();
    gst_element_set_bus(e, bus);
    GstHarness *h = gst_harness_new_with_element(e, "sink", "src");
    if (phase == 1)
      gst_harness_add_propose_allocation_meta(h, GST_VIDEO_OVERLAY_COMPOSITION_META_API_TYPE,
                                              nullptr);
    gchar *caps = g_strdup_printf(
        "video/x-raw,format=BGR,width=%d,height=%d,framerate=30/1,pixel-aspect-ratio=1/1", kW, kH);
    gst_harness_set_src_caps_str(h, caps);
    g_free(caps);
    guint64 compositions = 0, states[4] = {0, 0, 0, 0};
    const guint64 end = phase ? total : half;
    for (guint64 local = 0; frame < end; ++frame, ++local) {
      if (local % 5000 == 0) {
        static const char *const algorithms[] = {"hybrid", "histogramming", "thresholding"};
        const char *alg = algorithms[(local / 5000) % 3];
        gst_util_set_object_arg(G_OBJECT(e), "algorithm", alg);
        if (alg == algorithms[1]) set_roi(e, 40, 30, 8, 4);
      }
      GstBuffer *out = gst_harness_push_and_pull(h, buffer_of(frames[frame % 64], frame));
      if (!out || !gst_buffer_get_usv_pose_meta(out)) {
        fprintf(stderr, "soak: frame %" G_GUINT64_FORMAT " lost\n", frame);
        return 1;
      }
      compositions += gst_buffer_get_video_overlay_composition_meta(out) != nullptr;
      states[gst_buffer_get_usv_pose_meta(out)->state]++;
      gst_buffer_unref(out);
      while (GstMessage *m = gst_bus_pop(bus)) {
        // The pose messages, one per frame (not usvpose-state, posted on
        // every change of state).
        messages += GST_MESSAGE_TYPE(m) == GST_MESSAGE_ELEMENT &&
                    gst_structure_has_name(gst_message_get_structure(m), "usvpose");
        if (GST_MESSAGE_TYPE(m) == GST_MESSAGE_ERROR || GST_MESSAGE_TYPE(m) == GST_MESSAGE_WARNING) {
          GError *err = nullptr;
          if (GST_MESSAGE_TYPE(m) == GST_MESSAGE_ERROR)
            gst_message_parse_error(m, &err, nullptr);
          else
            gst_message_parse_warning(m, &err, nullptr);
          fprintf(stderr, "soak: %s at frame %" G_GUINT64_FORMAT "\n",
                  err ? err->message : "message", frame);
          if (err) g_error_free(err);
          if (GST_MESSAGE_TYPE(m) == GST_MESSAGE_ERROR) ok = false;
        }
        gst_message_unref(m);
      }
      if ((frame + 1) % step == 0) samples.push_back({frame + 1, rss_mib()});
      if ((frame + 1) % (10 * step) == 0) {
        const gint64 now = g_get_monotonic_time();
        const double rss = samples.back().rss;
        printf("%10" G_GUINT64_FORMAT " %10.2f %+12.1f %10.0f\n", frame + 1, rss,
               (rss - last_print) * 1024, 10.0 * double(step) / ((now - last_t) / 1e6));
        fflush(stdout);
        last_print = rss;
        last_t = now;
      }
    }
    gst_harness_teardown(h);
    gst_bus_set_flushing(bus, TRUE);
    gst_object_unref(bus);
    gst_object_unref(e);

    const guint64 begin = phase ? half : 0;
    guint64 lines = 0;
    gchar *text = nullptr;
    gsize len = 0;
    if (g_file_get_contents(path.c_str(), &text, &len, nullptr))
      for (gsize i = 0; i < len; ++i) lines += text[i] == '\n';
    g_free(text);
    g_unlink(path.c_str());
    const double growth = slope(samples, begin + warmup, end) * 10000 * 1024;
    printf("phase %d (%s): %" G_GUINT64_FORMAT " log lines for %" G_GUINT64_FORMAT
           " frames, %" G_GUINT64_FORMAT " overlay compositions; RSS growth %.1f KiB per 10k frames"
           " (after frame %" G_GUINT64_FORMAT ")\n"
           "  states: idle %" G_GUINT64_FORMAT ", searching %" G_GUINT64_FORMAT
           ", tracking %" G_GUINT64_FORMAT ", lost %" G_GUINT64_FORMAT "\n",
           phase + 1, phase ? "overlay as composition meta" : "overlay in the pixels", lines,
           end - begin, compositions, growth, begin + warmup, states[0], states[1], states[2],
           states[3]);
    if (states[GST_USV_POSE_STATE_TRACKING] < (end - begin) / 2) ok = false;
    if (lines != end - begin) ok = false;
    if (growth > kMaxGrowthKiB) ok = false;
    if (phase == 1 && compositions == 0) ok = false;
  }
  g_rmdir(dir);
  g_free(dir);
  const double secs = (g_get_monotonic_time() - t0) / 1e6;
  printf("soak: %" G_GUINT64_FORMAT " frames in %.1f s (%.0f fps), %" G_GUINT64_FORMAT
         " messages, RSS %.2f -> %.2f MiB: %s\n",
         total, secs, total / secs, messages, samples.front().rss, samples.back().rss,
         ok && messages == total ? "ok" : "FAILED");
  return ok && messages == total ? 0 : 1;
}
