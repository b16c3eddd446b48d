#include "eval/options.h"

#include <cmath>
#include <sstream>

namespace dmcf::eval {

const char* const kCommonFlagsHelp =
    "  --data DIR          the data set (GNS, DMCF or HDF5)\n"
    "  --split S           the split to roll out (default test)\n"
    "  --steps K           steps per trajectory (default: every remaining frame)\n"
    "  --trajectories I,J  indices within the split (default: all)\n"
    "  --gravity gx,gy[,gz]  replaces the data's gravity\n"
    "  --noise P           input position noise: Gaussian, std P % of the particle radius (model radius / 2),\n"
    "                      one offset per particle over all input frames (paper Table 9)\n"
    "  --subsample F       keep a random fraction F of the fluid particles, kernels scaled by (1/F)^(1/dim)\n"
    "                      (paper Table 10)\n"
    "  --seed N            noise and subsampling draws (default 0)\n"
    "  --threads N         intra-op threads (default: one per core)\n";

int64_t parse_integer(const std::string& flag, const std::string& text, int64_t min) {
  std::size_t used = 0;
  long long v = 0;
  try {
    v = std::stoll(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (text.empty() || used != text.size() || v < min)
    throw UsageError(flag + ": expected an integer >= " + std::to_string(min) + ", got '" + text + "'");
  return v;
}

double parse_number(const std::string& flag, const std::string& text) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (text.empty() || used != text.size() || !std::isfinite(v))
    throw UsageError(flag + ": expected a number, got '" + text + "'");
  return v;
}

namespace {

std::vector<std::string> split_commas(const std::string& text) {
  std::vector<std::string> parts;
  std::stringstream ss(text);
  std::string part;
  while (std::getline(ss, part, ',')) parts.push_back(part);
  if (!text.empty() && text.back() == ',') parts.push_back("");
  return parts;
}

}  // namespace

bool parse_common_flag(const std::vector<std::string>& args, std::size_t& i, CommonFlags& f) {
  static const char* const flags[] = {"--data",     "--split",     "--out",  "--steps",   "--trajectories",
                                      "--gravity",  "--noise",     "--subsample", "--seed", "--threads"};
  const std::string& flag = args[i];
  bool known = false;
  for (const char* k : flags) known = known || flag == k;
  if (!known) return false;
  if (i + 1 >= args.size()) throw UsageError(flag + ": expected a value");
  const std::string& v = args[++i];
  RolloutOptions& r = f.rollout;
  if (flag == "--data") f.data = v;
  else if (flag == "--split") f.split = v;
  else if (flag == "--out") f.out = v;
  else if (flag == "--steps") r.steps = parse_integer(flag, v, 1);
  else if (flag == "--trajectories") {
    r.trajectories.clear();
    for (const auto& part : split_commas(v)) r.trajectories.push_back(parse_integer(flag, part, 0));
    if (r.trajectories.empty()) throw UsageError(flag + ": expected indices I,J,..., got '" + v + "'");
  } else if (flag == "--gravity") {
    r.gravity.clear();
    for (const auto& part : split_commas(v)) r.gravity.push_back(parse_number(flag, part));
    if (r.gravity.size() != 2 && r.gravity.size() != 3)
      throw UsageError(flag + ": expected gx,gy or gx,gy,gz, got '" + v + "'");
  } else if (flag == "--noise") {
    r.noise_percent = parse_number(flag, v);
    if (r.noise_percent < 0) throw UsageError(flag + ": expected a percentage >= 0, got '" + v + "'");
  } else if (flag == "--subsample") {
    r.subsample = parse_number(flag, v);
    if (!(r.subsample > 0 && r.subsample <= 1)) throw UsageError(flag + ": expected a fraction in (0, 1], got '" + v + "'");
  } else if (flag == "--seed") r.seed = uint64_t(parse_integer(flag, v, 0));
  else f.threads = int(parse_integer(flag, v, 1));
  return true;
}

}  // namespace dmcf::eval
