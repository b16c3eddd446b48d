// CPU kernel of dmcf::transpose_neighbors.
#include <ATen/ATen.h>
#include <torch/library.h>

#include "checks.h"
#include "cpu/csr_transpose.h"
#include "tensor_views.h"

namespace dmcf::cpu {
namespace {

std::tuple<at::Tensor, at::Tensor, at::Tensor> transpose_neighbors_cpu(const at::Tensor& neighbors_index,
                                                                       const at::Tensor& neighbors_row_splits,
                                                                       int64_t num_points) {
  const int64_t rows =
      check_transpose_neighbors("dmcf::transpose_neighbors", neighbors_index, neighbors_row_splits, num_points);
  const at::Tensor index = neighbors_index.contiguous(), splits = neighbors_row_splits.contiguous();
  at::Tensor out_index = at::empty_like(index), edge_of = at::empty(index.sizes(), splits.options());
  at::Tensor out_splits = at::empty({num_points + 1}, splits.options());
  dispatch_index(index, [&](auto tag) {
    using Index = decltype(tag);
    transpose_csr(rows, splits.data_ptr<int64_t>(), index.data_ptr<Index>(), nullptr, num_points,
                  out_splits.data_ptr<int64_t>(), out_index.data_ptr<Index>(), edge_of.data_ptr<int64_t>());
  });
  return {out_index, out_splits, edge_of};
}

}  // namespace
}  // namespace dmcf::cpu

TORCH_LIBRARY_IMPL(dmcf, CPU, m) { m.impl("transpose_neighbors", dmcf::cpu::transpose_neighbors_cpu); }
