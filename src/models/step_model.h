// What every model (dmcf and the cconv, pointnet and gns baselines) offers the trainer, the rollout and the
// exporter: one time step from a scene state. Tensors are in the data's dimension ([N, dim]).
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/nn/module.h>

#include <memory>

namespace dmcf {

struct SceneState {
  at::Tensor positions;         // [N, dim] the particles the model moves (fluid), frame t
  at::Tensor velocities;        // [N, dim] (x_t - x_{t-1}) / dt
  at::Tensor previous;          // [H, N, dim] the positions of frames t-H..t-1 (oldest first) when the model
                                // reads input_frames() = H + 1 > 1 frames; undefined otherwise
  at::Tensor gravity;           // [dim]
  at::Tensor boundary;          // [Nb, dim] static boundary samples; Nb may be 0
  at::Tensor boundary_normals;  // [Nb, dim] unit normals into the fluid
};

// The state with every defined tensor on `device`.
inline SceneState on_device(SceneState s, c10::Device device) {
  for (at::Tensor* t : {&s.positions, &s.velocities, &s.previous, &s.gravity, &s.boundary, &s.boundary_normals})
    if (t->defined()) *t = t->to(device);
  return s;
}

struct StepResult {
  at::Tensor positions;        // [N, dim] x_{t+1}
  at::Tensor velocities;       // [N, dim] (x_{t+1} - x_t) / dt
  at::Tensor fluid_neighbors;  // [N] int64: fluid neighbours within radius() (self included), for the loss
  at::Tensor corrections;      // dmcf: the output layer's corrections, [N + Nb_cropped, 3] with boundary rows
                               // for ASCC (they sum to zero), [N, 3] for model.output: cconv; undefined for
                               // the baselines
};

class StepModel : public torch::nn::Module {
 public:
  virtual StepResult step(const SceneState& state) = 0;
  // Frames of positions one step reads (gns: 6); the state's `previous` holds all but the last.
  virtual int input_frames() const { return 1; }
  virtual int dim() const = 0;
  virtual double dt() const = 0;      // seconds per step
  virtual double radius() const = 0;  // the finest search radius: fluid_neighbors and the density metric use it
};

using ModelPtr = std::shared_ptr<StepModel>;

// The device of a model's parameters (the CPU for a model without any).
inline c10::Device device_of(const StepModel& model) {
  const auto p = model.parameters();
  return p.empty() ? c10::Device(c10::kCPU) : p[0].device();
}

}  // namespace dmcf
