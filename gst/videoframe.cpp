#include "videoframe.h"

#include <stdexcept>

namespace usvpose {

namespace {

PixelFormat pixel_format(GstVideoFormat f) {
  switch (f) {
    case GST_VIDEO_FORMAT_I420: return PixelFormat::I420;
    case GST_VIDEO_FORMAT_NV12: return PixelFormat::NV12;
    case GST_VIDEO_FORMAT_BGR: return PixelFormat::BGR;
    case GST_VIDEO_FORMAT_RGB: return PixelFormat::RGB;
    case GST_VIDEO_FORMAT_BGRx: return PixelFormat::BGRx;
    case GST_VIDEO_FORMAT_RGBx: return PixelFormat::RGBx;
    case GST_VIDEO_FORMAT_xBGR: return PixelFormat::xBGR;
    case GST_VIDEO_FORMAT_xRGB: return PixelFormat::xRGB;
    case GST_VIDEO_FORMAT_BGRA: return PixelFormat::BGRA;
    case GST_VIDEO_FORMAT_RGBA: return PixelFormat::RGBA;
    case GST_VIDEO_FORMAT_Y444: return PixelFormat::Y444;
    case GST_VIDEO_FORMAT_Y42B: return PixelFormat::Y42B;
    case GST_VIDEO_FORMAT_NV21: return PixelFormat::NV21;
    case GST_VIDEO_FORMAT_GRAY8: return PixelFormat::GRAY8;
    default: break;
  }
  throw std::invalid_argument(std::string("unsupported video format ") +
                              gst_video_format_to_string(f));
}

cv::Mat plane(GstVideoFrame *frame, int plane, int component, int type) {
  return cv::Mat(GST_VIDEO_FRAME_COMP_HEIGHT(frame, component),
                 GST_VIDEO_FRAME_COMP_WIDTH(frame, component), type,
                 GST_VIDEO_FRAME_PLANE_DATA(frame, plane),
                 size_t(GST_VIDEO_FRAME_PLANE_STRIDE(frame, plane)));
}

}  // namespace

FrameView frame_view(GstVideoFrame *frame) {
  FrameView v;
  v.format = pixel_format(GST_VIDEO_FRAME_FORMAT(frame));
  v.width = GST_VIDEO_FRAME_WIDTH(frame);
  v.height = GST_VIDEO_FRAME_HEIGHT(frame);
  switch (v.format) {
    case PixelFormat::I420:
    case PixelFormat::Y42B:
    case PixelFormat::Y444:
      v.planes[0] = plane(frame, 0, 0, CV_8UC1);
      v.planes[1] = plane(frame, 1, 1, CV_8UC1);
      v.planes[2] = plane(frame, 2, 2, CV_8UC1);
      break;
    case PixelFormat::NV12:
    case PixelFormat::NV21:
      // Component 1 is U in both; the plane's width is the chroma width.
      v.planes[0] = plane(frame, 0, 0, CV_8UC1);
      v.planes[1] = plane(frame, 1, 1, CV_8UC2);
      break;
    default:
      v.planes[0] = plane(frame, 0, 0, CV_8UC(channels(v.format)));
      break;
  }
  const GstVideoColorimetry &c = frame->info.colorimetry;
  gdouble kr, kb;
  if (gst_video_color_matrix_get_Kr_Kb(c.matrix, &kr, &kb)) {
    v.matrix.kr = kr;
    v.matrix.kb = kb;
  }
  v.matrix.full_range = c.range == GST_VIDEO_COLOR_RANGE_0_255;
  return v;
}

bool SpareMemory::make_own(GstBuffer *buf) {
  if (gst_buffer_is_all_memory_writable(buf)) return true;
  // A frame in several memories (one a plane) may have a video meta that
  // maps them one by one: that is left to the map, which keeps them apart.
  if (gst_buffer_n_memory(buf) != 1) return false;
  const gsize size = gst_buffer_get_size(buf);
  if (size == 0) return false;
  // A block no buffer holds has only our reference; a block of the wrong
  // size (the caps changed: too small, or more than twice the frame) is let
  // go of when found so.
  GstMemory *mem = nullptr;
  for (auto it = blocks_.begin(); it != blocks_.end();) {
    GstMemory *b = *it;
    if (GST_MINI_OBJECT_REFCOUNT_VALUE(b) != 1) {
      ++it;
    } else if (b->maxsize < size || b->maxsize / 2 > size) {
      gst_memory_unref(b);
      it = blocks_.erase(it);
    } else {
      mem = b;
      break;
    }
  }
  // A few blocks cover what downstream holds at a time (a sink's last
  // frame, a queue); beyond that, memory that is not kept.
  constexpr size_t kMaxBlocks = 8;
  bool kept = mem != nullptr;
  if (!mem) {
    // Aligned as decoders align their frames (libav: 64 bytes).
    GstAllocationParams params;
    gst_allocation_params_init(&params);
    params.align = 63;
    mem = gst_allocator_alloc(nullptr, size, &params);
    if (!mem) return false;
    if (blocks_.size() < kMaxBlocks) {
      blocks_.push_back(mem);
      kept = true;
    }
  }
  gst_memory_resize(mem, 0, size);
  GstMapInfo to;
  if (!gst_memory_map(mem, &to, GST_MAP_WRITE)) {
    if (!kept) gst_memory_unref(mem);
    return false;
  }
  const gsize copied = gst_buffer_extract(buf, 0, to.data, size);
  gst_memory_unmap(mem, &to);
  if (copied != size) {
    if (!kept) gst_memory_unref(mem);
    return false;
  }
  // The buffer's reference; ours stays with the kept block.
  gst_buffer_replace_all_memory(buf, kept ? gst_memory_ref(mem) : mem);
  return true;
}

void SpareMemory::clear() {
  for (GstMemory *b : blocks_) gst_memory_unref(b);
  blocks_.clear();
}

}  // namespace usvpose
