// `dmcf train --config C [--data DIR] [--out RUN] [--set key=value ...] [--resume] [--threads N]`.
#include <ATen/Parallel.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>

#include "cli/commands.h"
#include "data/progress.h"
#include "train/trainer.h"

namespace dmcf::cli {

int cmd_train(const Args& args) {
  const char* usage =
      "usage: dmcf train --config C [--data DIR] [--out RUN] [--set key=value ...] [--resume] [--threads N]\n"
      "  trains the config's model on its data (data.path, or --data) into RUN (default runs/<config name>):\n"
      "  RUN/config.yaml (the effective config), RUN/metrics.csv, RUN/checkpoints/, RUN/model\n"
      "  data parallel with WORLD_SIZE > 1 (RANK, LOCAL_RANK, MASTER_ADDR, MASTER_PORT; DMCF_DIST_TIMEOUT\n"
      "  seconds, default 60): start it as scripts/launch.sh --nproc N -- dmcf train ...\n";
  std::string config, data, out;
  std::vector<std::string> overrides;
  train::RunOptions run;
  run.dist = train::dist_env_from_environment();
  int threads = int(std::max(1u, std::thread::hardware_concurrency()));
  // Ranks sharing a machine share its cores: there OMP_NUM_THREADS (launch.sh sets cores / ranks) is the default.
  if (const char* omp = std::getenv("OMP_NUM_THREADS"); run.dist.world_size > 1 && omp && std::atoi(omp) > 0)
    threads = std::atoi(omp);
  for (size_t i = 0; i < args.size(); ++i) {
    const bool value = i + 1 < args.size();
    if (args[i] == "--config" && value) config = args[++i];
    else if (args[i] == "--data" && value) data = args[++i];
    else if (args[i] == "--out" && value) out = args[++i];
    else if (args[i] == "--set" && value) overrides.push_back(args[++i]);
    else if (args[i] == "--resume") run.resume = true;
    else if (args[i] == "--threads" && value) {
      const std::string& t = args[++i];
      if (t.empty() || t.find_first_not_of("0123456789") != std::string::npos || std::stoi(t) < 1) {
        std::fprintf(stderr, "dmcf train: --threads: expected an integer >= 1, got '%s'\n%s", t.c_str(), usage);
        return 2;
      }
      threads = std::stoi(t);
    } else if (args[i] == "--help" || args[i] == "-h") {
      std::printf("%s", usage);
      return 0;
    } else {
      std::fprintf(stderr, "dmcf train: unexpected argument '%s'\n%s", args[i].c_str(), usage);
      return 2;
    }
  }
  if (config.empty()) {
    std::fprintf(stderr, "dmcf train: --config is required\n%s", usage);
    return 2;
  }
  if (!data.empty()) {  // a single-quoted YAML scalar takes any path
    std::string quoted = "'";
    for (char ch : data) quoted += ch == '\'' ? std::string("''") : std::string(1, ch);
    overrides.push_back("data.path=" + quoted + "'");
  }
  const config::Config c = config::load_config(config, overrides);
  run.out = out.empty() ? "runs/" + std::filesystem::path(config).stem().string() : out;
  run.progress = data::Progress::stderr_is_terminal();
  at::set_num_threads(threads);
  return train::train(c, run);
}

}  // namespace dmcf::cli
