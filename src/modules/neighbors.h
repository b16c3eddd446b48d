// Neighbour lists for the convolution modules: one radius search plus the window values, computed once and
// shared by every convolution that reads the same point sets with the same radius.
#pragma once

#include <ATen/core/Tensor.h>

#include <string>

namespace dmcf {

// Window functions of cconv.md 2: neighbour importance from the squared distance relative to the radius.
enum class Window { None, Poly6, Peak };

// "none", "poly6" or "peak"; anything else throws, naming the accepted values.
Window parse_window(const std::string& name);

struct NeighborList {
  at::Tensor index;       // [E] int32 (int64 accepted)
  at::Tensor row_splits;  // [num_queries + 1] int64, from 0 to E
  at::Tensor importance;  // [E] window values, or empty for Window::None
  at::Tensor squared_distances;  // [E] (find_neighbors), or undefined (transposed)
  // The interpolation corners of the layers that read this list (ContinuousConv::add_corners), or undefined.
  at::Tensor corner_cells, corner_weights;
};

// Neighbours of each query point among points within radius (inclusive), with window importances.
NeighborList find_neighbors(const at::Tensor& points, const at::Tensor& queries, double radius, Window window,
                            bool ignore_query_points);

// What find_neighbors(points, points, radius, window, true) returns, from `list` = find_neighbors(points,
// points, radius, any window, false): its edges without those of zero distance, with `window`'s importances.
// Filtering instead of searching again; zero distance stands for equal coordinates (as the search's
// ignore_query_points), which differ only for points closer than ~1e-19.
NeighborList without_coincident(const NeighborList& list, double radius, Window window);

// For each of the first `rows` rows of list: how many of its edges have a source below `limit` ([rows] int64;
// DMCF's fluid neighbours: P -> P's fluid rows and fluid sources). rows beyond the list's throw.
at::Tensor count_sources_below(const NeighborList& list, int64_t rows, int64_t limit);

// The list of the opposite direction (queries and points swapped, same radius and window) from `list`, whose
// sources are num_points points: the same edges and importances without a second search (CPU tensors; no
// corners). Equal to find_neighbors with the arguments swapped (ignore_query_points false).
NeighborList transposed(const NeighborList& list, int64_t num_points);

// The window applied to squared distances (no gradient flows through it).
at::Tensor window_importance(const at::Tensor& squared_distances, double radius, Window window);

}  // namespace dmcf
