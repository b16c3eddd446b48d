// CUDA registration of dmcf::query_points: validation (checks.h), then the torch-free lattice of
// query_points.cu.
#include <torch/library.h>

#include "checks.h"
#include "cuda/adapter_common.h"

namespace dmcf::cuda {
namespace {

at::Tensor query_points_cuda(const at::Tensor& positions, c10::ArrayRef<double> voxel_size, int64_t stride) {
  const char* op = "dmcf::query_points";
  const std::array<double, 3> voxel = check_query_points(op, positions, voxel_size, stride);
  const at::Tensor p = positions.contiguous();
  at::Tensor out;
  AT_DISPATCH_FLOATING_TYPES(p.scalar_type(), "dmcf::query_points (CUDA)", [&] {
    using T = scalar_t;
    run_on_device(op, p, [&](const Context& ctx) {
      query_points<T>(p.data_ptr<T>(), p.size(0), voxel.data(),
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
