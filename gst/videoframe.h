// Maps a GstVideoFrame onto the core's non-owning FrameView.
#pragma once

#include <gst/video/video.h>

#include "frame.h"

namespace usvpose {

// The formats the element accepts, as a caps format list.
#define USVPOSE_VIDEO_FORMATS \
  "{ I420, NV12, BGR, RGB, BGRx, RGBx, xBGR, xRGB, BGRA, RGBA, Y444, Y42B, NV21, GRAY8 }"

// Views `frame`'s planes (with their strides) as cv::Mats; writes through them
// change the frame.
FrameView frame_view(GstVideoFrame *frame);

}  // namespace usvpose
