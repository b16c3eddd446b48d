// `dmcf generate --config FILE --out DIR [--seed S] [--format hdf5|gns|dmcf]`: simulate the scenes of a
// generator config (configs/data/*.yaml) with the SPH solver and write them as a data set.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>

#include "cli/arguments.h"
#include "cli/commands.h"
#include "data/dataset.h"
#include "sph/config.h"
#include "sph/generate.h"

namespace dmcf::cli {

namespace {

const char* const kUsage =
    "usage: dmcf generate --config FILE --out DIR [--seed S] [--format hdf5|gns|dmcf] [--overwrite]\n"
    "  Simulates every scene of FILE (configs/data/*.yaml) with the WCSPH solver and writes the data set\n"
    "  into DIR, which must not exist or be empty (--overwrite replaces it whole); it appears only once\n"
    "  everything succeeded. --seed overrides the config's seed (same config and seed: bit-identical\n"
    "  output). --format defaults to hdf5.\n"
    "  Scenes that fail the diagnostics are discarded, logged on stderr and re-seeded.\n";

std::string clock_text(double s) {
  char buf[32];
  const long t = long(s + 0.5);
  if (t >= 3600)
    std::snprintf(buf, sizeof buf, "%ldh%02ldm", t / 3600, t / 60 % 60);
  else
    std::snprintf(buf, sizeof buf, "%ldm%02lds", t / 60, t % 60);
  return buf;
}

// scene i/n, frame f/F, frames per second and ETA on one terminal line.
class SceneProgress {
 public:
  explicit SceneProgress(bool enabled) : enabled_(enabled), start_(Clock::now()), last_(start_) {}
  ~SceneProgress() { finish(); }

  void update(const std::string& scene, long index, long scenes, long frame, long frames) {
    ++frames_done_;
    if (!enabled_) return;
    const auto now = Clock::now();
    if (now - last_ < std::chrono::milliseconds(100)) return;
    last_ = now;
    const double secs = std::chrono::duration<double>(now - start_).count();
    const double rate = frames_done_ / secs;
    // Remaining frames over the rate so far; every scene has the same number of frames.
    const double left = double(scenes - index) * double(frames) - double(frame);
    std::fprintf(stderr, "\r\033[Kscene %ld/%ld %s frame %ld/%ld  %.1f frames/s  ETA %s", index + 1, scenes,
                 scene.c_str(), frame, frames, rate, clock_text(left / rate).c_str());
    std::fflush(stderr);
    drawn_ = true;
  }
  void finish() {
    if (drawn_) std::fprintf(stderr, "\r\033[K");
    drawn_ = false;
  }

 private:
  using Clock = std::chrono::steady_clock;
  bool enabled_, drawn_ = false;
  Clock::time_point start_, last_;
  double frames_done_ = 0;
};

}  // namespace

int cmd_generate(const Args& args) {
  std::string config, out, format = "hdf5";
  sph::GenerateOptions options;
  ArgParser p("dmcf generate", kUsage);
  p.value("--config", &config).required().value("--out", &out).required();
  p.custom("--seed", [&](const std::string& v) { options.seed = to_integer<std::uint64_t>(v, 0); });
  p.choice("--format", &format, {"hdf5", "gns", "dmcf"});
  add_overwrite_flag(p, options.overwrite);
  if (const auto code = p.parse(args)) return *code;
  options.format = data::format_from_name(format);
  const sph::GeneratorConfig cfg = sph::load_config(config);
  SceneProgress progress(::isatty(STDERR_FILENO) == 1);
  options.progress = [&](const std::string& scene, long i, long n, long f, long frames) {
    progress.update(scene, i, n, f, frames);
  };
  options.log = [&](const std::string& line) {
    progress.finish();
    std::fprintf(stderr, "dmcf generate: %s\n", line.c_str());
  };
  const auto t0 = std::chrono::steady_clock::now();
  const sph::GenerateSummary s = sph::generate_dataset(cfg, out, options);
  progress.finish();
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::fprintf(stderr, "dmcf generate: %ld scenes (%ld discarded and re-seeded), %ld frames in %.1f s -> %s\n",
               s.scenes, s.discarded, s.frames, secs, out.c_str());
  return 0;
}

}  // namespace dmcf::cli
