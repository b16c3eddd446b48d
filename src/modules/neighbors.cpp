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
  auto found = ops::radius_search(points, queries, radius, ignore_query_points, window != Window::None);
  NeighborList list;
  list.index = found.index;
  list.row_splits = found.row_splits;
  list.importance = window_importance(found.distances, radius, window);
  return list;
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
