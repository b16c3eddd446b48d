// `dmcf export --model M --out model.pt`: a dmcf model file as a self-contained TorchScript module
// (src/export/export.h).
#include <cstdio>
#include <filesystem>
#include <string>

#include "cli/arguments.h"
#include "cli/commands.h"
#include "export/export.h"
#include "model_file/model_file.h"
#include "output/output.h"

namespace dmcf::cli {

int cmd_export(const Args& args) {
  const std::string usage = std::string(
      "usage: dmcf export --model M --out model.pt [--overwrite]\n"
      "  writes forward(pos, vel, box, box_normals, gravity) -> (pos_next, vel_next) as TorchScript; load it\n"
      "  with torch::jit::load / torch.jit.load after loading libdmcf_ops.so\n") + kOverwriteHelp;
  std::string model, out;
  bool overwrite = false;
  ArgParser p("dmcf export", usage);
  p.value("--model", &model).required().value("--out", &out).required();
  add_overwrite_flag(p, overwrite);
  if (const auto code = p.parse(args)) return *code;
  output::check_target(out, overwrite);
  if (!std::filesystem::is_regular_file(model)) {
    std::fprintf(stderr, "dmcf export: --model %s: no such model file\n", model.c_str());
    return 1;
  }
  const LoadedModel loaded = load_model(model);
  export_torchscript(loaded, out);
  std::printf("wrote %s (TorchScript step of %s, dim %d)\n", out.c_str(), model.c_str(), loaded.model->dim());
  return 0;
}

}  // namespace dmcf::cli
