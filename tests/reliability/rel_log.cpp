// Reliability: the pose log when the file system says no. Paths that can't
// be opened, /dev/full, a disk that fills up in the middle of a stream, a
// process killed while writing; and one line per buffer, always.
#include "rel_common.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>

using namespace rel;

namespace {

const cv::Size kSize(160, 120);

// Boat, boat, water, boat, boat, water, ...
GstBuffer *small_frame(guint i) {
  const cv::Mat bgr = (i % 3 == 2) ? synth::water(kSize, i)
                                   : synth::scene(kSize, ellipse(80.3, 60.6, 20, 8, 0.3), i);
  return bgr_buffer(bgr, i * kFrameDuration);
}

// The element alone (no harness, which asserts on failed state changes),
// with its own bus.
struct Bare {
  GstElement *e;
  GstBus *bus;
  explicit Bare(const std::string &log) : e(new_usvpose()), bus(attach_bus(e)) {
    g_object_set(e, "pose-log", log.c_str(), nullptr);
  }
  ~Bare() {
    fail_unless_equals_int(gst_element_set_state(e, GST_STATE_NULL), GST_STATE_CHANGE_SUCCESS);
    gst_object_unref(e);
    release_bus(bus);
  }
};

void expect_open_failure(const std::string &path, const char *why) {
  Bare b(path);
  const int fds = open_fds();
  fail_unless_equals_int(gst_element_set_state(b.e, GST_STATE_PAUSED), GST_STATE_CHANGE_FAILURE);
  const auto msgs = errors_and_warnings(b.bus);
  fail_unless_equals_int(msgs.size(), 1);
  expect_message(msgs[0], GST_MESSAGE_ERROR, GST_OBJECT(b.e), GST_RESOURCE_ERROR,
                 GST_RESOURCE_ERROR_OPEN_WRITE,
                 "Could not open the pose log \"" + path + "\" for writing.");
  fail_unless(msgs[0].debug.find(why) != std::string::npos, "debug '%s' lacks '%s'",
              msgs[0].debug.c_str(), why);
  // The element is not stuck: back to NULL, and it works with a good path.
  fail_unless_equals_int(gst_element_set_state(b.e, GST_STATE_NULL), GST_STATE_CHANGE_SUCCESS);
  fail_unless_equals_int(open_fds(), fds);
}

// Runs `fn` with the effective uid of nobody when root (root ignores
// permissions), restoring it after.
template <typename Fn>
void as_unprivileged(Fn fn) {
  const bool root = geteuid() == 0;
  if (root) fail_unless(seteuid(65534) == 0, "seteuid: %s", g_strerror(errno));
  fn();
  if (root) fail_unless(seteuid(0) == 0, "seteuid back: %s", g_strerror(errno));
}

}  // namespace

/* ---- paths that can't be opened ---- */

GST_START_TEST(test_log_paths_that_cannot_be_opened) {
  TempDir dir;
  fail_unless(chmod(dir.path.c_str(), 0755) == 0);
  expect_open_failure(dir.file("missing/poses.jsonl"), "No such file or directory");
  expect_open_failure(dir.file("missing/deeper/poses.jsonl"), "No such file or directory");
  expect_open_failure(dir.path, "Is a directory");
  expect_open_failure(dir.path + "/", "Is a directory");
  // A file where a directory should be.
  const std::string plain = dir.file("plain");
  g_file_set_contents(plain.c_str(), "x", 1, nullptr);
  expect_open_failure(plain + "/poses.jsonl", "Not a directory");
  // No permission: a read-only directory, and a read-only file.
  const std::string ro = dir.file("read-only");
  fail_unless(g_mkdir(ro.c_str(), 0555) == 0);
  const std::string ro_file = dir.file("read-only-file.jsonl");
  g_file_set_contents(ro_file.c_str(), "keep\n", -1, nullptr);
  fail_unless(chmod(ro_file.c_str(), 0444) == 0);
  as_unprivileged([&] {
    expect_open_failure(ro + "/poses.jsonl", "Permission denied");
    expect_open_failure(ro_file, "Permission denied");
  });
  // The read-only file was not truncated.
  fail_unless(read_file(ro_file) == "keep\n");

  // After all that, a good path works: one line per frame.
  const std::string good = dir.file("good.jsonl");
  GstHarness *h = usvpose_harness(
      [&](GstElement *el) { g_object_set(el, "pose-log", good.c_str(), nullptr); },
      caps_string("BGR", kSize.width, kSize.height));
  for (guint i = 0; i < 4; ++i) gst_buffer_unref(push_pull(h, small_frame(i)));
  gst_harness_teardown(h);
  fail_unless_equals_int(read_log(good).size(), 4);
}
GST_END_TEST;

GST_START_TEST(test_log_empty_name_is_no_log) {
  GstElement *e = new_usvpose();
  g_object_set(e, "pose-log", "", nullptr);
  gchar *s = nullptr;
  g_object_get(e, "pose-log", &s, nullptr);
  fail_unless(s == nullptr, "pose-log \"\" reads back as \"%s\"", s);
  g_object_set(e, "pose-log", nullptr, nullptr);
  const int fds = open_fds();
  fail_unless_equals_int(gst_element_set_state(e, GST_STATE_PAUSED), GST_STATE_CHANGE_SUCCESS);
  fail_unless_equals_int(open_fds(), fds);
  fail_unless_equals_int(gst_element_set_state(e, GST_STATE_NULL), GST_STATE_CHANGE_SUCCESS);
  gst_object_unref(e);
}
GST_END_TEST;

/* ---- /dev/full ---- */

GST_START_TEST(test_log_dev_full) {
  GstBus *bus = gst_bus_new();
  GstHarness *h = logging_harness("/dev/full", bus, kSize);
  // Every buffer fails: none goes downstream without its line, and each
  // failure is an error naming the file and the reason.
  for (guint i = 0; i < 3; ++i) {
    fail_unless_equals_int(gst_harness_push(h, small_frame(i)), GST_FLOW_ERROR);
    fail_unless(gst_harness_try_pull(h) == nullptr, "a buffer went on without its log line");
    const auto msgs = errors_and_warnings(bus);
    fail_unless_equals_int(msgs.size(), 1);
    expect_message(msgs[0], GST_MESSAGE_ERROR, GST_OBJECT(h->element), GST_RESOURCE_ERROR,
                   GST_RESOURCE_ERROR_WRITE, "Could not write to the pose log \"/dev/full\".");
    fail_unless(msgs[0].debug.find("No space left on device") != std::string::npos, "%s",
                msgs[0].debug.c_str());
  }
  // Stopping is clean: nothing more to report, the state change succeeds.
  gst_harness_teardown(h);
  fail_unless_equals_int(errors_and_warnings(bus).size(), 0);
  release_bus(bus);
}
GST_END_TEST;

/* ---- the disk fills up in the middle of a stream ---- */

GST_START_TEST(test_log_disk_full_mid_stream_keeps_whole_lines) {
  TempDir dir;
  const std::string log = dir.file("full.jsonl");
  GstBus *bus = gst_bus_new();
  GstHarness *h = logging_harness(log, bus, kSize);
  for (guint i = 0; i < 5; ++i) gst_buffer_unref(push_pull(h, small_frame(i)));
  const std::string before = read_file(log);
  fail_unless_equals_int(read_log(log).size(), 5);

  // The file may grow 40 bytes more: the next line (longer) can't be
  // written whole. RLIMIT_FSIZE stands in for a full disk (EFBIG for
  // ENOSPC); only the push runs under it.
  struct rlimit old_limit;
  fail_unless(getrlimit(RLIMIT_FSIZE, &old_limit) == 0);
  struct rlimit limit = old_limit;
  limit.rlim_cur = before.size() + 40;
  signal(SIGXFSZ, SIG_IGN);
  GstBuffer *next = small_frame(5);
  setrlimit(RLIMIT_FSIZE, &limit);
  const GstFlowReturn flow = gst_harness_push(h, next);
  setrlimit(RLIMIT_FSIZE, &old_limit);
  signal(SIGXFSZ, SIG_DFL);
  fail_unless_equals_int(flow, GST_FLOW_ERROR);
  fail_unless(gst_harness_try_pull(h) == nullptr);
  auto msgs = errors_and_warnings(bus);
  fail_unless_equals_int(msgs.size(), 1);
  expect_message(msgs[0], GST_MESSAGE_ERROR, GST_OBJECT(h->element), GST_RESOURCE_ERROR,
                 GST_RESOURCE_ERROR_WRITE, "Could not write to the pose log \"" + log + "\".");
  fail_unless(msgs[0].debug.find("File too large") != std::string::npos, "%s",
              msgs[0].debug.c_str());
  // The file holds the whole lines written before, and no torn line.
  fail_unless(read_file(log) == before, "after the failure the log is %zu bytes, was %zu",
              read_file(log).size(), before.size());

  // Space again: the log stays as it was (no line after a gap); every
  // further buffer fails too, until the element is restarted.
  fail_unless_equals_int(gst_harness_push(h, small_frame(6)), GST_FLOW_ERROR);
  msgs = errors_and_warnings(bus);
  fail_unless_equals_int(msgs.size(), 1);
  expect_message(msgs[0], GST_MESSAGE_ERROR, GST_OBJECT(h->element), GST_RESOURCE_ERROR,
                 GST_RESOURCE_ERROR_WRITE, "Could not write to the pose log");
  gst_harness_teardown(h);
  fail_unless_equals_int(errors_and_warnings(bus).size(), 0);
  release_bus(bus);
  fail_unless(read_file(log) == before);
  for (const LogLine &l : read_log(log)) fail_unless(l.frame < 5);
}
GST_END_TEST;

/* ---- killed while writing ---- */

GST_START_TEST(test_log_survives_sigkill) {
  // The log is flushed per line: a process killed after k buffers leaves k
  // whole lines.
  TempDir dir;
  const std::string log = dir.file("killed.jsonl");
  const guint k = 7;
  const pid_t pid = fork();
  fail_if(pid < 0);
  if (pid == 0) {
    static GstHarness *h;  // static: still reachable when the kill comes (valgrind)
    h = usvpose_harness(
        [&](GstElement *el) { g_object_set(el, "pose-log", log.c_str(), nullptr); },
        caps_string("BGR", kSize.width, kSize.height));
    for (guint i = 0; i < k; ++i) {
      if (gst_harness_push(h, small_frame(i)) != GST_FLOW_OK) _exit(3);
      GstBuffer *out = gst_harness_pull(h);
      if (!out) _exit(4);
      gst_buffer_unref(out);
    }
    raise(SIGKILL);
    _exit(5);
  }
  int status = 0;
  fail_unless_equals_int(waitpid(pid, &status, 0), pid);
  fail_unless(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL, "child status %d", status);
  const auto lines = read_log(log);
  fail_unless_equals_int(lines.size(), k);
  for (guint i = 0; i < k; ++i) {
    fail_unless_equals_uint64(lines[i].frame, i);
    fail_unless(lines[i].pts && *lines[i].pts == i * kFrameDuration);
  }
}
GST_END_TEST;

/* ---- one line per buffer ---- */

GST_START_TEST(test_log_one_line_per_buffer) {
  TempDir dir;
  const std::string log = dir.file("count.jsonl");
  GstHarness *h = usvpose_harness(
      [&](GstElement *el) {
        g_object_set(el, "pose-log", log.c_str(), "post-messages", TRUE, nullptr);
      },
      caps_string("BGR", kSize.width, kSize.height));
  const guint n = 500;
  guint tracking = 0;
  for (guint i = 0; i < n; ++i) {
    GstBuffer *out = push_pull(h, small_frame(i));
    tracking += pose_of(out).state == GST_USV_POSE_STATE_TRACKING;
    gst_buffer_unref(out);
  }
  gst_harness_teardown(h);
  const auto lines = read_log(log);
  fail_unless_equals_int(lines.size(), n);
  guint logged_tracking = 0;
  for (guint i = 0; i < n; ++i) {
    fail_unless_equals_uint64(lines[i].frame, i);
    fail_unless(lines[i].pts && *lines[i].pts == i * kFrameDuration);
    logged_tracking += lines[i].state == "tracking";
  }
  fail_unless_equals_int(logged_tracking, tracking);
  fail_unless(tracking > 0 && tracking < n);
}
GST_END_TEST;

static Suite *reliability_log_suite(void) {
  Suite *s = suite_create("usvpose-reliability-log");
  TCase *tc = tcase_create("log");
  tcase_set_timeout(tc, 300);
  suite_add_tcase(s, tc);
  tcase_add_test(tc, test_log_paths_that_cannot_be_opened);
  tcase_add_test(tc, test_log_empty_name_is_no_log);
  tcase_add_test(tc, test_log_dev_full);
  tcase_add_test(tc, test_log_disk_full_mid_stream_keeps_whole_lines);
  tcase_add_test(tc, test_log_survives_sigkill);
  tcase_add_test(tc, test_log_one_line_per_buffer);
  return s;
}

GST_CHECK_MAIN(reliability_log);
