// Builds the TorchScript module from C++ (no Python): parameters copied by name, the generated source
// compiled against the dmcf operators, saved atomically.
#include "export/export.h"

#include <torch/csrc/jit/api/module.h>
#include <torch/csrc/jit/frontend/resolver.h>
#include <torch/csrc/jit/frontend/sugared_value.h>

#include <algorithm>
#include <filesystem>
#include <stdexcept>

#include "models/dmcf.h"
#include "output/output.h"
#include "runtime/error_line.h"

namespace dmcf {
namespace {

using torch::jit::SugaredValue;

// `torch`: the aten builtins, plus the dtype names the source uses (the C++ frontend has no Python `torch`
// module to take them from); a dtype is an int constant in TorchScript.
struct TorchNamespace : torch::jit::BuiltinModule {
  TorchNamespace() : BuiltinModule("aten") {}
  std::shared_ptr<SugaredValue> attr(const torch::jit::SourceRange& loc, torch::jit::GraphFunction& m,
                                     const std::string& field) override {
    if (field == "float32" || field == "float64") {
      const c10::ScalarType t = field == "float32" ? c10::kFloat : c10::kDouble;
      return std::make_shared<torch::jit::SimpleValue>(m.graph()->insertConstant(c10::IValue(t), loc));
    }
    return BuiltinModule::attr(loc, m, field);
  }
};

// `dmcf.cconv(...)` and the other custom operators resolve to dmcf::*; saved code names them ops.dmcf.*.
struct ExportResolver : torch::jit::Resolver {
  std::shared_ptr<SugaredValue> resolveValue(const std::string& name, torch::jit::GraphFunction&,
                                             const torch::jit::SourceRange&) override {
    if (name == "torch") return std::make_shared<TorchNamespace>();
    if (name == "dmcf") return std::make_shared<torch::jit::BuiltinModule>("dmcf");
    return nullptr;
  }
  c10::TypePtr resolveType(const std::string&, const torch::jit::SourceRange&) override { return nullptr; }
};

// "fluid_convs.kernel" -> "fluid_convs_kernel", the attribute name dmcf_source.cpp reads.
std::string attribute_name(std::string parameter) {
  std::replace(parameter.begin(), parameter.end(), '.', '_');
  return parameter;
}

torch::jit::Module build_module(const DmcfImpl& model, const std::string& config_text) {
  torch::jit::Module m("DmcfStep");
  // train()/eval() act on this attribute; a C++-built module has none unless registered.
  m.register_attribute("training", c10::BoolType::get(), false);
  // What a caller needs to drive the step (rollout of an exported file) without the config.
  m.register_attribute("dim", c10::IntType::get(), static_cast<int64_t>(model.options.dim));
  m.register_attribute("dt", c10::FloatType::get(), model.options.dt);
  m.register_attribute("radius", c10::FloatType::get(), model.options.particle_radii[0]);
  m.register_attribute("model_config", c10::StringType::get(), config_text);
  // Inference copies: an exported step records no autograd graph unless the caller asks for one.
  for (const auto& p : model.named_parameters())
    m.register_parameter(attribute_name(p.key()), p.value().detach().clone(), /*is_buffer=*/false);
  m.define(dmcf_torchscript_source(model), std::make_shared<ExportResolver>());
  return m;
}

}  // namespace

void export_torchscript(const LoadedModel& loaded, const std::string& out_path) {
  const std::string& name = loaded.config.model.name;
  if (name != "dmcf") throw std::invalid_argument("export supports dmcf models (model.name is " + name + ")");
  const auto* model = dynamic_cast<const DmcfImpl*>(loaded.model.get());
  if (!model) throw std::invalid_argument("export: model.name is dmcf but the loaded model is not the DMCF network");
  torch::jit::Module m = build_module(*model, loaded.config.text);

  output::write_file(out_path, [&](const std::filesystem::path& tmp) {
    try {
      m.save(tmp.string());
    } catch (const c10::Error& e) {
      throw std::runtime_error(out_path + ": cannot write the TorchScript file (" +
                               error_line(e) + ")");
    }
  });
}

}  // namespace dmcf
