// CUDA registration of dmcf::radius_search: validation (checks.h), then the torch-free grid search of
// radius_search.cu.
#include <torch/library.h>

#include "checks.h"
#include "cuda/adapter_common.h"

namespace dmcf::cuda {
namespace {

std::tuple<at::Tensor, at::Tensor, at::Tensor> radius_search_cuda(const at::Tensor& points, const at::Tensor& queries,
                                                                  double radius, bool ignore_query_point,
                                                                  bool return_distances) {
  const char* op = "dmcf::radius_search";
  check_radius_search(op, points, queries, radius);
  const at::Tensor p = points.contiguous(), q = queries.contiguous();
  at::Tensor splits = at::empty({q.size(0) + 1}, points.options().dtype(at::kLong));
  at::Tensor index, distances = at::empty({0}, points.options());
  AT_DISPATCH_FLOATING_TYPES(points.scalar_type(), "dmcf::radius_search (CUDA)", [&] {
    using T = scalar_t;
    run_on_device(op, points, [&](const Context& ctx) {
      radius_search<T>(p.data_ptr<T>(), p.size(0), q.data_ptr<T>(), q.size(0), static_cast<T>(radius),
                       ignore_query_point, splits.data_ptr<int64_t>(),
                       [&](int64_t num_edges) {
                         index = at::empty({num_edges}, points.options().dtype(at::kInt));
                         if (return_distances) distances = at::empty({num_edges}, points.options());
                         return std::make_pair(index.data_ptr<int32_t>(),
                                               return_distances ? distances.data_ptr<T>() : static_cast<T*>(nullptr));
                       },
                       ctx);
    });
  });
  return {index, splits, distances};
}

}  // namespace
}  // namespace dmcf::cuda

TORCH_LIBRARY_IMPL(dmcf, CUDA, m) { m.impl("radius_search", dmcf::cuda::radius_search_cuda); }
