// `dmcf generate --config FILE --out DIR [--seed S] [--format hdf5|gns|dmcf]`: simulate the scenes of a
// generator config (configs/data/*.yaml) with the SPH solver and write them as a data set.
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>

#include "cli/arguments.h"
#include "cli/commands.h"
#include "data/dataset.h"
#include "output/progress.h"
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
  output::Progress progress(output::Progress::stderr_is_terminal(), output::Progress::Unit::items, "frames");
  options.progress = [&](const std::string& scene, long i, long n, long f, long frames) {
    // Every scene has the same number of frames.
    progress.update("generate", std::uint64_t(i * frames + f), std::uint64_t(n * frames),
                    "scene " + std::to_string(i + 1) + "/" + std::to_string(n) + " " + scene);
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
