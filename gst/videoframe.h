// Maps a GstVideoFrame onto the core's non-owning FrameView.
#pragma once

#include <vector>

#include <gst/video/video.h>

#include "frame.h"

namespace usvpose {

// The formats the element accepts, as a caps format list.
#define USVPOSE_VIDEO_FORMATS \
  "{ I420, NV12, BGR, RGB, BGRx, RGBx, xBGR, xRGB, BGRA, RGBA, Y444, Y42B, NV21, GRAY8 }"

// Views `frame`'s planes (with their strides) as cv::Mats; writes through them
// change the frame.
FrameView frame_view(GstVideoFrame *frame);

// Memory for the frames drawn into whose own memory another buffer shares (a
// decoder's that it still holds, a tee's): such a frame is copied into one
// of these, byte for byte, and its buffer then holds that instead. Mapping
// shared memory for writing copies it too, but into new memory each frame,
// which costs an allocation and the page faults of 3 MB at 1080p on top of
// the copy. A block is taken again once no buffer holds it, and let go of
// once free when the frames have grown past it or shrunk below half of it.
// Blocks are 64-byte aligned, as decoders align their frames.
class SpareMemory {
 public:
  SpareMemory() = default;
  SpareMemory(const SpareMemory &) = delete;
  SpareMemory &operator=(const SpareMemory &) = delete;
  ~SpareMemory() { clear(); }

  // Gives `buf` (writable, in one memory) memory of its own that no other
  // buffer shares, with its bytes, unless all of its memory is writable
  // already. False when that is not done (a frame in several memories, the
  // buffer can't be read, no memory): the buffer is then as it was, and
  // mapping it for writing copies it as GStreamer does.
  bool make_own(GstBuffer *buf);
  // Lets go of every block (those buffers still hold go with them).
  void clear();

 private:
  std::vector<GstMemory *> blocks_;  // each with one reference of ours
};

}  // namespace usvpose
