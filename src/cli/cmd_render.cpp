// `dmcf render --rollout R.h5 ...`: one trajectory of a rollout as an animated GIF or one PNG frame.
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "cli/commands.h"
#include "render/render.h"

namespace dmcf::cli {

namespace {

const char* const kUsage =
    "usage: dmcf render --rollout R.h5 [--trajectory I] [--out FILE.gif|FILE.png] [--size WxH] [--fps F]\n"
    "                   [--every K] [--max-frames M] [--frame T] [--speed-max V] [--radius R]\n"
    "  --rollout R.h5    a rollout file of `dmcf rollout`\n"
    "  --trajectory I    which trajectory (group %05d), default 0\n"
    "  --out FILE        .gif: looping animation; .png: one frame; default R.gif beside R.h5\n"
    "  --size WxH        image size in pixels, default 640x320 (panels side by side + colour bar)\n"
    "  --fps F           GIF frame rate, default real time (1 / (dt * stride)); clamped to 1..50\n"
    "  --every K         draw every K-th frame (GIF), default 1\n"
    "  --max-frames M    at most M frames (GIF; the stride grows), default 200\n"
    "  --frame T         the frame of a PNG (only with .png), default the last\n"
    "  --speed-max V     top of the speed colour scale, default the largest fluid speed of the ground truth\n"
    "  --radius R        particle radius in world units, default half the median particle spacing\n"
    "Particles are coloured by speed |x_t - x_(t-1)| / dt; non-fluid particles and walls are grey. 3D rollouts\n"
    "are projected onto the x-y plane (y up), drawn back to front by z.\n";

[[noreturn]] void bad(const std::string& flag, const std::string& expected, const std::string& found) {
  throw std::runtime_error(flag + ": expected " + expected + ", found '" + found + "'");
}

long to_long(const std::string& flag, const std::string& v, long lo) {
  char* end = nullptr;
  errno = 0;
  const long x = std::strtol(v.c_str(), &end, 10);
  if (v.empty() || *end || errno || x < lo) bad(flag, "an integer >= " + std::to_string(lo), v);
  return x;
}

double to_double(const std::string& flag, const std::string& v) {
  char* end = nullptr;
  const double x = std::strtod(v.c_str(), &end);
  if (v.empty() || *end || !(x > 0)) bad(flag, "a positive number", v);
  return x;
}

void parse_size(const std::string& v, render::RenderOptions& o) {
  const auto x = v.find('x');
  if (x == std::string::npos) bad("--size", "WxH (e.g. 640x320)", v);
  o.width = int(to_long("--size", v.substr(0, x), 1));
  o.height = int(to_long("--size", v.substr(x + 1), 1));
}

}  // namespace

int cmd_render(const Args& args) {
  render::RenderOptions o;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (a.rfind("--", 0) != 0) {
      std::fprintf(stderr, "dmcf render: unexpected argument '%s'\n%s", a.c_str(), kUsage);
      return 2;
    }
    if (i + 1 >= args.size()) {
      std::fprintf(stderr, "dmcf render: %s needs a value\n%s", a.c_str(), kUsage);
      return 2;
    }
    const std::string& v = args[++i];
    if (a == "--rollout") o.rollout_path = v;
    else if (a == "--trajectory") o.trajectory = std::size_t(to_long(a, v, 0));
    else if (a == "--out") o.out_path = v;
    else if (a == "--size") parse_size(v, o);
    else if (a == "--fps") o.fps = to_double(a, v);
    else if (a == "--every") o.every = int(to_long(a, v, 1));
    else if (a == "--max-frames") o.max_frames = int(to_long(a, v, 1));
    else if (a == "--frame") o.frame = to_long(a, v, 0);
    else if (a == "--speed-max") o.speed_max = to_double(a, v);
    else if (a == "--radius") o.radius = to_double(a, v);
    else {
      std::fprintf(stderr, "dmcf render: unknown option '%s'\n%s", a.c_str(), kUsage);
      return 2;
    }
  }
  if (o.rollout_path.empty()) {
    std::fprintf(stderr, "dmcf render: --rollout R.h5 missing\n%s", kUsage);
    return 2;
  }
  if (o.out_path.empty()) o.out_path = std::filesystem::path(o.rollout_path).replace_extension(".gif").string();
  o.progress = true;
  const render::RenderResult r = render::render_rollout(o);
  std::printf("%s: %zu frame%s, %dx%d, speed scale 0..%g\n", o.out_path.c_str(), r.frames.size(),
              r.frames.size() == 1 ? "" : "s", o.width, o.height, r.speed_max);
  return 0;
}

}  // namespace dmcf::cli
