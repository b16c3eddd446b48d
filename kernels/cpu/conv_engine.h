// The CPU engine behind cconv, ascc and their gradients. Free of torch types: raw pointers, sizes, OpenMP
// and Eigen's GEMM.
//
// Every pass is "rows x edges x corners": row r owns the CSR edges [splits[r], splits[r+1]); edge e reads a
// feature vector (of its source point, of its row, or their sum) and scatters it into the kernel cells of
// its interpolation corners with weights that already hold every scale (corner weight, neighbour importance,
// input importance, normalisation). The forward, the feature gradient (the same pass over inverted lists
// with transposed filters) and the filter gradient (the im2col matrix times the output gradient) differ only
// in which lists, features and filter layout they get.
//
// Per block of rows the engine builds the im2col matrix in one of two forms:
//  - dense: [rows, cells * C] and one GEMM with the filters viewed as [cells * C, Cout]; right when most
//    cells of a row are touched (cross-scale and 3D convolutions);
//  - sparse: only the touched (row, cell) pairs, grouped by cell, and one small GEMM per cell; right for
//    DMCF's scale-0 layers, where ~5 neighbours touch ~20 of 64 cells.
// apply() may instead transform the sources first or multiply straight from the corners (apply_direct,
// apply_direct_wide, apply_by_cell), by the cost estimates of cost_model.h.
//
// The parts live in cpu/engine/, one header per concept (scratch memory, corners, edges, the fill, each
// strategy, the cost model, the filter gradient); this header holds apply(), which picks a strategy.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <vector>

#include "cpu/engine/by_cell.h"
#include "cpu/engine/corners.h"
#include "cpu/engine/cost_model.h"
#include "cpu/engine/direct.h"
#include "cpu/engine/edges.h"
#include "cpu/engine/filter_gradient.h"
#include "cpu/engine/im2col.h"
#include "cpu/engine/scratch.h"
#include "cpu/engine/transform.h"
#include "cpu/engine/wide_direct.h"
#include "cpu/tiled_gemm.h"

namespace dmcf::cpu {

// How apply() writes its output: Set overwrites it (whatever the memory held: the operators allocate it
// uninitialised, and the dense im2col's GEMM writes it once instead of adding to zeros), Add adds to it.
enum class Write { Set, Add };

// out[r] (+)= sum over the edges of row r, corners c: weight * filters[cell_c]^T feature(edge).
// filters: [cells, C, cout] row-major; out: [rows, cout]. bf16: the dense im2col's products in bfloat16
// where the build and shapes allow (bf16_filters); the operators ask for it in their forward only.
// check_values: the sources and cells are checked here (ValuesOutOfRange), by the im2col fill as it reads
// them (ValueRange).
template <typename T, typename Index>
void apply(const EdgeList<Index>& list, const EdgeCorners<T>& corners, const EdgeFeatures<T>& f, int cells,
           const T* filters, int cout, T* out, Write write, bool bf16 = false, bool check_values = false) {
  using Mat = detail::RowMajor<T>;
  const int C = f.channels;
  const auto clear = [&] {
    if (write == Write::Set) std::fill(out, out + list.rows * cout, T(0));
  };
  if (list.rows == 0 || cout == 0) return;
  if (C == 0) return clear();
  const int64_t live = detail::live_corners(corners);
  // Pair features (ascc) transform once when rows and sources are one point set: H then serves both ends.
  const bool pairs = f.mode == FeatureMode::Sum;
  const bool transformable = f.mode == FeatureMode::Source || (pairs && f.row == f.src && f.sources == list.rows);
  const double im2col = detail::im2col_cost<T>(live, list.rows, cells, C, cout, pairs);
  const double transform = transformable ? detail::transform_cost<T>(live, f.sources, cells, C, cout, pairs) : INFINITY;
  const bool direct = cout < 8 && detail::direct_cost(live, C, cout) < std::min(im2col, transform);
  const bool wide_direct = !direct && detail::wide_direct_cost<T>(live, cells, C, cout, corners.per_edge, f.mode) <
                                    std::min(im2col, transform);
  // (Not against bfloat16 products: 3,969 -> 15k, 8 -> 32 took 1.51-1.66 ms grouped by cell, 1.31-1.32 so. Its
  // 32-bit corner counts hold any list whose corners do: int64 counts ran 1-2% slower.)
  const bool by_cell = !direct && !detail::bf16_products<T>(bf16, cout) && corners.size <= INT32_MAX &&
                       detail::by_cell_cost(live, C, cout, corners.per_edge, f.mode) < std::min(im2col, transform);
  if (direct || wide_direct || by_cell || transform < im2col) {
    if (check_values) detail::require_in_range(list, corners, cells, f.sources);
    if (wide_direct) return detail::apply_direct_wide(list, corners, f, filters, cout, out, write == Write::Add);
    if (by_cell) return detail::apply_by_cell(list, corners, f, cells, filters, cout, out, write == Write::Add);
    clear();
    if (direct) return detail::apply_direct(list, corners, f, cells, filters, cout, out);
    return detail::transform_then_gather(list, corners, f, cells, filters, cout, out);
  }
  const bool dense = detail::prefer_dense(live, list.rows, cells);
  const int64_t bs = detail::block_rows<T>(dense, cells, C, list.rows);
  const int64_t blocks = (list.rows + bs - 1) / bs;
  const std::vector<uint32_t> packed = detail::bf16_filters(bf16 && dense, filters, int64_t(cells) * C, cout);
  const std::vector<T> wide = dense ? detail::widened_filters(filters, int64_t(cells) * C, cout) : std::vector<T>();
  std::atomic<bool> out_of_range{false};
  const detail::ValueRange range{static_cast<uint64_t>(f.sources), static_cast<uint32_t>(cells)};
#pragma omp parallel if (blocks > 1 && im2col > detail::kSerialWork)
  {
    detail::Block<T>& b = detail::thread_block<T>();
    std::vector<T> tmp;
#pragma omp for schedule(dynamic, 1)
    for (int64_t blk = 0; blk < blocks; ++blk) {
      const int64_t first = blk * bs, count = std::min(bs, list.rows - first);
      if (!detail::build_block(list, corners, f, cells, dense, first, count, b, !packed.empty(),
                               check_values ? &range : nullptr)) {
        out_of_range.store(true, std::memory_order_relaxed);
        continue;
      }
      Eigen::Map<Mat> o(out + first * cout, count, cout);
      if (dense) {
        detail::dense_product(b, int64_t(cells) * C, C, filters, packed.empty() ? nullptr : packed.data(), wide,
                              cout, out + first * cout, write == Write::Add);
        continue;
      }
      if (write == Write::Set) o.setZero();
      for (int k = 0; k < cells; ++k) {
        const int32_t s0 = b.cell_start[k], m = b.cell_start[k + 1] - s0;
        if (m == 0) continue;
        tmp.resize(int64_t(m) * cout);
        gemm<T>(m, cout, C, b.a.data() + int64_t(s0) * C, C, filters + int64_t(k) * C * cout, tmp.data(), false);
        Eigen::Map<Mat> t(tmp.data(), m, cout);
        for (int32_t i = 0; i < m; ++i) o.row(b.slot_row[s0 + i]) += t.row(i);
      }
    }
  }
  if (out_of_range.load()) throw ValuesOutOfRange();
}

}  // namespace dmcf::cpu
