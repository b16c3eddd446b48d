// Shared helpers of the operator tests: random inputs, neighbour lists built by brute force, comparisons.
#pragma once

#include <ATen/ATen.h>
#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "dmcf/ops.h"
#include "support/naive_ops.h"

namespace dmcf::test {

inline const std::vector<std::string>& all_mappings() {
  static const std::vector<std::string> v = {"ball_to_cube_radial", "ball_to_cube_volume_preserving", "identity"};
  return v;
}
inline const std::vector<std::string>& all_interpolations() {
  static const std::vector<std::string> v = {"linear", "linear_border", "nearest_neighbor"};
  return v;
}

inline at::TensorOptions f64() { return at::TensorOptions().dtype(at::kDouble); }
inline at::TensorOptions i64() { return at::TensorOptions().dtype(at::kLong); }
inline at::Tensor empty_importance(at::ScalarType t = at::kFloat) { return at::empty({0}, at::TensorOptions().dtype(t)); }

// Random points in [0,1]^3 (float64); dims == 2 puts them on the plane z = 0.
inline at::Tensor random_points(int64_t n, int dims) {
  at::Tensor p = at::rand({n, 3}, f64());
  if (dims == 2) p.select(1, 2).zero_();
  return p;
}

// max |got - want| relative to max |want| (absolute when want is all zeros); float64 arithmetic.
inline double rel_err(const at::Tensor& got, const at::Tensor& want) {
  if (want.numel() == 0) return 0.0;
  const at::Tensor g = got.detach().to(at::kDouble), w = want.detach().to(at::kDouble);
  const double scale = w.abs().max().item<double>();
  const double err = (g - w).abs().max().item<double>();
  return scale > 0 ? err / scale : err;
}

inline std::string sizes_str(const at::Tensor& t) {
  std::ostringstream s;
  s << t.sizes();
  return s.str();
}

// REQUIRE-style comparison with a readable message.
#define DMCF_CHECK_CLOSE(got, want, tol)                                                  \
  do {                                                                                     \
    const at::Tensor g_ = (got), w_ = (want);                                              \
    INFO("got sizes " << dmcf::test::sizes_str(g_) << ", want " << dmcf::test::sizes_str(w_)); \
    REQUIRE(g_.sizes() == w_.sizes());                                                     \
    const double e_ = dmcf::test::rel_err(g_, w_);                                         \
    INFO("relative error " << e_ << " (tolerance " << (tol) << ")");                     \
    CHECK(e_ <= (tol));                                                                    \
  } while (0)

// A CSR neighbour list (int64 index and row splits) with the output row of every edge.
struct EdgeList {
  at::Tensor index;       // [E] int64
  at::Tensor row_splits;  // [No+1] int64
  at::Tensor rows;        // [E] int64
  at::Tensor dist2;       // [E] float64
};

inline EdgeList brute_force_neighbors(const at::Tensor& points, const at::Tensor& queries, double radius,
                                      bool ignore_query_point) {
  const naive::Neighbors nb =
      naive::naive_radius_search(points.to(at::kDouble), queries.to(at::kDouble), radius, ignore_query_point);
  return {nb.index, nb.row_splits, naive::edge_rows(nb.row_splits), nb.distances};
}

// Keep only the edges where keep [E] (bool) is true.
inline EdgeList filter_edges(const EdgeList& e, const at::Tensor& keep, int64_t num_out) {
  EdgeList r;
  r.index = e.index.masked_select(keep);
  r.rows = e.rows.masked_select(keep);
  r.dist2 = e.dist2.masked_select(keep);
  const at::Tensor counts = at::bincount(r.rows, c10::nullopt, num_out);
  r.row_splits = at::cat({at::zeros({1}, i64()), counts.cumsum(0)}).to(at::kLong);
  return r;
}

// For nearest_neighbor, rounding at a tie c = k + 1/2 is ill-conditioned (a rounding difference flips the
// cell). Drop the edges whose grid coordinate lies within `margin` of a tie (but not exactly on one: exact
// ties, such as p = 0, are computed exactly in any precision). Axes of size 1 have no ties (one cell).
inline at::Tensor well_conditioned_edges(const at::Tensor& rel_pos, const at::Tensor& ext,
                                         std::array<int64_t, 3> kernel_dhw, bool align_corners,
                                         const at::Tensor& offset, const std::string& mapping,
                                         const std::string& interpolation, double margin = 1e-4) {
  const int64_t E = rel_pos.size(0);
  if (interpolation != "nearest_neighbor" || E == 0) return at::ones({E}, at::TensorOptions().dtype(at::kBool));
  const at::Tensor u = naive::map_to_unit_cube(rel_pos.to(at::kDouble), ext.to(at::kDouble), mapping);
  const at::Tensor c = naive::grid_coordinates(u, kernel_dhw, align_corners, offset.to(at::kDouble));
  const at::Tensor frac = c - at::floor(c);
  const at::Tensor dist = (frac - 0.5).abs();  // distance to the nearest tie
  const at::Tensor sized = at::tensor(std::vector<int64_t>{kernel_dhw[2], kernel_dhw[1], kernel_dhw[0]}).gt(1);
  const at::Tensor bad = dist.gt(0.0).logical_and(dist.lt(margin)).logical_and(sized).any(1);
  return bad.logical_not();
}

// Deterministic choices for the parts of a sweep that are not enumerated exhaustively.
struct Rng {
  std::mt19937 gen;
  explicit Rng(uint32_t seed) : gen(seed) {}
  int pick(int n) { return std::uniform_int_distribution<int>(0, n - 1)(gen); }
  bool coin() { return pick(2) == 1; }
};

// Extents of one of the four accepted shapes; kind 0: [1,1], 1: [1,3], 2: [No,1], 3: [No,3].
inline at::Tensor make_extents(int kind, int64_t num_out, double base, double spread) {
  switch (kind) {
    case 0:
      return at::full({1, 1}, base, f64());
    case 1:
      return base + spread * (2.0 * at::rand({1, 3}, f64()) - 1.0);
    case 2:
      return base + spread * (2.0 * at::rand({num_out, 1}, f64()) - 1.0);
    default:
      return base + spread * (2.0 * at::rand({num_out, 3}, f64()) - 1.0);
  }
}

inline const char* extents_kind_name(int kind) {
  static const char* names[] = {"[1,1]", "[1,3]", "[No,1]", "[No,3]"};
  return names[kind];
}

}  // namespace dmcf::test
