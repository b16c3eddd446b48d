#include "modules/neighbors.h"

#include <ATen/ATen.h>
#include <ATen/Dispatch.h>
#include <ATen/Parallel.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "dmcf/ops.h"
#include "modules/raw_loop.h"

namespace dmcf {

Window parse_window(const std::string& name) {
  if (name == "none") return Window::None;
  if (name == "poly6") return Window::Poly6;
  if (name == "peak") return Window::Peak;
  throw std::invalid_argument("window: expected one of none, poly6, peak, got '" + name + "'");
}

namespace {

// The windows of cconv.md 2 on q = squared distance / radius^2, in the order of operations of their ATen form
// below (so both give the same values).
template <typename T>
T window_of(Window window, T q) {
  if (window == Window::Poly6) {
    const T t = T(1) - q;
    return std::clamp(t * t * t, T(0), T(1));
  }
  return T(1) - T(2) * std::sqrt(q) + q;  // peak: (1 - sqrt(q))^2
}

// values[perm] for perm a permutation of values' positions (transpose_neighbors' edge_of, int64); on the CPU
// in parallel, where LibTorch 1.13's index_select of a 1-D tensor ran on one thread (DMCF's 15k step: 6
// gathers of ~180k edges, 0.6% of it).
at::Tensor permuted(const at::Tensor& values, const at::Tensor& perm) {
  if (!raw_loop_fits(values) || values.dim() != 1 || values.numel() != perm.numel() || !perm.is_contiguous() ||
      perm.scalar_type() != at::kLong)
    return values.index_select(0, perm);
  at::Tensor out = at::empty_like(values);
  AT_DISPATCH_FLOATING_TYPES(values.scalar_type(), "permuted", [&] {
    const scalar_t* v = values.data_ptr<scalar_t>();
    const int64_t* from = perm.data_ptr<int64_t>();
    scalar_t* o = out.data_ptr<scalar_t>();
    at::parallel_for(0, perm.numel(), 1 << 15, [&](int64_t lo, int64_t hi) {
      for (int64_t i = lo; i < hi; ++i) o[i] = v[from[i]];
    });
  });
  return out;
}

}  // namespace

at::Tensor window_importance(const at::Tensor& squared_distances, double radius, Window window) {
  if (window == Window::None) return at::empty({0}, squared_distances.options());
  at::NoGradGuard no_grad;
  // On the CPU one pass over the distances: the ATen expression's four passes, each a parallel region and a
  // fresh tensor, cost DMCF's 15k step ~40 regions.
  if (raw_loop_fits(squared_distances)) {
    at::Tensor out = at::empty_like(squared_distances);
    AT_DISPATCH_FLOATING_TYPES(squared_distances.scalar_type(), "window_importance", [&] {
      const scalar_t* d2 = squared_distances.data_ptr<scalar_t>();
      scalar_t* w = out.data_ptr<scalar_t>();
      const auto r2 = static_cast<scalar_t>(radius * radius);
      at::parallel_for(0, squared_distances.numel(), 1 << 15, [&](int64_t lo, int64_t hi) {
        for (int64_t i = lo; i < hi; ++i) w[i] = window_of(window, d2[i] / r2);
      });
    });
    return out;
  }
  const at::Tensor q = squared_distances / (radius * radius);
  if (window == Window::Poly6) return at::clamp(at::pow(1 - q, 3), 0, 1);
  return 1 - 2 * at::sqrt(q) + q;  // peak: (1 - sqrt(q))^2
}

NeighborList find_neighbors(const at::Tensor& points, const at::Tensor& queries, double radius, Window window,
                            bool ignore_query_points) {
  at::NoGradGuard no_grad;
  auto found = ops::radius_search(points, queries, radius, ignore_query_points, /*return_distances=*/true);
  NeighborList list;
  list.index = found.index;
  list.row_splits = found.row_splits;
  list.importance = window_importance(found.distances, radius, window);
  list.squared_distances = found.distances;
  return list;
}

NeighborList without_coincident(const NeighborList& list, double radius, Window window) {
  if (!list.squared_distances.defined())
    throw std::invalid_argument("without_coincident: the list has no squared distances (a transposed list)");
  at::NoGradGuard no_grad;
  const at::Tensor keep = list.squared_distances != 0;
  NeighborList out;
  out.index = list.index.masked_select(keep);
  out.squared_distances = list.squared_distances.masked_select(keep);
  out.importance = window_importance(out.squared_distances, radius, window);
  // Kept edges before each row start: the exclusive prefix sum of keep, read at the old row splits.
  const at::Tensor kept_before = at::cat({at::zeros({1}, list.row_splits.options()), keep.cumsum(0)});
  out.row_splits = kept_before.index_select(0, list.row_splits);
  return out;
}

NeighborList transposed(const NeighborList& list, int64_t num_points) {
  at::NoGradGuard no_grad;
  const auto t = ops::transpose_neighbors(list.index, list.row_splits, num_points);
  NeighborList out;
  out.index = t.index;
  out.row_splits = t.row_splits;
  out.importance = list.importance.numel() ? permuted(list.importance, t.edge_of) : list.importance;
  return out;
}

}  // namespace dmcf
