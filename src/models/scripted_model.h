// An exported TorchScript module (src/export: forward(pos, vel, box, box_normals, gravity) -> (pos, vel), with
// attributes dim, dt and radius) as a StepModel, so that exported and native models share one rollout.
#pragma once

#include <string>

#include "models/step_model.h"

namespace torch::jit {
struct Module;
}

namespace dmcf {

// Throws std::runtime_error naming `path` when the module lacks one of the attributes.
ModelPtr make_scripted_model(torch::jit::Module&& module, const std::string& path);

}  // namespace dmcf
