// CPU kernel of dmcf::query_points.
#include <ATen/ATen.h>
#include <torch/library.h>

#include "checks.h"
#include "cpu/voxel_lattice.h"

namespace dmcf::cpu {
namespace {

at::Tensor query_points_cpu(const at::Tensor& positions, c10::ArrayRef<double> voxel_size, int64_t stride) {
  const char* op = "dmcf::query_points";
  const std::array<double, 3> voxel = check_query_points(op, positions, voxel_size, stride);
  const at::Tensor p = positions.contiguous();
  at::Tensor out;
  AT_DISPATCH_FLOATING_TYPES(p.scalar_type(), "dmcf::query_points", [&] {
    std::vector<scalar_t> pts = voxel_lattice_points<scalar_t>(p.data_ptr<scalar_t>(), p.size(0), voxel.data());
    out = at::empty({static_cast<int64_t>(pts.size() / 3), 3}, p.options());
    std::copy(pts.begin(), pts.end(), out.data_ptr<scalar_t>());
  });
  return out;
}

}  // namespace
}  // namespace dmcf::cpu

TORCH_LIBRARY_IMPL(dmcf, CPU, m) { m.impl("query_points", dmcf::cpu::query_points_cpu); }
