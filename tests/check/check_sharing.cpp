// Frames shared behind a tee: when usvpose draws nothing (overlay=0 and
// view=frame) it reads the frame without asking to write it, so GStreamer
// does not copy memory another branch holds; the pose meta is still attached
// (to a buffer of its own, not to the other branch's). When it draws, the
// picture after it changes and the other branch's does not. Both while
// playing, with the properties changed between frames. A shared frame it
// draws into is copied into memory it keeps: that memory is taken again
// once no buffer holds it, never while one does, and the pictures are those
// drawn into frames of their own; behind a real H.264 decoder too.
#include "check_common.h"

#include <algorithm>
#include <cstring>

#include <gst/app/gstappsink.h>
#include <gst/app/gstappsrc.h>

using namespace check;

namespace {

const synth::Ellipse kBoat = ellipse(320.37, 240.61, 40, 16, 0.4);

// appsrc ! tee, one branch through usvpose (thresholding: a pose from the
// first frame), one straight to a sink. No queues: the tee pushes the same
// buffer down both branches in turn, so it is shared (not writable) while
// usvpose has it. The sinks don't wait for a preroll (async=false), so the
// pipeline is playing before the first frame.
struct Tee {
  GstElement *pipeline = nullptr, *src = nullptr, *pose = nullptr, *after = nullptr,
             *plain = nullptr;

  Tee() {
    const std::string caps = caps_string("BGR", kWidth, kHeight);
    pipeline = launch("appsrc name=src format=time caps=\"" + caps +
                      "\" ! tee name=t "
                      "t. ! usvpose name=pose algorithm=thresholding overlay=0 "
                      "! appsink name=after sync=false async=false "
                      "t. ! appsink name=plain sync=false async=false");
    src = gst_bin_get_by_name(GST_BIN(pipeline), "src");
    pose = gst_bin_get_by_name(GST_BIN(pipeline), "pose");
    after = gst_bin_get_by_name(GST_BIN(pipeline), "after");
    plain = gst_bin_get_by_name(GST_BIN(pipeline), "plain");
    fail_unless(gst_element_set_state(pipeline, GST_STATE_PLAYING) != GST_STATE_CHANGE_FAILURE);
    GstState state;
    fail_unless_equals_int(gst_element_get_state(pipeline, &state, nullptr, 30 * GST_SECOND),
                           GST_STATE_CHANGE_SUCCESS);
    fail_unless_equals_int(state, GST_STATE_PLAYING);
  }

  ~Tee() {
    gst_element_set_state(pipeline, GST_STATE_NULL);
    for (GstElement *e : {src, pose, after, plain, pipeline}) gst_object_unref(e);
  }
};

// One frame through both branches.
struct Outcome {
  GstSample *after = nullptr, *plain = nullptr;
  const guint8 *after_data = nullptr, *plain_data = nullptr;  // the memory's pixels
  std::vector<guint8> after_bytes, plain_bytes;

  ~Outcome() {
    if (after) gst_sample_unref(after);
    if (plain) gst_sample_unref(plain);
  }
  GstBuffer *after_buffer() const { return gst_sample_get_buffer(after); }
  GstBuffer *plain_buffer() const { return gst_sample_get_buffer(plain); }
};

const guint8 *data_of(GstBuffer *buf) {
  fail_unless_equals_int(gst_buffer_n_memory(buf), 1);
  GstMapInfo map;
  fail_unless(gst_buffer_map(buf, &map, GST_MAP_READ));
  const guint8 *data = map.data;
  gst_buffer_unmap(buf, &map);
  return data;
}

void push(Tee &t, const cv::Mat &picture, guint64 index, Outcome &out) {
  fail_unless_equals_int(
      gst_app_src_push_buffer(GST_APP_SRC(t.src), bgr_buffer(picture, index * kFrameDuration)),
      GST_FLOW_OK);
  out.after = gst_app_sink_try_pull_sample(GST_APP_SINK(t.after), 60 * GST_SECOND);
  fail_unless(out.after != nullptr, "frame %" G_GUINT64_FORMAT ": nothing after usvpose", index);
  out.plain = gst_app_sink_try_pull_sample(GST_APP_SINK(t.plain), 60 * GST_SECOND);
  fail_unless(out.plain != nullptr, "frame %" G_GUINT64_FORMAT ": nothing on the plain branch",
              index);
  out.after_data = data_of(out.after_buffer());
  out.plain_data = data_of(out.plain_buffer());
  out.after_bytes = bytes_of(out.after_buffer());
  out.plain_bytes = bytes_of(out.plain_buffer());
  // The other branch never sees usvpose's meta: it went onto a buffer of
  // usvpose's own.
  fail_unless(gst_buffer_get_meta(out.plain_buffer(), GST_USV_POSE_META_API_TYPE) == nullptr,
              "frame %" G_GUINT64_FORMAT ": the pose meta is on the other branch's buffer", index);
}

std::vector<guint8> picture_bytes(const cv::Mat &picture) {
  GstBuffer *b = bgr_buffer(picture);
  std::vector<guint8> out = bytes_of(b);
  gst_buffer_unref(b);
  return out;
}

size_t differing(const std::vector<guint8> &a, const std::vector<guint8> &b) {
  fail_unless_equals_uint64(a.size(), b.size());
  size_t n = 0;
  for (size_t i = 0; i < a.size(); ++i) n += a[i] != b[i];
  return n;
}

// Drawing nothing: the same memory on both branches, the pixels untouched,
// the pose attached.
void expect_shared(const Outcome &o, const std::vector<guint8> &input, guint64 frame,
                   const char *what) {
  g_print("%s: after usvpose %p, other branch %p\n", what, (const void *)o.after_data,
          (const void *)o.plain_data);
  fail_unless(o.after_data == o.plain_data,
              "%s: usvpose draws nothing, yet the frame after it is a copy (%p, the other "
              "branch's is %p)",
              what, (const void *)o.after_data, (const void *)o.plain_data);
  fail_unless_equals_uint64(differing(o.after_bytes, input), 0);
  const GstUsvPoseMeta m = pose_of(o.after_buffer());
  fail_unless_equals_uint64(m.frame, frame);
  fail_unless_equals_int(m.state, GST_USV_POSE_STATE_TRACKING);
}

// Drawing: the picture after usvpose changed, the other branch's did not.
void expect_drawn(const Outcome &o, const std::vector<guint8> &input, guint64 frame,
                  const char *what) {
  const size_t changed = differing(o.after_bytes, input);
  g_print("%s: %zu bytes drawn; after usvpose %p, other branch %p\n", what, changed,
          (const void *)o.after_data, (const void *)o.plain_data);
  fail_unless(changed > 100, "%s: only %zu bytes changed after usvpose", what, changed);
  fail_unless_equals_uint64(differing(o.plain_bytes, input), 0);
  fail_unless(o.after_data != o.plain_data, "%s: drawn into the other branch's memory", what);
  const GstUsvPoseMeta m = pose_of(o.after_buffer());
  fail_unless_equals_uint64(m.frame, frame);
  fail_unless_equals_int(m.state, GST_USV_POSE_STATE_TRACKING);
}

}  // namespace

GST_START_TEST(test_nothing_drawn_nothing_copied) {
  Tee t;
  const cv::Mat picture = synth::scene(cv::Size(kWidth, kHeight), kBoat, 5);
  const std::vector<guint8> input = picture_bytes(picture);
  for (guint64 i = 0; i < 3; ++i) {
    Outcome o;
    push(t, picture, i, o);
    expect_shared(o, input, i, ("overlay=0, frame " + std::to_string(i)).c_str());
  }
}
GST_END_TEST;

GST_START_TEST(test_drawing_while_playing) {
  Tee t;
  const cv::Mat picture = synth::scene(cv::Size(kWidth, kHeight), kBoat, 6);
  const std::vector<guint8> input = picture_bytes(picture);
  guint64 i = 0;
  {
    Outcome o;
    push(t, picture, i, o);
    expect_shared(o, input, i++, "overlay=0");
  }
  gst_util_set_object_arg(G_OBJECT(t.pose), "overlay", "crosshair+shape+axis");
  {
    Outcome o;
    push(t, picture, i, o);
    expect_drawn(o, input, i++, "overlay=crosshair+shape+axis");
  }
  gst_util_set_object_arg(G_OBJECT(t.pose), "overlay", "0");
  gst_util_set_object_arg(G_OBJECT(t.pose), "view", "mask");
  {
    Outcome o;
    push(t, picture, i, o);
    expect_drawn(o, input, i++, "overlay=0 view=mask");
  }
  gst_util_set_object_arg(G_OBJECT(t.pose), "view", "frame");
  {
    Outcome o;
    push(t, picture, i, o);
    expect_shared(o, input, i++, "overlay=0 view=frame again");
  }
}
GST_END_TEST;

// Every frame drawn: behind the tee (copied into kept memory) and alone
// (drawn into the frame's own memory), the same pictures; a frame still
// held keeps its pixels while later frames are drawn; memory is taken
// again, and after the frames shrink, only memory of their size.
GST_START_TEST(test_drawn_copies_reuse_memory) {
  Tee t;
  gst_util_set_object_arg(G_OBJECT(t.pose), "overlay", "crosshair+shape+axis");
  GstElement *alone = launch("appsrc name=src format=time caps=\"" +
                             caps_string("BGR", kWidth, kHeight) +
                             "\" ! usvpose algorithm=thresholding overlay=crosshair+shape+axis "
                             "! appsink name=out sync=false async=false");
  GstElement *alone_src = gst_bin_get_by_name(GST_BIN(alone), "src");
  GstElement *alone_out = gst_bin_get_by_name(GST_BIN(alone), "out");
  fail_unless(gst_element_set_state(alone, GST_STATE_PLAYING) != GST_STATE_CHANGE_FAILURE);

  constexpr int kFrames = 12;
  std::vector<const guint8 *> blocks;
  Outcome held;  // frame 2, kept until the end
  std::vector<guint8> held_bytes;
  for (guint64 i = 0; i < kFrames; ++i) {
    const cv::Mat picture = synth::scene(
        cv::Size(kWidth, kHeight), ellipse(200.0 + 15.0 * i, 240.61 - 5.0 * i, 40, 16, 0.1 * i),
        7);
    const std::vector<guint8> input = picture_bytes(picture);
    Outcome o;
    push(t, picture, i, o);
    expect_drawn(o, input, i, ("frame " + std::to_string(i)).c_str());
    fail_unless_equals_int(gst_app_src_push_buffer(GST_APP_SRC(alone_src),
                                                   bgr_buffer(picture, i * kFrameDuration)),
                           GST_FLOW_OK);
    GstSample *a = gst_app_sink_try_pull_sample(GST_APP_SINK(alone_out), 60 * GST_SECOND);
    fail_unless(a != nullptr, "frame %" G_GUINT64_FORMAT ": nothing from usvpose alone", i);
    fail_unless_equals_uint64(differing(o.after_bytes, bytes_of(gst_sample_get_buffer(a))), 0);
    gst_sample_unref(a);
    if (std::find(blocks.begin(), blocks.end(), o.after_data) == blocks.end())
      blocks.push_back(o.after_data);
    if (i == 2) {
      std::swap(held.after, o.after);
      std::swap(held.plain, o.plain);
      held_bytes = o.after_bytes;
    }
  }
  fail_unless_equals_uint64(differing(bytes_of(held.after_buffer()), held_bytes), 0);
  // The appsink's last sample, the frame held and the one being drawn: a
  // few blocks, not one a frame.
  g_print("%d frames drawn into %zu blocks of memory\n", kFrames, blocks.size());
  fail_unless(blocks.size() <= 4, "%zu blocks of memory for %d frames", blocks.size(), kFrames);

  // Smaller frames: the blocks of the larger ones are let go of as they come
  // free, not kept for frames of a quarter their size.
  const cv::Size small(kWidth / 2, kHeight / 2);
  GstCaps *caps = gst_caps_from_string(caps_string("BGR", small.width, small.height).c_str());
  g_object_set(t.src, "caps", caps, nullptr);
  gst_caps_unref(caps);
  for (guint64 i = kFrames; i < kFrames + 6; ++i) {
    const cv::Mat picture = synth::scene(small, ellipse(100.0 + 5.0 * (i - kFrames), 120.3, 20, 8, 0.3), 8);
    Outcome o;
    push(t, picture, i, o);
    expect_drawn(o, picture_bytes(picture), i, ("small frame " + std::to_string(i)).c_str());
    const gsize size = gst_buffer_get_size(o.after_buffer());
    const gsize block = gst_buffer_peek_memory(o.after_buffer(), 0)->maxsize;
    if (i >= kFrames + 3)
      fail_unless(block <= 2 * size, "frame %" G_GUINT64_FORMAT ": a block of %zu bytes for %zu",
                  i, (size_t)block, (size_t)size);
  }

  gst_element_set_state(alone, GST_STATE_NULL);
  for (GstElement *e : {alone_src, alone_out, alone}) gst_object_unref(e);
}
GST_END_TEST;

// Behind a real H.264 decoder, which still holds the frames it pushed (its
// references among them), and a tee: the frames usvpose draws into are the
// decoded pictures with the overlay, the same as the same pictures in
// memory of their own drawn into, and the other branch's pictures have no
// drawing (a drawing that reached the decoder's frames would show there, and
// in the frames decoded from them). One decode feeds both branches: two
// encodes of the same frames need not give the same stream.
GST_START_TEST(test_decoded_frames_drawn_in_a_copy) {
  std::vector<cv::Mat> pictures;
  for (int i = 0; i < 20; ++i)
    pictures.push_back(synth::scene(cv::Size(kWidth, kHeight),
                                    ellipse(220.4 + 9.0 * i, 240.61 - 3.0 * i, 40, 16, 0.05 * i),
                                    9));
  const std::string to_bgr = "videoconvert ! video/x-raw,format=BGR ! appsink name=out "
                             "sync=false async=false";
  std::vector<std::vector<GstSample *>> got = run_pipeline(
      launch("appsrc name=src format=time caps=\"" + caps_string("BGR", kWidth, kHeight) +
             "\" ! videoconvert ! video/x-raw,format=I420 ! x264enc speed-preset=ultrafast "
             "key-int-max=30 bframes=0 ! h264parse ! avdec_h264 ! tee name=t "
             "t. ! usvpose algorithm=thresholding ! " + to_bgr +
             " t. ! appsink name=plain sync=false async=false"),
      pictures, {"out", "plain"});
  const std::vector<GstSample *> &drawn = got[0], &plain = got[1];
  fail_unless_equals_uint64(drawn.size(), pictures.size());
  fail_unless_equals_uint64(plain.size(), pictures.size());
  // The other branch's decoded pictures, each in memory of its own, drawn
  // into.
  gchar *caps_str = gst_caps_to_string(gst_sample_get_caps(plain[0]));
  GstElement *alone = launch(std::string("appsrc name=src format=time caps=\"") + caps_str +
                             "\" ! usvpose algorithm=thresholding ! " + to_bgr);
  g_free(caps_str);
  GstElement *src = gst_bin_get_by_name(GST_BIN(alone), "src");
  GstElement *out = gst_bin_get_by_name(GST_BIN(alone), "out");
  fail_unless(gst_element_set_state(alone, GST_STATE_PLAYING) != GST_STATE_CHANGE_FAILURE);
  for (size_t i = 0; i < plain.size(); ++i) {
    GstBuffer *own = gst_buffer_copy_deep(gst_sample_get_buffer(plain[i]));
    fail_unless_equals_int(gst_app_src_push_buffer(GST_APP_SRC(src), own), GST_FLOW_OK);
    GstSample *a = gst_app_sink_try_pull_sample(GST_APP_SINK(out), 60 * GST_SECOND);
    fail_unless(a != nullptr, "frame %zu: nothing from usvpose on its own memory", i);
    const size_t changed = differing(bytes_of(gst_sample_get_buffer(drawn[i])),
                                     bytes_of(gst_sample_get_buffer(a)));
    fail_unless(changed == 0,
                "frame %zu: %zu bytes differ between the decoder's frame drawn into and the "
                "same picture drawn into its own memory",
                i, changed);
    fail_unless_equals_int(pose_of(gst_sample_get_buffer(a)).state, GST_USV_POSE_STATE_TRACKING);
    gst_sample_unref(a);
  }
  gst_element_set_state(alone, GST_STATE_NULL);
  for (GstElement *e : {src, out, alone}) gst_object_unref(e);
  for (const std::vector<GstSample *> &v : got)
    for (GstSample *x : v) gst_sample_unref(x);
}
GST_END_TEST;

// An I420 frame in three memories, one a plane, with a video meta, behind
// the tee: drawn into, it keeps its three memories (the map copies them one
// by one, as a video meta that maps its planes apart needs), and the other
// branch's planes are untouched.
GST_START_TEST(test_drawn_frame_in_planes) {
  Tee t;
  gst_util_set_object_arg(G_OBJECT(t.pose), "overlay", "crosshair+shape+axis");
  GstCaps *caps = gst_caps_from_string(caps_string("I420", kWidth, kHeight).c_str());
  g_object_set(t.src, "caps", caps, nullptr);
  gst_caps_unref(caps);
  const cv::Mat picture = synth::scene(cv::Size(kWidth, kHeight), kBoat, 10);
  cv::Mat i420;
  cv::cvtColor(picture, i420, cv::COLOR_BGR2YUV_I420);
  const gsize luma = gsize(kWidth) * kHeight, chroma = luma / 4;
  const gsize sizes[3] = {luma, chroma, chroma};
  GstBuffer *buf = gst_buffer_new();
  gsize offset = 0;
  for (gsize size : sizes) {
    GstMemory *mem = gst_allocator_alloc(nullptr, size, nullptr);
    GstMapInfo map;
    fail_unless(gst_memory_map(mem, &map, GST_MAP_WRITE));
    memcpy(map.data, i420.data + offset, size);
    gst_memory_unmap(mem, &map);
    gst_buffer_append_memory(buf, mem);
    offset += size;
  }
  gsize offsets[4] = {0, luma, luma + chroma, 0};
  gint strides[4] = {kWidth, kWidth / 2, kWidth / 2, 0};
  gst_buffer_add_video_meta_full(buf, GST_VIDEO_FRAME_FLAG_NONE, GST_VIDEO_FORMAT_I420, kWidth,
                                 kHeight, 3, offsets, strides);
  GST_BUFFER_PTS(buf) = 0;
  const std::vector<guint8> input = bytes_of(buf);
  fail_unless_equals_int(gst_app_src_push_buffer(GST_APP_SRC(t.src), buf), GST_FLOW_OK);
  GstSample *after = gst_app_sink_try_pull_sample(GST_APP_SINK(t.after), 60 * GST_SECOND);
  GstSample *plain = gst_app_sink_try_pull_sample(GST_APP_SINK(t.plain), 60 * GST_SECOND);
  fail_unless(after != nullptr && plain != nullptr, "a branch gave nothing");
  GstBuffer *a = gst_sample_get_buffer(after), *b = gst_sample_get_buffer(plain);
  fail_unless_equals_int(gst_buffer_n_memory(a), 3);
  fail_unless_equals_uint64(differing(bytes_of(b), input), 0);
  const size_t changed = differing(bytes_of(a), input);
  fail_unless(changed > 100, "only %zu bytes drawn", changed);
  fail_unless_equals_int(pose_of(a).state, GST_USV_POSE_STATE_TRACKING);
  gst_sample_unref(after);
  gst_sample_unref(plain);
}
GST_END_TEST;

static Suite *usvpose_sharing_suite(void) {
  Suite *s = suite_create("usvpose-sharing");
  TCase *tc = tcase_create("general");
  suite_add_tcase(s, tc);
  tcase_add_test(tc, test_nothing_drawn_nothing_copied);
  tcase_add_test(tc, test_drawing_while_playing);
  tcase_add_test(tc, test_drawn_copies_reuse_memory);
  tcase_add_test(tc, test_decoded_frames_drawn_in_a_copy);
  tcase_add_test(tc, test_drawn_frame_in_planes);
  return s;
}

GST_CHECK_MAIN(usvpose_sharing);
