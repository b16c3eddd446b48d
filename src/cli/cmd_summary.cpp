// `dmcf summary --config C`: the layer table of the configured model and its parameter count.
#include <torch/torch.h>

#include <cstdio>
#include <string>

#include "cli/commands.h"
#include "config/config.h"
#include "models/model_file.h"
#include "modules/continuous_conv.h"

namespace dmcf::cli {
namespace {

int64_t count(const torch::nn::Module& m) {
  int64_t n = 0;
  for (const auto& p : m.parameters()) n += p.numel();
  return n;
}

std::string kernel_text(const std::vector<int64_t>& k) {
  return std::to_string(k[0]) + "x" + std::to_string(k[1]) + "x" + std::to_string(k[2]);
}

}  // namespace

int cmd_summary(const Args& args) {
  std::string config;
  for (size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--config" && i + 1 < args.size())
      config = args[++i];
    else if (args[i] == "--help" || args[i] == "-h") {
      std::printf("usage: dmcf summary --config C\n  prints the model's layers and `parameters: N`\n");
      return 0;
    } else {
      std::fprintf(stderr, "dmcf summary: unexpected argument '%s'\nusage: dmcf summary --config C\n", args[i].c_str());
      return 2;
    }
  }
  if (config.empty()) {
    std::fprintf(stderr, "dmcf summary: --config is required\nusage: dmcf summary --config C\n");
    return 2;
  }
  const config::Config c = config::load_config(config);
  ModelPtr model = build_model(c);
  std::printf("model %s (%s): %dD\n\n", c.model.name.c_str(), config.c_str(), model->dim());
  std::printf("%-16s %-6s %10s %8s %8s %11s\n", "module", "kind", "in -> out", "kernel", "radius", "parameters");
  for (const auto& child : model->named_children()) {
    const auto& m = *child.value();
    std::string kind, io, kernel = "-", radius = "-";
    if (const auto* conv = m.as<ContinuousConvImpl>()) {
      kind = "cconv";
      io = std::to_string(conv->options.in_channels()) + " -> " + std::to_string(conv->options.out_channels());
      kernel = kernel_text(conv->options.kernel_size());
      radius = std::to_string(conv->options.radius()).substr(0, 6);
    } else if (const auto* ascc = m.as<AntisymmetricConvImpl>()) {
      kind = "ascc";
      io = std::to_string(ascc->options.in_channels()) + " -> " + std::to_string(ascc->options.out_channels());
      kernel = kernel_text(ascc->options.kernel_size());
      radius = std::to_string(ascc->options.radius()).substr(0, 6);
    } else if (const auto* dense = m.as<torch::nn::LinearImpl>()) {
      kind = "dense";
      io = std::to_string(dense->options.in_features()) + " -> " + std::to_string(dense->options.out_features());
    }
    std::printf("%-16s %-6s %10s %8s %8s %11lld\n", child.key().c_str(), kind.c_str(), io.c_str(), kernel.c_str(),
                radius.c_str(), static_cast<long long>(count(m)));
  }
  std::printf("\nparameters: %lld\n", static_cast<long long>(count(*model)));
  return 0;
}

}  // namespace dmcf::cli
