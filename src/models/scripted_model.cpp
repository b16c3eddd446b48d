#include "models/scripted_model.h"

#include <torch/script.h>

#include <stdexcept>
#include <utility>

#include "runtime/error_line.h"

namespace dmcf {
namespace {

class ScriptedModel : public StepModel {
 public:
  ScriptedModel(torch::jit::Module module, std::string path) : module_(std::move(module)), path_(std::move(path)) {
    const auto attr = [&](const char* name) {
      if (!module_.hasattr(name))
        throw std::runtime_error(path_ + ": the TorchScript module has no attribute '" + name +
                                 "' (expected a file written by `dmcf export`)");
      return module_.attr(name);
    };
    dim_ = int(attr("dim").toInt());
    dt_ = attr("dt").toDouble();
    radius_ = attr("radius").toDouble();
    module_.eval();
  }
  StepResult step(const SceneState& s) override {
    try {
      const auto out = module_.forward({s.positions, s.velocities, s.boundary, s.boundary_normals, s.gravity});
      const auto& e = out.toTuple()->elements();
      StepResult r;
      r.positions = e.at(0).toTensor();
      r.velocities = e.at(1).toTensor();
      return r;
    } catch (const c10::Error& e) {
      throw std::runtime_error(path_ + ": forward failed: " + error_line(e));
    }
  }
  int dim() const override { return dim_; }
  double dt() const override { return dt_; }
  double radius() const override { return radius_; }

 private:
  torch::jit::Module module_;
  std::string path_;
  int dim_ = 0;
  double dt_ = 0, radius_ = 0;
};

}  // namespace

ModelPtr make_scripted_model(torch::jit::Module&& module, const std::string& path) {
  return std::make_shared<ScriptedModel>(std::move(module), path);
}

}  // namespace dmcf
