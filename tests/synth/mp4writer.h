// Writing BGR frames through GStreamer: H.264 in MP4 for clips, PNG for
// single pictures. Shared by the sample clip renderer (usvpose-sample) and
// the benchmark scene generator (usvpose-scene).
//
// The clip pipeline is
//
//   appsrc ! videoconvert ! x264enc bitrate=KBPS speed-preset=PRESET
//          tune=zerolatency key-int-max=KEYINT threads=THREADS
//          ! video/x-h264,profile=main ! h264parse ! mp4mux ! filesink
//
// One thread: with tune=zerolatency x264 cuts each frame into one slice per
// thread, so threads=0 (as many as the machine has cores) encodes the same
// frames to another clip on a machine with another number of cores, and
// with two or more sliced threads the rate control does not even give the
// same clip twice on one machine. The tests' clips, the demo's and the
// benchmark's are the same everywhere only with one.
#pragma once

#include <memory>
#include <string>

#include <opencv2/core.hpp>

namespace usvpose::synth {

class AppSrcPipeline;

struct Mp4Options {
  int fps = 30;                         // frames per second (frame i has PTS i / fps)
  int bitrate_kbps = 4000;              // x264enc bitrate, kbit/s
  std::string speed_preset = "faster";  // x264enc speed-preset
  int key_int_max = 30;                 // x264enc key-int-max
  int threads = 1;                      // x264enc threads (1: see above)
};

// Encodes BGR frames (CV_8UC3, all of the size given to open()) to an MP4
// file. gst_init() must have been called. Not copyable.
class Mp4Writer {
 public:
  explicit Mp4Writer(std::string program);
  ~Mp4Writer();
  Mp4Writer(const Mp4Writer &) = delete;
  Mp4Writer &operator=(const Mp4Writer &) = delete;

  // Builds and starts the pipeline writing `path`. False (after printing why)
  // when the pipeline can't be built or started.
  bool open(const std::string &path, const cv::Size &size, const Mp4Options &options = {});

  // Queues frame number `index` (its PTS is index / fps). Blocks while a few
  // frames are in flight. False (after printing why) when the pipeline failed.
  bool push(const cv::Mat &bgr, int index);

  // Sends end-of-stream and waits until the file is complete.
  bool finish();

 private:
  std::string program_;
  std::unique_ptr<AppSrcPipeline> pipeline_;
};

// Writes one BGR picture as a PNG file through appsrc ! videoconvert !
// pngenc ! filesink. gst_init() must have been called. False (after printing
// why, prefixed with `program`) on failure.
bool write_png(const std::string &path, const cv::Mat &bgr, const std::string &program);

}  // namespace usvpose::synth
