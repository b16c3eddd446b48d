// ms per rendered frame: a synthetic sloshing block of N particles in a walled box (prediction and a slightly
// different ground truth), rendered as a GIF, an MP4 and one PNG frame.
//   bench_render [--particles N] [--frames T] [--size WxH] [--dim 2|3] [--keep DIR]
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <string>
#include <vector>

#include "data/rollout_file.h"
#include "render/render.h"

namespace fs = std::filesystem;

namespace {

// One trajectory's arrays, as data::RolloutRecord points at them.
struct Trajectory {
  std::vector<float> position, ground_truth, boundary;  // [T, N, dim], [T, N, dim], [Nb, dim]
  std::vector<std::uint8_t> fluid;                       // [N]
  std::vector<std::int64_t> particle_type;               // [N]
};

Trajectory sloshing(std::size_t n, std::size_t frames, int dim, double dt) {
  Trajectory t;
  t.fluid.assign(n, 1);
  t.particle_type.assign(n, 0);
  const int side = int(std::ceil(std::sqrt(double(n) / (dim == 3 ? 4 : 1))));  // 3D: four layers deep in z
  std::vector<float>& gt = t.ground_truth;
  for (std::size_t f = 0; f < frames; ++f) {
    const double time = double(f) * dt;
    for (std::size_t i = 0; i < n; ++i) {
      const double x0 = 0.2 + 0.01 * double(i % std::size_t(side)), y0 = 0.05 + 0.01 * double(i / std::size_t(side) % std::size_t(side));
      const double z0 = 0.2 + 0.01 * double(i / std::size_t(side * side));
      for (int truth = 0; truth < 2; ++truth) {
        const double w = truth ? 4.2 : 4.0, a = 0.15 * (y0 + 0.2);
        const float p[3] = {float(x0 + a * std::sin(w * time + 3 * y0)), float(y0 + 0.5 * a * std::sin(w * time + 5 * x0) + 0.1), float(z0)};
        (truth ? gt : t.position).insert((truth ? gt : t.position).end(), p, p + dim);
      }
    }
  }
  for (int i = 0; i <= 160; ++i) {  // floor and the two side walls of a 1.6 x 0.8 box
    const float pts[3][2] = {{0.01f * i, 0.f}, {0.f, 0.005f * i}, {1.6f, 0.005f * i}};
    for (const auto& p : pts) {
      t.boundary.insert(t.boundary.end(), p, p + 2);
      if (dim == 3) t.boundary.push_back(0.2f);
    }
  }
  return t;
}

// Wall and CPU seconds: on a shared machine the CPU time is the steadier figure (rendering is single-threaded).
struct Timer {
  std::chrono::steady_clock::time_point wall = std::chrono::steady_clock::now();
  std::clock_t cpu = std::clock();
  double wall_s() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - wall).count(); }
  double cpu_s() const { return double(std::clock() - cpu) / CLOCKS_PER_SEC; }
};

}  // namespace

int main(int argc, char** argv) {
  std::size_t n = 2000, frames = 101;
  int width = 640, height = 320, dim = 2;
  std::string keep;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i], v = argv[i + 1];
    if (a == "--particles") n = std::stoul(v);
    else if (a == "--frames") frames = std::stoul(v);
    else if (a == "--dim") dim = std::stoi(v);
    else if (a == "--keep") keep = v;
    else if (a == "--size") width = std::stoi(v), height = std::stoi(v.substr(v.find('x') + 1));
    else return std::fprintf(stderr, "unknown option %s\n", a.c_str()), 2;
  }
  const fs::path dir = keep.empty() ? fs::temp_directory_path() / ("dmcf-bench-render-" + std::to_string(::getpid())) : fs::path(keep);
  fs::create_directories(dir);
  const double dt = 0.02;
  const Trajectory t = sloshing(n, frames, dim, dt);
  dmcf::data::RolloutRecord record;
  record.group = "00000";
  record.frames = frames, record.particles = n, record.boundary_points = t.boundary.size() / std::size_t(dim);
  record.position = t.position.data(), record.ground_truth = t.ground_truth.data();
  record.particle_type = t.particle_type.data(), record.fluid = t.fluid.data(), record.boundary = t.boundary.data();
  dmcf::data::write_rollout_file((dir / "rollout.h5").string(), {record}, dt, dim, "sloshing");

  dmcf::render::RenderOptions o;
  o.rollout_path = (dir / "rollout.h5").string();
  o.width = width, o.height = height;
  o.out_path = (dir / "rollout.gif").string();
  const Timer gif;
  const auto r = dmcf::render::render_rollout(o);
  const double gif_wall = gif.wall_s(), gif_cpu = gif.cpu_s();
  o.out_path = (dir / "rollout.mp4").string();
  const Timer mp4;
  dmcf::render::render_rollout(o);
  const double mp4_wall = mp4.wall_s(), mp4_cpu = mp4.cpu_s();
  o.out_path = (dir / "rollout.png").string();
  const Timer png;
  dmcf::render::render_rollout(o);
  const double png_wall = png.wall_s(), png_cpu = png.cpu_s();
  const double k = 1e3 / double(r.frames.size());
  std::printf("N=%zu dim=%d %dx%d: GIF of %zu frames (%.1f MB): %.1f ms/frame wall, %.1f ms/frame CPU; "
              "MP4 (%.2f MB): %.1f ms/frame wall, %.1f ms/frame CPU; PNG of one frame: %.1f ms wall, %.1f ms CPU\n",
              n, dim, width, height, r.frames.size(), double(fs::file_size(dir / "rollout.gif")) / 1e6, k * gif_wall,
              k * gif_cpu, double(fs::file_size(dir / "rollout.mp4")) / 1e6, k * mp4_wall, k * mp4_cpu,
              1e3 * png_wall, 1e3 * png_cpu);
  if (keep.empty()) fs::remove_all(dir);
  return 0;
}
