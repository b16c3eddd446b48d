// CUDA registration of dmcf::query_points: the CPU kernel's argument checks (kernels/cpu/query_points.cpp
// keeps them inline; they belong in checks.cpp), then the torch-free lattice of query_points.cu.
#include <torch/library.h>

#include "cuda/adapter_common.h"

namespace dmcf::cuda {
namespace {

at::Tensor query_points_cuda(const at::Tensor& positions, c10::ArrayRef<double> voxel_size, int64_t stride) {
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
  AT_DISPATCH_FLOATING_TYPES(p.scalar_type(), "dmcf::query_points (CUDA)", [&] {
    using T = scalar_t;
    run_on_device(op, p, [&](const Context& ctx) {
      query_points<T>(p.data_ptr<T>(), p.size(0), voxel,
                      [&](int64_t count) {
                        out = at::empty({count, 3}, p.options());
                        return out.data_ptr<T>();
                      },
                      ctx);
    });
  });
  return out;
}

}  // namespace
}  // namespace dmcf::cuda

TORCH_LIBRARY_IMPL(dmcf, CUDA, m) { m.impl("query_points", dmcf::cuda::query_points_cuda); }
