// `dmcf import-tf --checkpoint DIR --config C --out M`: a model file with the weights of a DMCF TensorFlow
// checkpoint (DIR/ckpt.index and DIR/ckpt.data-00000-of-00001). Every parameter must be matched.
#include <cstdio>
#include <stdexcept>
#include <string>

#include "cli/commands.h"
#include "models/model_file.h"
#include "models/tf_checkpoint.h"

namespace dmcf::cli {

int cmd_import_tf(const Args& args) {
  const char* usage = "usage: dmcf import-tf --checkpoint DIR --config C --out M\n";
  std::string dir, config, out;
  for (size_t i = 0; i < args.size(); ++i) {
    const bool value = i + 1 < args.size();
    if (args[i] == "--checkpoint" && value) dir = args[++i];
    else if (args[i] == "--config" && value) config = args[++i];
    else if (args[i] == "--out" && value) out = args[++i];
    else if (args[i] == "--help" || args[i] == "-h") {
      std::printf("%s", usage);
      return 0;
    } else {
      std::fprintf(stderr, "dmcf import-tf: unexpected argument '%s'\n%s", args[i].c_str(), usage);
      return 2;
    }
  }
  if (dir.empty() || config.empty() || out.empty()) {
    std::fprintf(stderr, "dmcf import-tf: --checkpoint, --config and --out are required\n%s", usage);
    return 2;
  }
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
