#include "modules/neighbors.h"

#include <ATen/ATen.h>
#include <ATen/core/grad_mode.h>
#include <ATen/Dispatch.h>
#include <ATen/Parallel.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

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
// below (so both give the same values, but for LibTorch 2.x's vectorised sqrt, which is at times 1 ulp off).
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

// The fewest rows a task of the loops over a list's rows takes (DMCF's 15k lists: ~11 edges a row).
constexpr int64_t kRowGrain = 1024;

// A list for the raw loops over its rows: contiguous CPU tensors, an int32 or int64 index, int64 splits.
bool raw_rows_fit(const NeighborList& list) {
  const auto index_type = list.index.scalar_type();
  return list.index.is_cpu() && list.row_splits.is_cpu() && list.index.is_contiguous() &&
         list.row_splits.is_contiguous() && (index_type == at::kInt || index_type == at::kLong) &&
         list.row_splits.scalar_type() == at::kLong && list.row_splits.numel() > 0;
}

// counts[r] = how many of row r's values (values[splits[r]], ..., values[splits[r + 1] - 1]) satisfy `keep`,
// for rows [0, rows), in parallel.
template <typename V, typename Keep>
void count_per_row(const int64_t* splits, int64_t rows, const V* values, Keep keep, int64_t* counts) {
  at::parallel_for(0, rows, kRowGrain, [&](int64_t lo, int64_t hi) {
    for (int64_t r = lo; r < hi; ++r) counts[r] = std::count_if(values + splits[r], values + splits[r + 1], keep);
  });
}

// without_coincident's edges on the CPU: each row's kept edges counted, then copied, both in parallel (its
// ATen form, masked_select and cumsum on one thread each, took 0.8 ms of DMCF's 15k step).
void drop_coincident_rows(const NeighborList& list, NeighborList& out) {
  const int64_t rows = list.row_splits.numel() - 1;
  const int64_t* splits = list.row_splits.data_ptr<int64_t>();
  out.row_splits = at::empty_like(list.row_splits);
  int64_t* kept = out.row_splits.data_ptr<int64_t>();
  AT_DISPATCH_FLOATING_TYPES(list.squared_distances.scalar_type(), "without_coincident", [&] {
    const scalar_t* d2 = list.squared_distances.data_ptr<scalar_t>();
    kept[0] = 0;
    count_per_row(splits, rows, d2, [](scalar_t d) { return d != 0; }, kept + 1);
    for (int64_t r = 0; r < rows; ++r) kept[r + 1] += kept[r];
    out.squared_distances = at::empty({kept[rows]}, list.squared_distances.options());
    out.index = at::empty({kept[rows]}, list.index.options());
    scalar_t* d2_out = out.squared_distances.data_ptr<scalar_t>();
    AT_DISPATCH_INDEX_TYPES(list.index.scalar_type(), "without_coincident", [&] {
      const index_t* from = list.index.data_ptr<index_t>();
      index_t* to = out.index.data_ptr<index_t>();
      at::parallel_for(0, rows, kRowGrain, [&](int64_t lo, int64_t hi) {
        for (int64_t r = lo; r < hi; ++r)
          for (int64_t e = splits[r], o = kept[r]; e < splits[r + 1]; ++e)
            if (d2[e] != 0) {
              to[o] = from[e];
              d2_out[o++] = d2[e];
            }
      });
    });
  });
}

// The ATen form of counting per row, for lists the raw loops do not take: how many edges that `mask` marks come
// before each of `splits` (the exclusive prefix sum of mask, read at those row starts).
at::Tensor marked_before(const at::Tensor& mask, const at::Tensor& splits) {
  return at::cat({at::zeros({1}, splits.options()), mask.cumsum(0)}).index_select(0, splits);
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
  NeighborList out;
  if (raw_rows_fit(list) && raw_loop_fits(list.squared_distances)) {
    drop_coincident_rows(list, out);
  } else {
    const at::Tensor keep = list.squared_distances != 0;
    out.index = list.index.masked_select(keep);
    out.squared_distances = list.squared_distances.masked_select(keep);
    out.row_splits = marked_before(keep, list.row_splits);
  }
  out.importance = window_importance(out.squared_distances, radius, window);
  return out;
}

at::Tensor count_sources_below(const NeighborList& list, int64_t rows, int64_t limit) {
  if (rows < 0 || rows >= list.row_splits.numel())
    throw std::invalid_argument("count_sources_below: rows: expected 0 to " +
                                std::to_string(list.row_splits.numel() - 1) + " (the list's rows), got " +
                                std::to_string(rows));
  if (!raw_rows_fit(list)) {
    // Edges with a source below limit before each of the first rows + 1 row starts, differenced.
    const at::Tensor splits = list.row_splits.slice(0, 0, rows + 1);
    const at::Tensor edges = list.index.slice(0, 0, splits[rows].item<int64_t>());
    const at::Tensor before = marked_before(edges < limit, splits);
    return before.slice(0, 1) - before.slice(0, 0, rows);
  }
  at::Tensor counts = at::empty({rows}, list.row_splits.options());
  const int64_t* splits = list.row_splits.data_ptr<int64_t>();
  int64_t* c = counts.data_ptr<int64_t>();
  AT_DISPATCH_INDEX_TYPES(list.index.scalar_type(), "count_sources_below", [&] {
    count_per_row(splits, rows, list.index.data_ptr<index_t>(), [&](index_t j) { return j < limit; }, c);
  });
  return counts;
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
