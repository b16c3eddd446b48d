// `dmcf rollout --model M --data DIR [--split test] [--steps K] [--trajectories I,J] [--gravity g] --out OUT`.

#include <cstdio>
#include <string>

#include "cli/commands.h"
#include "cli/common_flags.h"
#include "output/progress.h"
#include "eval/rollout.h"
#include "output/output.h"
#include "runtime/compute.h"
#include "runtime/device.h"

namespace dmcf::cli {

int cmd_rollout(const Args& args) {
  const std::string usage = std::string(
      "usage: dmcf rollout --model M --data DIR --out OUT [options]\n"
      "  rolls the model (a model file or an exported TorchScript file) out on every trajectory of the split,\n"
      "  from the first frame it can start from, fed its own output; non-fluid particles keep their ground\n"
      "  truth. Writes OUT/rollout.h5 (groups 00000, ...: position, ground_truth, particle_type, fluid,\n"
      "  boundary; frame 0 is the ground-truth start). --steps past the data's end rolls on without ground_truth.\n"
      "  --model M           the model\n") + kCommonFlagsHelp;
  CommonFlags f;
  std::string model;
  ArgParser p("dmcf rollout", usage);
  p.value("--model", &model).required();
  add_common_flags(p, f);
  if (const auto code = p.parse(args)) return *code;
  f.rollout.device = resolve_device(f.device);
  output::check_target(f.out, f.overwrite);
  configure_compute(f.threads, f.precision);

  const NamedModel m = load_any_model(model, f.rollout.device);
  const auto scenes = eval::load_scenes(f.data, f.split, eval::scene_options(m, f.rollout));
  eval::check_scenes(*m.model, m.file, scenes);
  f.rollout.progress = output::Progress::stderr_is_terminal();
  const auto rollouts = eval::rollout(*m.model, scenes, f.rollout, m.file);
  output::write_directory(f.out, [&](const std::filesystem::path& tmp) {
    eval::write_rollout_file((tmp / "rollout.h5").string(), rollouts, scenes[0].dt, scenes[0].dim, m.file);
  });
  int64_t frames = 0;
  for (const auto& r : rollouts) frames += r.position.size(0) - 1;
  std::printf("%s/rollout.h5: %zu trajectories, %lld predicted frames\n", f.out.c_str(), rollouts.size(),
              static_cast<long long>(frames));
  return 0;
}

}  // namespace dmcf::cli
