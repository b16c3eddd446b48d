// `dmcf import-tf --checkpoint DIR --config C --out M`: a model file with the weights of a DMCF TensorFlow
// checkpoint (DIR/ckpt.index and DIR/ckpt.data-00000-of-00001). Every parameter must be matched.
#include <cstdio>
#include <stdexcept>
#include <string>

#include "cli/arguments.h"
#include "cli/commands.h"
#include "model_file/model_file.h"
#include "models/tf_checkpoint.h"
#include "output/output.h"

namespace dmcf::cli {

int cmd_import_tf(const Args& args) {
  const std::string usage =
      std::string("usage: dmcf import-tf --checkpoint DIR --config C --out M [--overwrite]\n") + kOverwriteHelp;
  std::string dir, config, out;
  bool overwrite = false;
  ArgParser p("dmcf import-tf", usage);
  p.value("--checkpoint", &dir).required().value("--config", &config).required().value("--out", &out).required();
  add_overwrite_flag(p, overwrite);
  if (const auto code = p.parse(args)) return *code;
  output::check_target(out, overwrite);
  const config::Config c = config::load_config(config);
  ModelPtr model = build_model(c);
  auto* dmcf_model = dynamic_cast<DmcfImpl*>(model.get());
  if (!dmcf_model)
    throw std::runtime_error(config + ": model.name is '" + c.model.name + "'; TensorFlow checkpoints import into dmcf models");
  const int64_t assigned = import_tf_checkpoint(*dmcf_model, read_tf_checkpoint(dir + "/ckpt"));
  save_model(out, c, *model);
  std::printf("assigned %lld parameters; wrote %s\n", static_cast<long long>(assigned), out.c_str());
  return 0;
}

}  // namespace dmcf::cli
