// `dmcf evaluate --model M [--model M2 ...] --data DIR [--split test] [--steps K] [--label NAME ...] --out OUT`.

#include <cstdio>
#include <string>

#include "cli/commands.h"
#include "cli/common_flags.h"
#include "output/progress.h"
#include "eval/evaluate.h"
#include "runtime/compute.h"
#include "runtime/device.h"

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
      kCommonFlagsHelp +
      "  The density metric's r0 and the noise's particle radius (r0 / 2) come from the first --model.\n";
  CommonFlags f;
  eval::EvaluateOptions o;
  std::string baseline;
  ArgParser p("dmcf evaluate", usage);
  p.repeated("--model", &o.models).repeated("--label", &o.labels).choice("--baseline", &baseline, {"advection"});
  p.integer("--emd-every", &o.metrics.emd_every, int64_t(1));
  p.integer("--sinkhorn-every", &o.metrics.sinkhorn_every, int64_t(1));
  p.integer("--sinkhorn-particles", &o.metrics.sinkhorn_particles, int64_t(1));
  add_common_flags(p, f);
  if (const auto code = p.parse(args)) return *code;
  f.rollout.device = resolve_device(f.device);
  o.advection = !baseline.empty();
  if (o.models.empty() && !o.advection) return p.fail("--model (or --baseline advection) is required");
  if (!o.labels.empty() && o.labels.size() != o.models.size())
    return p.fail("--label: expected one per --model (" + std::to_string(o.models.size()) + "), got " +
                  std::to_string(o.labels.size()));
  configure_compute(f.threads, f.precision);
  o.data = f.data;
  o.split = f.split;
  o.out = f.out;
  o.overwrite = f.overwrite;
  o.rollout = f.rollout;
  o.rollout.progress = output::Progress::stderr_is_terminal();
  eval::evaluate(o);
  std::printf("%s: results.md, results.json, metrics.csv, metrics.png\n", f.out.c_str());
  return 0;
}

}  // namespace dmcf::cli
