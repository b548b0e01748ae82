// Drawing the pose into a frame, and the debug views, in every format.
#pragma once

#include <optional>

#include <opencv2/core.hpp>
#include <gst/usvpose/usvposemeta.h>
#include <gst/video/video-overlay-composition.h>

#include "frame.h"

namespace usvpose {

enum OverlayFlags : unsigned {
  OVERLAY_CROSSHAIR = 1 << 0,
  OVERLAY_SHAPE = 1 << 1,
  OVERLAY_AXIS = 1 << 2,
  OVERLAY_HEADING = 1 << 3,
  OVERLAY_LABEL = 1 << 4,
  OVERLAY_TARGET = 1 << 5,
};

// Draws `pose` into `view` (writing the frame); `box` draws the fitted box as
// a rectangle instead of an ellipse. Line widths and text scale with the frame.
// `target` (input pixels; the meta does not carry it) is marked with a
// circle and, while tracking, joined to the boat by a line (OVERLAY_TARGET).
void draw_overlay(const FrameView &view, const GstUsvPoseMeta &pose, unsigned flags, bool box,
                  const std::optional<cv::Point2d> &target = std::nullopt);

// The same drawing as overlay rectangles, for downstream elements that blend
// a GstVideoOverlayComposition themselves; nullptr when nothing is drawn.
// `canvas` is scratch memory kept between frames.
GstVideoOverlayComposition *overlay_composition(const GstUsvPoseMeta &pose, unsigned flags,
                                                bool box, int width, int height,
                                                cv::Mat &canvas,
                                                const std::optional<cv::Point2d> &target =
                                                    std::nullopt);

// Replaces the picture with `map` (CV_8UC1, frame size) shown as grey; an
// empty map gives black.
void show_map(const FrameView &view, const cv::Mat &map);

}  // namespace usvpose
