// `dmcf evaluate --model M [--model M2 ...] --data DIR [--split test] [--steps K] [--label NAME ...] --out OUT`.
#include <ATen/Parallel.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <thread>

#include "cli/commands.h"
#include "data/progress.h"
#include "eval/evaluate.h"
#include "eval/options.h"

namespace dmcf::cli {

int cmd_evaluate(const Args& args) {
  const std::string usage = std::string(
      "usage: dmcf evaluate --model M [--model M2 ...] --data DIR --out OUT [options]\n"
      "  rolls every model out on the split and scores it against the ground truth: OUT/<label>/rollout.h5,\n"
      "  OUT/metrics.csv (per frame), OUT/results.json (per trajectory and overall), OUT/results.md (one row\n"
      "  per model), OUT/metrics.png (each metric over the frames, averaged over trajectories).\n"
      "  --model M           a model file or an exported TorchScript file (repeatable)\n"
      "  --label NAME        one per --model, in order (default: the file's stem, or its directory's name for a\n"
      "                      file called `model`)\n"
      "  --baseline advection  also plain advection with gravity, x* = x + dt (v + dt g), labelled advection\n"
      "  --emd-every K       EMD on every K-th frame and the last (default 1)\n"
      "  --sinkhorn-every K  Sinkhorn divergence on every K-th frame and the last (default 10; ~3 s a frame at\n"
      "                      2,300 particles)\n"
      "  --sinkhorn-particles N  Sinkhorn on at most N random fluid particles (default 2000)\n") +
      eval::kCommonFlagsHelp +
      "  The density metric's r0 and the noise's particle radius (r0 / 2) come from the first --model.\n";
  eval::CommonFlags f;
  eval::EvaluateOptions o;
  try {
    for (std::size_t i = 0; i < args.size(); ++i) {
      const bool value = i + 1 < args.size();
      if (args[i] == "--model" && value) o.models.push_back(args[++i]);
      else if (args[i] == "--label" && value) o.labels.push_back(args[++i]);
      else if (args[i] == "--baseline" && value) {
        if (args[++i] != "advection") throw eval::UsageError("--baseline: expected 'advection', got '" + args[i] + "'");
        o.advection = true;
      } else if (args[i] == "--emd-every" && value) o.metrics.emd_every = eval::parse_integer(args[i], args[i + 1], 1), ++i;
      else if (args[i] == "--sinkhorn-every" && value)
        o.metrics.sinkhorn_every = eval::parse_integer(args[i], args[i + 1], 1), ++i;
      else if (args[i] == "--sinkhorn-particles" && value)
        o.metrics.sinkhorn_particles = eval::parse_integer(args[i], args[i + 1], 1), ++i;
      else if (args[i] == "--help" || args[i] == "-h") {
        std::printf("%s", usage.c_str());
        return 0;
      } else if (!eval::parse_common_flag(args, i, f))
        throw eval::UsageError("unexpected argument '" + args[i] + "'");
    }
    if ((o.models.empty() && !o.advection) || f.data.empty() || f.out.empty())
      throw eval::UsageError("--model (or --baseline advection), --data and --out are required");
    if (!o.labels.empty() && o.labels.size() != o.models.size())
      throw eval::UsageError("--label: expected one per --model (" + std::to_string(o.models.size()) + "), got " +
                             std::to_string(o.labels.size()));
  } catch (const eval::UsageError& e) {
    std::fprintf(stderr, "dmcf evaluate: %s\n%s", e.what(), usage.c_str());
    return 2;
  }
  at::set_num_threads(f.threads ? f.threads : int(std::max(1u, std::thread::hardware_concurrency())));
  o.data = f.data;
  o.split = f.split;
  o.out = f.out;
  o.rollout = f.rollout;
  o.rollout.progress = data::Progress::stderr_is_terminal();
  eval::evaluate(o);
  std::printf("%s: results.md, results.json, metrics.csv, metrics.png\n", f.out.c_str());
  return 0;
}

}  // namespace dmcf::cli
