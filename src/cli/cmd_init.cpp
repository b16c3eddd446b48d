// `dmcf init --config C --out M [--seed S]`: an untrained model file.
#include <torch/torch.h>

#include <cstdio>
#include <string>

#include "cli/arguments.h"
#include "cli/commands.h"
#include "models/model_file.h"

namespace dmcf::cli {

int cmd_init(const Args& args) {
  const char* usage = "usage: dmcf init --config C --out M [--seed S]\n";
  std::string config, out;
  long seed = 0;
  ArgParser p("dmcf init", usage);
  p.value("--config", &config).required().value("--out", &out).required().integer("--seed", &seed);
  if (const auto code = p.parse(args)) return *code;
  const config::Config c = config::load_config(config);
  torch::manual_seed(static_cast<uint64_t>(seed));
  ModelPtr model = build_model(c);
  save_model(out, c, *model);
  std::printf("wrote %s (seed %ld)\n", out.c_str(), seed);
  return 0;
}

}  // namespace dmcf::cli
