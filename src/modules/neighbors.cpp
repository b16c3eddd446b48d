#include "modules/neighbors.h"

#include <ATen/ATen.h>

#include <stdexcept>

#include "dmcf/ops.h"

namespace dmcf {

Window parse_window(const std::string& name) {
  if (name == "none") return Window::None;
  if (name == "poly6") return Window::Poly6;
  if (name == "peak") return Window::Peak;
  throw std::invalid_argument("window: expected one of none, poly6, peak, got '" + name + "'");
}

at::Tensor window_importance(const at::Tensor& squared_distances, double radius, Window window) {
  if (window == Window::None) return at::empty({0}, squared_distances.options());
  at::NoGradGuard no_grad;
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
  out.importance = list.importance.numel() ? list.importance.index_select(0, t.edge_of) : list.importance;
  return out;
}

}  // namespace dmcf
