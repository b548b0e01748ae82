#include "mp4writer.h"

#include <gst/app/gstappsrc.h>
#include <gst/gst.h>

#include <cstdio>
#include <cstring>

namespace usvpose::synth {

namespace {

void report_message(const std::string &program, GstMessage *msg) {
  GError *err = nullptr;
  gchar *debug = nullptr;
  if (GST_MESSAGE_TYPE(msg) == GST_MESSAGE_ERROR)
    gst_message_parse_error(msg, &err, &debug);
  else
    gst_message_parse_warning(msg, &err, &debug);
  std::fprintf(stderr, "%s: %s from %s: %s\n", program.c_str(),
               GST_MESSAGE_TYPE(msg) == GST_MESSAGE_ERROR ? "error" : "warning",
               GST_OBJECT_NAME(GST_MESSAGE_SRC(msg)), err ? err->message : "(unknown)");
  if (debug) std::fprintf(stderr, "  debug: %s\n", debug);
  if (err) g_error_free(err);
  g_free(debug);
}

}  // namespace

// appsrc (BGR at a fixed size and rate) followed by the pipeline tail given
// to open(), which must end in a filesink named "sink".
class AppSrcPipeline {
 public:
  explicit AppSrcPipeline(std::string program) : program_(std::move(program)) {}

  ~AppSrcPipeline() {
    if (pipeline_) {
      gst_element_set_state(pipeline_, GST_STATE_NULL);
      gst_object_unref(pipeline_);
    }
    if (src_) gst_object_unref(src_);
    if (bus_) gst_object_unref(bus_);
  }

  bool open(const std::string &tail, const char *what, const char *hint, const std::string &path,
            const cv::Size &size, int fps) {
    size_ = size;
    fps_ = fps;
    stride_ = GST_ROUND_UP_4(size.width * 3);
    const std::string desc =
        "appsrc name=src format=time is-live=false block=false ! " + tail;
    GError *err = nullptr;
    pipeline_ = gst_parse_launch_full(desc.c_str(), nullptr, GST_PARSE_FLAG_FATAL_ERRORS, &err);
    if (!pipeline_ || err) {
      std::fprintf(stderr, "%s: cannot build the %s pipeline: %s\n", program_.c_str(), what,
                   err ? err->message : "(unknown)");
      std::fprintf(stderr, "%s", hint);
      if (err) g_error_free(err);
      return false;
    }
    src_ = gst_bin_get_by_name(GST_BIN(pipeline_), "src");
    GstElement *sink = gst_bin_get_by_name(GST_BIN(pipeline_), "sink");
    g_object_set(sink, "location", path.c_str(), NULL);
    gst_object_unref(sink);

    GstCaps *caps = gst_caps_new_simple("video/x-raw", "format", G_TYPE_STRING, "BGR", "width",
                                        G_TYPE_INT, size.width, "height", G_TYPE_INT,
                                        size.height, "framerate", GST_TYPE_FRACTION, fps, 1,
                                        "pixel-aspect-ratio", GST_TYPE_FRACTION, 1, 1, NULL);
    gst_app_src_set_caps(GST_APP_SRC(src_), caps);
    gst_caps_unref(caps);
    gst_app_src_set_stream_type(GST_APP_SRC(src_), GST_APP_STREAM_TYPE_STREAM);
    max_bytes_ = guint64(stride_) * size.height * 4;  // a few frames in flight
    gst_app_src_set_max_bytes(GST_APP_SRC(src_), max_bytes_);

    bus_ = gst_element_get_bus(pipeline_);
    if (gst_element_set_state(pipeline_, GST_STATE_PLAYING) == GST_STATE_CHANGE_FAILURE) {
      if (!bus_error(0))
        std::fprintf(stderr, "%s: the %s pipeline failed to start\n", program_.c_str(), what);
      return false;
    }
    return true;
  }

  bool push(const cv::Mat &bgr, int index) {
    if (bgr.type() != CV_8UC3 || bgr.size() != size_) {
      std::fprintf(stderr, "%s: frame %d is not %dx%d BGR\n", program_.c_str(), index,
                   size_.width, size_.height);
      return false;
    }
    // Keep only a few frames queued; watch the bus meanwhile so an error
    // downstream stops us instead of leaving us waiting.
    while (gst_app_src_get_current_level_bytes(GST_APP_SRC(src_)) >= max_bytes_) {
      if (bus_error(5 * GST_MSECOND)) return false;
    }
    if (bus_error(0)) return false;

    const gsize bytes = gsize(stride_) * size_.height;
    GstBuffer *buf = gst_buffer_new_allocate(nullptr, bytes, nullptr);
    GstMapInfo map;
    gst_buffer_map(buf, &map, GST_MAP_WRITE);
    for (int y = 0; y < size_.height; ++y) {
      guint8 *row = map.data + gsize(y) * stride_;
      std::memcpy(row, bgr.ptr(y), size_t(size_.width) * 3);
      std::memset(row + size_.width * 3, 0, size_t(stride_ - size_.width * 3));
    }
    gst_buffer_unmap(buf, &map);
    GST_BUFFER_PTS(buf) = gst_util_uint64_scale(guint64(index), GST_SECOND, fps_);
    GST_BUFFER_DURATION(buf) = gst_util_uint64_scale(guint64(index) + 1, GST_SECOND, fps_) -
                               GST_BUFFER_PTS(buf);
    GST_BUFFER_OFFSET(buf) = guint64(index);
    const GstFlowReturn ret = gst_app_src_push_buffer(GST_APP_SRC(src_), buf);  // takes buf
    if (ret != GST_FLOW_OK) {
      if (!bus_error(GST_SECOND))
        std::fprintf(stderr, "%s: pushing frame %d failed: %s\n", program_.c_str(), index,
                     gst_flow_get_name(ret));
      return false;
    }
    return true;
  }

  bool finish() {
    gst_app_src_end_of_stream(GST_APP_SRC(src_));
    bool eos = false;
    while (!eos) {
      if (bus_error(GST_CLOCK_TIME_NONE, &eos)) return false;
    }
    gst_element_set_state(pipeline_, GST_STATE_NULL);
    return true;
  }

 private:
  // Pops an ERROR (returned as true, after reporting it) or EOS from the bus,
  // waiting at most `timeout`. Warnings are reported and skipped.
  bool bus_error(GstClockTime timeout, bool *eos = nullptr) {
    for (;;) {
      GstMessage *msg = gst_bus_timed_pop_filtered(
          bus_, timeout,
          GstMessageType(GST_MESSAGE_ERROR | GST_MESSAGE_EOS | GST_MESSAGE_WARNING));
      if (!msg) return false;
      const GstMessageType type = GST_MESSAGE_TYPE(msg);
      if (type == GST_MESSAGE_WARNING) {
        report_message(program_, msg);
        gst_message_unref(msg);
        continue;
      }
      if (type == GST_MESSAGE_EOS) {
        if (eos) *eos = true;
        gst_message_unref(msg);
        return false;
      }
      report_message(program_, msg);
      gst_message_unref(msg);
      return true;
    }
  }

  std::string program_;
  GstElement *pipeline_ = nullptr;
  GstElement *src_ = nullptr;
  GstBus *bus_ = nullptr;
  cv::Size size_;
  int fps_ = 30;
  int stride_ = 0;
  guint64 max_bytes_ = 0;
};

Mp4Writer::Mp4Writer(std::string program) : program_(std::move(program)) {}

Mp4Writer::~Mp4Writer() = default;

bool Mp4Writer::open(const std::string &path, const cv::Size &size, const Mp4Options &o) {
  pipeline_ = std::make_unique<AppSrcPipeline>(program_);
  const std::string tail = "videoconvert ! x264enc bitrate=" + std::to_string(o.bitrate_kbps) +
                           " speed-preset=" + o.speed_preset +
                           " tune=zerolatency key-int-max=" + std::to_string(o.key_int_max) +
                           " threads=" + std::to_string(o.threads) +
                           " ! video/x-h264,profile=main ! h264parse ! mp4mux ! filesink name=sink";
  return pipeline_->open(tail, "encoding",
                         "  (x264enc is in gstreamer1.0-plugins-ugly, h264parse in "
                         "gstreamer1.0-plugins-bad, mp4mux in gstreamer1.0-plugins-good)\n",
                         path, size, o.fps);
}

bool Mp4Writer::push(const cv::Mat &bgr, int index) {
  return pipeline_ && pipeline_->push(bgr, index);
}

bool Mp4Writer::finish() { return pipeline_ && pipeline_->finish(); }

bool write_png(const std::string &path, const cv::Mat &bgr, const std::string &program) {
  AppSrcPipeline p(program);
  return p.open("videoconvert ! pngenc ! filesink name=sink", "PNG",
                "  (pngenc is in gstreamer1.0-plugins-good)\n", path, bgr.size(), 1) &&
         p.push(bgr, 0) && p.finish();
}

}  // namespace usvpose::synth
