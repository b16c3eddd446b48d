// CPU kernel of dmcf::radius_search.
#include <ATen/ATen.h>
#include <torch/library.h>

#include "checks.h"
#include "cpu/neighbor_search.h"

namespace dmcf::cpu {
namespace {

std::tuple<at::Tensor, at::Tensor, at::Tensor> radius_search_cpu(const at::Tensor& points, const at::Tensor& queries,
                                                                 double radius, bool ignore_query_point,
                                                                 bool return_distances) {
  const char* op = "dmcf::radius_search";
  check_radius_search(op, points, queries, radius);
  const at::Tensor p = points.contiguous(), q = queries.contiguous();
  at::Tensor splits = at::empty({q.size(0) + 1}, points.options().dtype(at::kLong));
  at::Tensor index, distances = at::empty({0}, points.options());
  AT_DISPATCH_FLOATING_TYPES(points.scalar_type(), "dmcf::radius_search", [&] {
    using T = scalar_t;
    radius_search<T>(p.data_ptr<T>(), p.size(0), q.data_ptr<T>(), q.size(0), static_cast<T>(radius),
                     ignore_query_point, splits.data_ptr<int64_t>(), [&](int64_t num_edges) {
                       index = at::empty({num_edges}, points.options().dtype(at::kInt));
                       if (return_distances) distances = at::empty({num_edges}, points.options());
                       return std::make_pair(index.data_ptr<int32_t>(),
                                             return_distances ? distances.data_ptr<T>() : static_cast<T*>(nullptr));
                     });
  });
  return {index, splits, distances};
}

}  // namespace
}  // namespace dmcf::cpu

TORCH_LIBRARY_IMPL(dmcf, CPU, m) { m.impl("radius_search", dmcf::cpu::radius_search_cpu); }
