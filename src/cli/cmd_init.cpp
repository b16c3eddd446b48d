// `dmcf init --config C --out M [--seed S]`: an untrained model file.
#include <torch/torch.h>

#include <cstdio>
#include <string>

#include "cli/commands.h"
#include "models/model_file.h"

namespace dmcf::cli {

int cmd_init(const Args& args) {
  const char* usage = "usage: dmcf init --config C --out M [--seed S]\n";
  std::string config, out;
  long seed = 0;
  for (size_t i = 0; i < args.size(); ++i) {
    const bool value = i + 1 < args.size();
    if (args[i] == "--config" && value) config = args[++i];
    else if (args[i] == "--out" && value) out = args[++i];
    else if (args[i] == "--seed" && value) {
      try {
        seed = std::stol(args[++i]);
      } catch (const std::exception&) {
        std::fprintf(stderr, "dmcf init: --seed: expected an integer, got '%s'\n%s", args[i].c_str(), usage);
        return 2;
      }
    } else if (args[i] == "--help" || args[i] == "-h") {
      std::printf("%s", usage);
      return 0;
    } else {
      std::fprintf(stderr, "dmcf init: unexpected argument '%s'\n%s", args[i].c_str(), usage);
      return 2;
    }
  }
  if (config.empty() || out.empty()) {
    std::fprintf(stderr, "dmcf init: --config and --out are required\n%s", usage);
    return 2;
  }
  const config::Config c = config::load_config(config);
  torch::manual_seed(static_cast<uint64_t>(seed));
  ModelPtr model = build_model(c);
  save_model(out, c, *model);
  std::printf("wrote %s (seed %ld)\n", out.c_str(), seed);
  return 0;
}

}  // namespace dmcf::cli
