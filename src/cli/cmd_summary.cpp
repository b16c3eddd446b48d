// `dmcf summary --config C`: the layer table of the configured model and its parameter count.
#include <torch/torch.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "cli/arguments.h"
#include "cli/commands.h"
#include "config/config.h"
#include "model_file/model_file.h"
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

struct Row {
  std::string name, kind, io, kernel = "-", radius = "-";
  int64_t parameters = 0;
};

// One row per leaf module that holds parameters; nested ones (the baselines' MLPs) by their dotted path.
std::vector<Row> layer_rows(const torch::nn::Module& model) {
  std::vector<Row> rows;
  for (const auto& item : model.named_modules("", /*include_self=*/false)) {
    const auto& m = *item.value();
    if (!m.children().empty() || m.parameters().empty()) continue;
    Row r;
    r.name = item.key();
    r.parameters = count(m);
    if (const auto* conv = m.as<ContinuousConvImpl>()) {
      r.kind = "cconv";
      r.io = std::to_string(conv->options.in_channels()) + " -> " + std::to_string(conv->options.out_channels());
      r.kernel = kernel_text(conv->options.kernel_size());
      r.radius = std::to_string(conv->options.radius()).substr(0, 6);
    } else if (const auto* ascc = m.as<AntisymmetricConvImpl>()) {
      r.kind = "ascc";
      r.io = std::to_string(ascc->options.in_channels()) + " -> " + std::to_string(ascc->options.out_channels());
      r.kernel = kernel_text(ascc->options.kernel_size());
      r.radius = std::to_string(ascc->options.radius()).substr(0, 6);
    } else if (const auto* dense = m.as<torch::nn::LinearImpl>()) {
      r.kind = "dense";
      r.io = std::to_string(dense->options.in_features()) + " -> " + std::to_string(dense->options.out_features());
    } else if (const auto* norm = m.as<torch::nn::LayerNormImpl>()) {
      r.kind = "layernorm";
      r.io = std::to_string(norm->options.normalized_shape().back());
    } else if (const auto* embedding = m.as<torch::nn::EmbeddingImpl>()) {
      r.kind = "embedding";
      r.io = std::to_string(embedding->options.num_embeddings()) + " -> " +
             std::to_string(embedding->options.embedding_dim());
    }
    rows.push_back(std::move(r));
  }
  return rows;
}

}  // namespace

int cmd_summary(const Args& args) {
  std::string config;
  ArgParser p("dmcf summary", "usage: dmcf summary --config C\n  prints the model's layers and `parameters: N`\n");
  p.value("--config", &config).required();
  if (const auto code = p.parse(args)) return *code;
  const config::Config c = config::load_config(config);
  ModelPtr model = build_model(c);
  std::printf("model %s (%s): %dD\n\n", c.model.name.c_str(), config.c_str(), model->dim());
  const std::vector<Row> rows = layer_rows(*model);
  int name_width = 16, kind_width = 6;  // wider where a name or kind needs it
  for (const Row& r : rows) {
    name_width = std::max(name_width, static_cast<int>(r.name.size()));
    kind_width = std::max(kind_width, static_cast<int>(r.kind.size()));
  }
  std::printf("%-*s %-*s %10s %8s %8s %11s\n", name_width, "module", kind_width, "kind", "in -> out", "kernel",
              "radius", "parameters");
  for (const Row& r : rows)
    std::printf("%-*s %-*s %10s %8s %8s %11lld\n", name_width, r.name.c_str(), kind_width, r.kind.c_str(), r.io.c_str(),
                r.kernel.c_str(), r.radius.c_str(), static_cast<long long>(r.parameters));
  std::printf("\nparameters: %lld\n", static_cast<long long>(count(*model)));
  return 0;
}

}  // namespace dmcf::cli
