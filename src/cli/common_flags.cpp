#include "cli/common_flags.h"

#include "runtime/device.h"

namespace dmcf::cli {

#define DEVICE_HELP "  --device D          auto (default: the first GPU, else the CPU), cpu, cuda or cuda:N\n"
const char* const kDeviceHelp = DEVICE_HELP;

const char* const kCommonFlagsHelp =
    "  --data DIR          the data set (GNS, DMCF or HDF5)\n"
    "  --split S           the split to roll out (default test; a single data file is its own split)\n"
    "  --overwrite         replace an existing --out whole (without it an existing one is refused)\n"
    "  --steps K           steps per trajectory (default: every remaining frame)\n"
    "  --trajectories I,J  indices within the split (default: all)\n"
    "  --gravity gx,gy[,gz]  replaces the data's gravity (data without gravity get the model's config's)\n"
    "  --dt S              replaces the data's time step (data without one get the model's; a time step\n"
    "                      other than the model's is a warning)\n"
    "  --noise P           input position noise: Gaussian, std P % of the particle radius (model radius / 2),\n"
    "                      one offset per particle over all input frames (paper Table 9)\n"
    "  --subsample F       keep a random fraction F of the fluid particles, kernels scaled by (1/F)^(1/dim)\n"
    "                      (paper Table 10)\n"
    "  --seed N            noise and subsampling draws (default 0)\n"
    "  --threads N         intra-op threads (default: one per core)\n"
    "  --precision P       float32 (default) or bfloat16: the convolutions' dense products in bfloat16, about\n"
    "                      2e-3 relative off, faster on CPUs with AVX512-BF16 (builds for other CPUs refuse it)\n"
    DEVICE_HELP;
#undef DEVICE_HELP

void add_common_flags(ArgParser& p, CommonFlags& f) {
  eval::RolloutOptions& r = f.rollout;
  p.value("--data", &f.data).required().value("--split", &f.split).value("--out", &f.out).required();
  add_overwrite_flag(p, f.overwrite);
  p.integer("--steps", &r.steps, int64_t(1));
  p.custom("--trajectories", [&r](const std::string& v) {
    r.trajectories.clear();
    for (const auto& part : split_list(v)) r.trajectories.push_back(to_integer<int64_t>(part, 0));
    if (r.trajectories.empty()) throw BadValue("indices I,J,...");
  });
  p.custom("--gravity", [&r](const std::string& v) {
    r.gravity.clear();
    for (const auto& part : split_list(v)) r.gravity.push_back(to_real(part));
    if (r.gravity.size() != 2 && r.gravity.size() != 3) throw BadValue("gx,gy or gx,gy,gz");
  });
  p.real("--dt", &r.dt, 0, true);
  p.real("--noise", &r.noise_percent, 0);
  p.custom("--subsample", [&r](const std::string& v) {
    r.subsample = to_real(v);
    if (!(r.subsample > 0 && r.subsample <= 1)) throw BadValue("a fraction in (0, 1]");
  });
  p.integer("--seed", &r.seed, std::uint64_t(0)).integer("--threads", &f.threads, 1);
  add_precision_flag(p, f.precision);
  add_device_flag(p, f.device);
}

void add_device_flag(ArgParser& p, std::string& device) {
  p.custom("--device", [&device](const std::string& v) {
    if (!is_device_spec(v)) throw BadValue("auto, cpu, cuda or cuda:N");
    device = v;
  });
}

void add_precision_flag(ArgParser& p, std::string& precision) {
  p.choice("--precision", &precision, {"float32", "bfloat16"});
}

}  // namespace dmcf::cli
