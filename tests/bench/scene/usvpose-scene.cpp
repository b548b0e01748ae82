// usvpose-scene: renders one of the benchmark's named scenes (the rescue boat
// EMILY on water, seen from a drone) to DIR/NAME.mp4 (H.264 through
// GStreamer's x264enc) with its ground truth in DIR/NAME.gt.csv. See
// docs/scenes.md.

#include <gst/gst.h>

#include <cerrno>
#include <chrono>
#include <clocale>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>

#include <opencv2/imgproc.hpp>

#include "mp4writer.h"
#include "render.h"
#include "suite.h"

namespace {

const char *const kProgram = "usvpose-scene";

const char *const kUsage =
    "Usage: usvpose-scene --list | --describe\n"
    "       usvpose-scene NAME --out DIR [options]\n"
    "\n"
    "Renders the benchmark scene NAME to DIR/NAME.mp4 (H.264, 30 fps) and its\n"
    "ground truth to DIR/NAME.gt.csv, with the columns\n"
    "frame,visible,x,y,theta,heading,bx,by,bw,bh,area (the boat in the picture),\n"
    "ground_x,ground_y,ground_heading,ground_theta,speed,range (the boat on the\n"
    "water: m from the camera's nadir point, x forward along its yaw, y to the\n"
    "right; rad; m/s; m) and camera_pitch,camera_roll,camera_hfov,\n"
    "camera_altitude,camera_yaw (the camera as rendered, shake included:\n"
    "degrees, altitude in m) and camera_x,camera_y,world_x,world_y (the camera\n"
    "centre's and the boat's world x, y in m; world +x north, +y west, origin\n"
    "at 45 N 14 E); see docs/scenes.md.\n"
    "Everything is deterministic from the seed.\n"
    "\n"
    "  --list           print the suite's scene names, one per line\n"
    "  --describe       print each scene's name, frame count and summary\n"
    "  --out DIR        output folder (created when missing)\n"
    "  --width W        frame width, even, 32-7680 (default 1920)\n"
    "  --height H       frame height, even, 32-4320 (default 1080)\n"
    "  --frames N       number of frames (default: the scene's, a few hundred)\n"
    "  --seed S         seed, 0-4294967295 (default 1)\n"
    "  --bitrate KBPS   H.264 bitrate in kbit/s, 100-100000 (default: the scene's,\n"
    "                   2500-8000)\n"
    "  --png FRAME      also write frame FRAME as DIR/NAME.png\n"
    "  --png-width W    scale that PNG down to W pixels wide\n"
    "  --no-video       write only the CSV (and the PNG)\n"
    "  -h, --help       show this help\n";

[[noreturn]] void die_usage(const std::string &msg) {
  std::fprintf(stderr, "%s: %s\n\n%s", kProgram, msg.c_str(), kUsage);
  std::exit(2);
}

long long parse_int(const std::string &name, const std::string &v, long long lo, long long hi) {
  errno = 0;
  char *end = nullptr;
  const long long n = std::strtoll(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0' || errno != 0 || n < lo || n > hi)
    die_usage(name + ": expected an integer in [" + std::to_string(lo) + ", " +
              std::to_string(hi) + "], got '" + v + "'");
  return n;
}

struct Options {
  std::string scene, out;
  int width = 1920, height = 1080;
  int frames = -1, bitrate = -1, png = -1, png_width = -1;
  uint32_t seed = 1;
  bool list = false, describe = false, video = true;
};

Options parse_args(int argc, char **argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    std::string arg = argv[i], value;
    if (arg == "-h" || arg == "--help") {
      std::fputs(kUsage, stdout);
      std::exit(0);
    }
    if (arg == "--list") {
      o.list = true;
      continue;
    }
    if (arg == "--describe") {
      o.describe = true;
      continue;
    }
    if (arg == "--no-video") {
      o.video = false;
      continue;
    }
    if (arg.rfind("-", 0) != 0) {
      if (!o.scene.empty()) die_usage("more than one scene name: '" + o.scene + "', '" + arg + "'");
      o.scene = arg;
      continue;
    }
    bool has_value = false;
    const size_t eq = arg.find('=');
    if (arg.rfind("--", 0) == 0 && eq != std::string::npos) {
      value = arg.substr(eq + 1);
      arg = arg.substr(0, eq);
      has_value = true;
    }
    const bool known = arg == "--out" || arg == "--width" || arg == "--height" ||
                       arg == "--frames" || arg == "--seed" || arg == "--bitrate" ||
                       arg == "--png" || arg == "--png-width";
    if (!known) die_usage("unknown option '" + arg + "'");
    if (!has_value) {
      if (i + 1 >= argc) die_usage(arg + " needs a value");
      value = argv[++i];
    }
    if (arg == "--out") {
      if (value.empty()) die_usage("--out needs a folder");
      o.out = value;
    } else if (arg == "--width") {
      o.width = int(parse_int(arg, value, 32, 7680));
    } else if (arg == "--height") {
      o.height = int(parse_int(arg, value, 32, 4320));
    } else if (arg == "--frames") {
      o.frames = int(parse_int(arg, value, 1, 100000));
    } else if (arg == "--seed") {
      o.seed = uint32_t(parse_int(arg, value, 0, 4294967295LL));
    } else if (arg == "--bitrate") {
      o.bitrate = int(parse_int(arg, value, 100, 100000));
    } else if (arg == "--png") {
      o.png = int(parse_int(arg, value, 0, 100000));
    } else if (arg == "--png-width") {
      o.png_width = int(parse_int(arg, value, 16, 7680));
    }
  }
  if (o.list || o.describe) return o;
  if (o.scene.empty()) die_usage("no scene name (usvpose-scene --list names them)");
  if (o.out.empty()) die_usage("--out is required");
  if (o.width % 2 || o.height % 2) die_usage("--width and --height must be even (H.264 4:2:0)");
  return o;
}

}  // namespace

int main(int argc, char **argv) {
  using usvpose::scene::Frame;
  using usvpose::scene::Renderer;
  const Options o = parse_args(argc, argv);
  if (o.list || o.describe) {
    for (const std::string &n : usvpose::scene::scene_names()) {
      if (o.list) {
        std::printf("%s\n", n.c_str());
      } else {
        const auto s = usvpose::scene::make_scene(n, 1);
        std::printf("%-11s %4d frames  %s\n", n.c_str(), s->frames, s->summary.c_str());
      }
    }
    return 0;
  }
  auto scene = usvpose::scene::make_scene(o.scene, o.seed);
  if (!scene) {
    std::fprintf(stderr, "%s: unknown scene '%s'; the scenes are:\n", kProgram, o.scene.c_str());
    for (const std::string &n : usvpose::scene::scene_names()) std::fprintf(stderr, "  %s\n", n.c_str());
    return 2;
  }
  const int frames = o.frames > 0 ? o.frames : scene->frames;
  const int bitrate = o.bitrate > 0 ? o.bitrate : scene->bitrate_kbps;
  if (o.png >= frames) die_usage("--png " + std::to_string(o.png) + " is past the last frame");

  std::error_code ec;
  std::filesystem::create_directories(o.out, ec);
  if (ec) {
    std::fprintf(stderr, "%s: cannot create %s: %s\n", kProgram, o.out.c_str(), ec.message().c_str());
    return 1;
  }
  const std::string base = (std::filesystem::path(o.out) / o.scene).string();
  const std::string mp4 = base + ".mp4", csv = base + ".gt.csv", png = base + ".png";

  gst_init(&argc, &argv);
  std::setlocale(LC_NUMERIC, "C");
  const auto start = std::chrono::steady_clock::now();
  int rc = 0;
  FILE *gt = std::fopen(csv.c_str(), "w");
  if (!gt) {
    std::fprintf(stderr, "%s: cannot write %s: %s\n", kProgram, csv.c_str(), std::strerror(errno));
    return 1;
  }
  std::fputs(usvpose::scene::csv_header().c_str(), gt);
  {
    const cv::Size size(o.width, o.height);
    const Renderer renderer(*scene, size, o.seed);
    usvpose::synth::Mp4Writer writer(kProgram);
    usvpose::synth::Mp4Options mp4o;
    mp4o.fps = scene->fps;
    mp4o.bitrate_kbps = bitrate;
    mp4o.speed_preset = "faster";
    if (o.video && !writer.open(mp4, size, mp4o)) rc = 1;
    for (int i = 0; i < frames && rc == 0; ++i) {
      const Frame f = renderer.render(i);
      std::fputs(usvpose::scene::csv_row(i, f.truth, f.ground).c_str(), gt);
      if (o.video && !writer.push(f.bgr, i)) rc = 1;
      if (i == o.png) {
        cv::Mat pic = f.bgr;
        if (o.png_width > 0 && o.png_width < pic.cols) {
          const int h = std::max(2, int(std::lround(double(pic.rows) * o.png_width / pic.cols)));
          cv::resize(f.bgr, pic, cv::Size(o.png_width, h), 0, 0, cv::INTER_AREA);
        }
        if (!usvpose::synth::write_png(png, pic, kProgram)) rc = 1;
      }
    }
    if (rc == 0 && o.video && !writer.finish()) rc = 1;
  }
  if (std::fclose(gt) != 0) {
    std::fprintf(stderr, "%s: writing %s failed\n", kProgram, csv.c_str());
    rc = 1;
  }
  const double secs =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (rc == 0)
    std::fprintf(stderr, "%s: %s: %d frames (%dx%d, %d fps%s) to %s%s in %.1f s\n", kProgram,
                 o.scene.c_str(), frames, o.width, o.height, scene->fps,
                 o.video ? (", " + std::to_string(bitrate) + " kbit/s").c_str() : "",
                 o.video ? (mp4 + " and ").c_str() : "", csv.c_str(), secs);
  else
    std::fprintf(stderr, "%s: %s failed\n", kProgram, o.scene.c_str());
  gst_deinit();
  return rc;
}
