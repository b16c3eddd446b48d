#include "export_cases.h"

#include <torch/torch.h>

#include <filesystem>

#include "config/config.h"
#include "export/export.h"
#include "model_file/model_file.h"
#include "raw_tensors.h"

namespace dmcf::test {
namespace {

// A jittered lattice block of fluid, `per_axis` particles along each axis at `spacing`, from 2 spacings off
// the origin.
at::Tensor fluid_block(int dim, const std::vector<int64_t>& per_axis, double spacing) {
  std::vector<at::Tensor> axes;
  for (int d = 0; d < dim; ++d) axes.push_back(at::arange(per_axis[static_cast<size_t>(d)]).to(at::kFloat));
  const at::Tensor g = at::stack(at::meshgrid(axes, "ij"), -1).reshape({-1, dim});
  return (g + 2 + (at::rand(g.sizes()) - 0.5) * 0.2) * spacing;
}

// Boundary samples on the planes x = 0, x = size and y = 0 of [0, size]^dim at `spacing`, normals into the
// box; the x = size wall lies beyond the crop margin and is cropped away.
std::pair<at::Tensor, at::Tensor> walls(int dim, double size, double spacing) {
  const int64_t n = static_cast<int64_t>(size / spacing) + 1;
  const at::Tensor t = at::arange(n).to(at::kFloat) * spacing;
  const at::Tensor plane = dim == 2 ? t.view({-1, 1}) : at::stack(at::meshgrid({t, t}, "ij"), -1).reshape({-1, 2});
  std::vector<at::Tensor> points, normals;
  const auto add = [&](int64_t axis, double at_value, float normal) {
    const at::Tensor fixed = at::full({plane.size(0), 1}, at_value);
    std::vector<at::Tensor> cols;
    for (int64_t d = 0, k = 0; d < dim; ++d) cols.push_back(d == axis ? fixed : plane.slice(1, k, k + 1)), k += d != axis;
    points.push_back(at::cat(cols, 1));
    at::Tensor nrm = at::zeros({plane.size(0), dim});
    nrm.select(1, axis).fill_(normal);
    normals.push_back(nrm);
  };
  add(0, 0, 1);
  add(0, size, -1);
  add(1, 0, 1);
  return {at::cat(points), at::cat(normals)};
}

}  // namespace

const std::vector<ExportCase>& export_cases() {
  // Corrections of O(10%) of the displacement or more (checked in test_export.cpp).
  static const std::vector<std::string> big_wbc = {"model.out_scale=[0.01, 0.01, 0]"};
  static const std::vector<std::string> big_ramps = {"model.out_scale=[0.1, 0.1, 0]"};
  static const std::vector<ExportCase> cases = {
      {"wbc_sph_walls", "wbc_sph", big_wbc, true, {3.0f, -9.0f}},
      {"wbc_sph_shipped", "wbc_sph", {}, true, {3.0f, -9.0f}},
      {"wbc_sph_up", "wbc_sph", big_wbc, false, {0.0f, 9.81f}},
      {"wbc_sph_zero", "wbc_sph", big_wbc, false, {0.0f, 0.0f}},
      {"water_ramps_walls", "water_ramps", big_ramps, true, {0.0f, -9.81f}},
      {"liquid3d_walls_rotated", "liquid3d", {"model.gravity_transform=true"}, true, {2.0f, -9.0f, 1.0f}},
      {"liquid3d_free", "liquid3d", {}, false, {0.0f, -9.81f, 0.0f}},
  };
  return cases;
}

CaseFiles write_case(const ExportCase& c, const std::string& dir, uint64_t seed) {
  std::filesystem::create_directories(dir);
  torch::manual_seed(seed);
  const auto config =
      config::load_config(std::string(DMCF_SOURCE_DIR) + "/configs/" + c.config + ".yaml", c.overrides);
  CaseFiles f{dir + "/model.dmcf", dir + "/model.pt", dir + "/inputs.bin", dir + "/native.bin", {}, {}};
  save_model(f.model, config, *build_model(config));
  const LoadedModel loaded = load_model(f.model);
  export_torchscript(loaded, f.exported);

  const int dim = loaded.model->dim();
  const double spacing = loaded.model->radius() / 2;
  const at::Tensor pos = dim == 2 ? fluid_block(2, {20, 15}, spacing) : fluid_block(3, {7, 6, 7}, spacing);
  const at::Tensor vel = at::randn(pos.sizes()) * 0.5;
  const auto [box, normals] = c.walls ? walls(dim, (dim == 2 ? 80 : 40) * spacing, dim == 2 ? spacing : 2 * spacing)
                                      : std::make_pair(at::empty({0, dim}), at::empty({0, dim}));
  const at::Tensor gravity = at::tensor(c.gravity);
  f.input_tensors = {pos, vel, box, normals, gravity};
  torch::NoGradGuard no_grad;
  const StepResult step = loaded.model->step({pos, vel, {}, gravity, box, normals});
  f.native_tensors = {step.positions, step.velocities};
  write_tensors(f.inputs, f.input_tensors);
  write_tensors(f.native, f.native_tensors);
  return f;
}

double relative_difference(const at::Tensor& a, const at::Tensor& b) {
  return (a - b).abs().max().item<double>() / b.abs().max().item<double>();
}

}  // namespace dmcf::test
