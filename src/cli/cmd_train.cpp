// `dmcf train --config C [--data DIR] [--out RUN] [--set key=value ...] [--resume] [--threads N]`.
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "cli/arguments.h"
#include "cli/commands.h"
#include "cli/common_flags.h"
#include "output/progress.h"
#include "output/output.h"
#include "runtime/compute.h"
#include "runtime/device.h"
#include "train/trainer.h"

namespace dmcf::cli {

int cmd_train(const Args& args) {
  const std::string usage = std::string(
      "usage: dmcf train --config C [--data DIR] [--out RUN] [--set key=value ...] [--resume | --overwrite]\n"
      "                  [--threads N] [--device D]\n"
      "  trains the config's model on its data (data.path, or --data) into RUN (default runs/<config name>):\n"
      "  RUN/config.yaml (the effective config), RUN/metrics.csv, RUN/checkpoints/, RUN/model. An existing RUN\n"
      "  is continued from its last checkpoint with --resume, replaced with --overwrite, and refused otherwise.\n"
      "  data parallel with WORLD_SIZE > 1 (RANK, LOCAL_RANK, MASTER_ADDR, MASTER_PORT; DMCF_DIST_TIMEOUT\n"
      "  seconds, default 60): start it as scripts/launch.sh --nproc N -- dmcf train ... or torchrun --no-python\n"
      "  --nproc-per-node N dmcf train ...; ranks on GPUs take cuda:LOCAL_RANK and NCCL, on the CPU Gloo.\n") +
      kDeviceHelp;
  std::string config, data, out;
  std::vector<std::string> overrides;
  train::RunOptions run;
  run.dist = train::dist_env_from_environment();
  int threads = 0;  // all cores
  // Ranks sharing a machine share its cores: there OMP_NUM_THREADS (launch.sh sets cores / ranks) is the default.
  if (const char* omp = std::getenv("OMP_NUM_THREADS"); run.dist.world_size > 1 && omp && std::atoi(omp) > 0)
    threads = std::atoi(omp);
  ArgParser p("dmcf train", usage);
  p.value("--config", &config).required().value("--data", &data).value("--out", &out).repeated("--set", &overrides);
  bool overwrite = false;
  std::string device = "auto";
  p.flag("--resume", &run.resume).integer("--threads", &threads, 1);
  add_overwrite_flag(p, overwrite);
  add_device_flag(p, device);
  if (const auto code = p.parse(args)) return *code;
  run.device = resolve_device(device);
  // One GPU per rank: "auto" and "cuda" mean this rank's, LOCAL_RANK (as torchrun's ranks take theirs).
  if (run.device.is_cuda() && run.dist.world_size > 1 && (device == "auto" || device == "cuda"))
    run.device = resolve_device("cuda:" + std::to_string(run.dist.local_rank));
  if (run.resume && overwrite) return p.fail("--resume and --overwrite exclude each other");
  if (!data.empty()) {  // a single-quoted YAML scalar takes any path
    std::string quoted = "'";
    for (char ch : data) quoted += ch == '\'' ? std::string("''") : std::string(1, ch);
    overrides.push_back("data.path=" + quoted + "'");
  }
  const config::Config c = config::load_config(config, overrides);
  run.out = out.empty() ? "runs/" + std::filesystem::path(config).stem().string() : out;
  if (!run.resume && run.dist.rank == 0) {  // rank 0 alone writes the run directory
    if (overwrite) {
      std::filesystem::remove_all(run.out);
    } else {
      if (std::filesystem::is_directory(run.out + "/checkpoints"))
        throw std::runtime_error(run.out + ": holds an earlier run (pass --resume to continue it, or --overwrite "
                                 "to replace it)");
      output::check_target(run.out, false);
    }
  }
  run.progress = output::Progress::stderr_is_terminal();
  configure_compute(threads);
  return train::train(c, run);
}

}  // namespace dmcf::cli
