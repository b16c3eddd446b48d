// `dmcf init --config C --out M [--seed S]`: an untrained model file.
#include <torch/torch.h>

#include <cstdio>
#include <string>

#include "cli/arguments.h"
#include "cli/commands.h"
#include "model_file/model_file.h"
#include "output/output.h"

namespace dmcf::cli {

int cmd_init(const Args& args) {
  const std::string usage = std::string("usage: dmcf init --config C --out M [--seed S] [--overwrite]\n") + kOverwriteHelp;
  std::string config, out;
  long seed = 0;
  bool overwrite = false;
  ArgParser p("dmcf init", usage);
  p.value("--config", &config).required().value("--out", &out).required().integer("--seed", &seed);
  add_overwrite_flag(p, overwrite);
  if (const auto code = p.parse(args)) return *code;
  output::check_target(out, overwrite);
  const config::Config c = config::load_config(config);
  torch::manual_seed(static_cast<uint64_t>(seed));
  ModelPtr model = build_model(c);
  save_model(out, c, *model);
  std::printf("wrote %s (seed %ld)\n", out.c_str(), seed);
  return 0;
}

}  // namespace dmcf::cli
