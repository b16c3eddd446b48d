// The scenes the export tests run: randomly initialised models of the shipped configs (2D and 3D, with and
// without walls, gravity off the -y axis, along +y and zero) on a few hundred fluid particles. Several
// raise out_scale so that the network's correction, not advection, dominates the compared displacement.
#pragma once

#include <ATen/ATen.h>

#include <string>
#include <vector>

namespace dmcf::test {

struct ExportCase {
  std::string name;                    // also the directory export_case writes it to
  std::string config;                  // configs/<config>.yaml
  std::vector<std::string> overrides;  // --set assignments
  bool walls;
  std::vector<float> gravity;          // [dim]
};

const std::vector<ExportCase>& export_cases();

struct CaseFiles {
  std::string model;    // the model file (save_model)
  std::string exported; // the TorchScript file (export_torchscript of the loaded model file)
  std::string inputs;   // raw_tensors.h: pos, vel, box, box_normals, gravity
  std::string native;   // raw_tensors.h: pos_next, vel_next of the native step
  std::vector<at::Tensor> input_tensors, native_tensors;
};

// Builds the case's model (seeded), writes the four files into `dir` (created) and returns them.
CaseFiles write_case(const ExportCase& c, const std::string& dir, uint64_t seed);

// max |a - b| / max |b|
double relative_difference(const at::Tensor& a, const at::Tensor& b);

}  // namespace dmcf::test
