// `dmcf render --rollout R.h5 ...`: one trajectory of a rollout as an animated GIF or one PNG frame.
#include <cstdio>
#include <filesystem>
#include <string>

#include "cli/arguments.h"
#include "cli/commands.h"
#include "output/output.h"
#include "render/render.h"

namespace dmcf::cli {

namespace {

const char* const kUsage =
    "usage: dmcf render --rollout R.h5 [--trajectory I] [--out FILE.gif|.mp4|.png] [--size WxH] [--fps F]\n"
    "                   [--every K] [--max-frames M] [--frame T] [--speed-max V] [--radius R] [--overwrite]\n"
    "  --rollout R.h5    a rollout file of `dmcf rollout`\n"
    "  --trajectory I    which trajectory (group %05d), default 0\n"
    "  --out FILE        .gif: looping animation; .mp4: H.264 video; .png: one frame; default R.gif beside R.h5\n"
    "  --size WxH        image size in pixels, default 640x320 (panels side by side + colour bar)\n"
    "  --fps F           animation frame rate, default real time (1 / (dt * stride)); clamped to 1..50\n"
    "  --every K         draw every K-th frame (animations), default 1\n"
    "  --max-frames M    at most M frames (animations; the stride grows), default 200\n"
    "  --frame T         the frame of a PNG (only with .png), default the last\n"
    "  --speed-max V     top of the speed colour scale, default the largest fluid speed of the ground truth\n"
    "  --radius R        particle radius in world units, default half the median particle spacing\n"
    "  --overwrite       replace an existing FILE (without it an existing one is refused)\n"
    "Particles are coloured by speed |x_t - x_(t-1)| / dt; non-fluid particles and walls are grey. 3D rollouts\n"
    "are projected onto the x-y plane (y up), drawn back to front by z.\n";

// --size WxH.
void parse_size(const std::string& v, render::RenderOptions& o) {
  const auto parts = split_list(v, 'x');
  if (parts.size() != 2) throw BadValue("WxH (e.g. 640x320)");
  o.width = to_integer<int>(parts[0], 1);
  o.height = to_integer<int>(parts[1], 1);
}

}  // namespace

int cmd_render(const Args& args) {
  render::RenderOptions o;
  ArgParser p("dmcf render", kUsage);
  p.value("--rollout", &o.rollout_path).required().integer("--trajectory", &o.trajectory, std::size_t(0));
  p.value("--out", &o.out_path).custom("--size", [&](const std::string& v) { parse_size(v, o); });
  p.real("--fps", &o.fps, 0, true).integer("--every", &o.every, 1).integer("--max-frames", &o.max_frames, 1);
  p.integer("--frame", &o.frame, 0L).real("--speed-max", &o.speed_max, 0, true).real("--radius", &o.radius, 0, true);
  bool overwrite = false;
  add_overwrite_flag(p, overwrite);
  if (const auto code = p.parse(args)) return *code;
  if (o.out_path.empty()) o.out_path = std::filesystem::path(o.rollout_path).replace_extension(".gif").string();
  output::check_target(o.out_path, overwrite);
  o.progress = true;
  const render::RenderResult r = render::render_rollout(o);
  std::printf("%s: %zu frame%s, %dx%d, speed scale 0..%g\n", o.out_path.c_str(), r.frames.size(),
              r.frames.size() == 1 ? "" : "s", o.width, o.height, r.speed_max);
  return 0;
}

}  // namespace dmcf::cli
