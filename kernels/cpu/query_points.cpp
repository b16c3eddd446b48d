// CPU kernel of dmcf::query_points.
#include <ATen/ATen.h>
#include <torch/library.h>

#include "cpu/voxel_lattice.h"

namespace dmcf::cpu {
namespace {

at::Tensor query_points_cpu(const at::Tensor& positions, c10::ArrayRef<double> voxel_size, int64_t stride) {
  const char* op = "dmcf::query_points";
  TORCH_CHECK(positions.dim() == 2 && positions.size(1) == 3, op,
              ": argument 'positions': expected shape [*, 3] (points x 3), got ", positions.sizes());
  TORCH_CHECK(positions.scalar_type() == at::kFloat || positions.scalar_type() == at::kDouble, op,
              ": argument 'positions': expected dtype float32 or float64, got ", positions.scalar_type());
  TORCH_CHECK(voxel_size.size() == 3, op, ": argument 'voxel_size': expected 3 values (x, y, z), got ",
              voxel_size.size());
  TORCH_CHECK(stride >= 1, op, ": argument 'stride': expected a positive integer, got ", stride);
  double voxel[3];
  for (int a = 0; a < 3; ++a) {
    TORCH_CHECK(voxel_size[a] >= 0, op, ": argument 'voxel_size': expected non-negative values, got ", voxel_size);
    voxel[a] = voxel_size[a] * double(stride);
  }
  TORCH_CHECK(voxel[0] > 0 || voxel[1] > 0 || voxel[2] > 0, op,
              ": argument 'voxel_size': expected at least one positive value, got ", voxel_size);
  const at::Tensor p = positions.contiguous();
  at::Tensor out;
  AT_DISPATCH_FLOATING_TYPES(p.scalar_type(), "dmcf::query_points", [&] {
    std::vector<scalar_t> pts = voxel_lattice_points<scalar_t>(p.data_ptr<scalar_t>(), p.size(0), voxel);
    out = at::empty({static_cast<int64_t>(pts.size() / 3), 3}, p.options());
    std::copy(pts.begin(), pts.end(), out.data_ptr<scalar_t>());
  });
  return out;
}

}  // namespace
}  // namespace dmcf::cpu

TORCH_LIBRARY_IMPL(dmcf, CPU, m) { m.impl("query_points", dmcf::cpu::query_points_cpu); }
