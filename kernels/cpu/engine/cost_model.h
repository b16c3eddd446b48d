// The cost model behind the choice of strategy in apply() and filter_gradient(): live corners, dense or
// sparse, by source or by row, and each strategy's multiply-adds and the widths it has.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "cpu/engine/corners.h"
#include "cpu/engine/edges.h"
#include "cpu/tiled_gemm.h"

namespace dmcf::cpu {

namespace detail {

// Non-zero corner weights (an upper bound of the touched (row, cell) pairs), estimated from 128 evenly spread
// runs of 32 consecutive corners: the count only steers the choice of strategy, and 32 is a multiple of the
// corners per edge (1, 2, 4 or 8), so a run holds each corner position equally often. It runs on one thread
// while the others wait: single corners spread over the list each missed the cache and the TLB.
template <typename T>
int64_t live_corners(const EdgeCorners<T>& corners) {
  constexpr int64_t kRuns = 128, kRun = 32;
  const auto live_in = [](const T* w, int64_t n) { return std::count_if(w, w + n, [](T x) { return x != T(0); }); };
  if (corners.size <= kRuns * kRun) return live_in(corners.weight, corners.size);
  int64_t live = 0;
  for (int64_t i = 0; i < kRuns; ++i) live += live_in(corners.weight + i * (corners.size - kRun) / kRuns, kRun);
  return live * corners.size / (kRuns * kRun);
}

// Dense im2col when the corners of an average row cover at least half of the cells.
inline bool prefer_dense(int64_t live, int64_t rows, int cells) { return 2 * live >= rows * int64_t(cells); }

// The filter gradient grouped by source costs sources * cells products of the filter; grouped by row (the
// im2col), one per touched (row, cell) pair. Grouping by source wins when many rows read few sources (a
// coarse-to-fine convolution).
inline bool prefer_by_source(int64_t live, int64_t rows, int64_t sources, int cells) {
  return 2 * sources * int64_t(cells) < std::min(live, rows * int64_t(cells));
}

// apply() with source features (pairs: ascc's f_i + f_j), in multiply-adds: the im2col fills cin values per
// live corner (reading two with pairs) and multiplies at most one [cin, cout] filter per touched (row, cell)
// pair, a GEMM too narrow to run at full rate below 8 output columns (priced as 8) and faster on the
// register tiles (gemm_price); transform-first multiplies every (source, cell) and then gathers cout values
// per live corner from rows of H [sources, cells, cout] in random order (with pairs, also the row's own,
// which stays in cache). Measured on DMCF's convolutions (2 cores, AMD EPYC): a gathered value costs about
// as much as 4 multiply-adds of Eigen's GEMM while H stays in cache (2.4 MB) and 24 once it does not
// (32 MB). So the im2col wins for coarse-to-fine convolutions (15k rows from 4k sources, 8 -> 32: 2.5
// against 9.1 ms; from 289 sources, 4 -> 32: 1.6 against 2.3 ms), transform-first for ascc with 2 or 3
// outputs (2D 15k points 32 -> 2: 4.9 against 5.9 ms; 3D kernel 6^3 32 -> 3: 11 against 20), where the direct
// products (direct_cost, below) now beat both.
template <typename T>
double im2col_cost(int64_t live, int64_t rows, int cells, int cin, int cout, bool pairs) {
  const double touched = std::min(double(live), double(rows) * cells);
  return double(live) * cin * (pairs ? 2 : 1) + touched * cin * std::max(cout, 8) * gemm_price<T>(cout);
}

template <typename T>
double transform_cost(int64_t live, int64_t sources, int cells, int cin, int cout, bool pairs) {
  const double h_bytes = double(sources) * cells * cout * sizeof(T);
  const double per_gathered = (h_bytes <= double(4 << 20) ? 4 : 24) + (pairs ? 1 : 0);
  return double(sources) * cells * cin * cout + double(live) * cout * per_gathered;
}

// apply() straight from the corners, in multiply-adds: every live corner multiplies its edge's feature
// with one [C, cout] filter, all of which stay in L1. Against the im2col and transform-first costs above
// (same units) this wins for narrow outputs on rows that touch few cells: ascc 32 -> 2 on DMCF's 15k
// points (transform-first: 15k x 64 x 64 products, then a gather from 7.8 MB of transformed sources).
inline double direct_cost(int64_t live, int cin, int cout) { return double(live) * cin * cout; }

// The widths apply_direct_wide has: 4 or 8 input channels, 16, 24 or 32 outputs, 4 or 8 corners an edge.
inline bool has_wide_direct(int cin, int cout, int per_edge) {
  return (cin == 4 || cin == 8) && (cout == 16 || cout == 24 || cout == 32) && (per_edge == 4 || per_edge == 8);
}

// The widths apply_by_cell has: 8 input channels into 32 outputs (whose filters outgrow L1, so that
// apply_direct_wide does not take them), 4 corners an edge (2D kernels; 3D ones were not measured).
inline bool has_by_cell(int cin, int cout, int per_edge) { return cin == 8 && cout == 32 && per_edge == 4; }

// apply_direct_wide in multiply-adds (im2col_cost's units), where it has the widths, the features are the
// sources' and the filters stay in L1 (32 KB): live * cin * cout at 0.4 each. Measured on DMCF's coarse-to-fine
// lists (bench lattice, 15k rows, ~48 live corners and ~44 touched cells a row; 2 threads, AVX-512, min of 60
// calls), against the im2col: 289 -> 15,129, 4 -> 32: 0.74 against 1.14 ms; 289 -> 3,969, 4 -> 16: 0.12
// against 0.26; 1,089 -> 3,969, 8 -> 16: 0.20 against 0.36; but 3,969 -> 15,129, 8 -> 32 (64 KB of filters):
// 1.74-1.76 against 1.80, or 1.90-1.95 with the channels in two groups of 4 each over a block of rows
// (apply_by_cell takes it). The feature gradients of fine-to-coarse convolutions into 4 channels run here too
// (the same pass over the inverted lists): 15k -> 289, 32 -> 4: 2.13-2.19 -> 1.68-1.73 ms for the backward;
// 15k -> 1,089, 24 -> 4: 2.94-3.01 -> 2.52-2.61. Other targets keep the im2col (not measured there).
template <typename T>
double wide_direct_cost(int64_t live, int cells, int cin, int cout, int per_edge, FeatureMode mode) {
#if defined(__AVX512F__)
  const bool fits = int64_t(cells) * cin * cout * int64_t(sizeof(T)) <= (32 << 10);
  if (mode == FeatureMode::Source && fits && has_wide_direct(cin, cout, per_edge))
    return 0.4 * double(live) * cin * cout;
#endif
  return INFINITY;
}

// apply_by_cell in multiply-adds (im2col_cost's units), where it has the widths and the features are the
// sources': live * cin * cout at 0.45 each. Measured on DMCF's lists (bench lattice, 2 threads, AVX-512, min
// of 60 calls): 3,969 -> 15,129, 8 -> 32: 1.50-1.64 against 1.89 ms for the im2col; 1,089 -> 15,129, 8 -> 32:
// 1.57 against 1.85. Not taken, where apply_direct_wide keeps each row's sums in registers: 4 -> 32 (1.16
// against 0.77 ms), 8 -> 16 (1,089 -> 3,969: 0.33 against 0.21); nor 16 -> 32, whose cells' filters go in two
// groups (2.86-2.91 against 2.89-2.95 for the im2col on 3,969 -> 15,129; 3.25-3.29 against 3.21-3.22 on
// 15,129 -> 15,129).
inline double by_cell_cost(int64_t live, int cin, int cout, int per_edge, FeatureMode mode) {
#if defined(__AVX512F__)
  if (mode == FeatureMode::Source && has_by_cell(cin, cout, per_edge)) return 0.45 * double(live) * cin * cout;
#endif
  return INFINITY;
}

}  // namespace detail

// Whether rows that read these corners are better grouped by source (see detail::prefer_by_source).
template <typename T>
bool reads_few_sources(const EdgeCorners<T>& corners, int64_t rows, int64_t sources, int cells) {
  return detail::prefer_by_source(detail::live_corners(corners), rows, sources, cells);
}

}  // namespace dmcf::cpu
