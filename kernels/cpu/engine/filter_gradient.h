// The filter gradient: the im2col blocks times the output gradient, or straight from the corners for narrow
// outputs.
#pragma once

#include <omp.h>

#include <Eigen/Core>
#include <algorithm>
#include <cstdint>
#include <vector>

#include "cpu/engine/corners.h"
#include "cpu/engine/cost_model.h"
#include "cpu/engine/edges.h"
#include "cpu/engine/fill.h"
#include "cpu/engine/im2col.h"
#include "cpu/engine/scratch.h"
#include "cpu/tiled_gemm.h"

namespace dmcf::cpu {

namespace detail {

// The filter gradient without an im2col, for narrow outputs (below 8 columns: the im2col's GEMM would run
// far below its rate) on rows that touch each cell about once: every live corner adds
// (weight * feature(edge)) grad_out[r]^T to its cell. Costs live * C * cout multiply-adds against the
// im2col's touched * C * 8 (priced as in im2col_cost). ascc 32 -> 2 on 15k random points, the
// filter-gradient call with its corners: 1.8 and 2.3 against 4.2 and 5.9 ms (two same-run pairs).
inline bool prefer_direct_filter_gradient(int64_t live, int64_t rows, int cells, int cout) {
  return cout < 8 && double(live) * cout < std::min(double(live), double(rows) * cells) * 8;
}

template <typename T, typename Index>
void filter_gradient_direct(const EdgeList<Index>& list, const EdgeCorners<T>& corners, const EdgeFeatures<T>& f,
                            int cells, const T* grad_out, int cout, T* grad_filters) {
  const int C = f.channels;
  const int64_t size = int64_t(cells) * C * cout;
  std::vector<std::vector<T>> partial(omp_get_max_threads());  // [cells, cout, C]: C contiguous
#pragma omp parallel if (list.rows > kSerialRows)
  {
    std::vector<T>& acc = partial[omp_get_thread_num()];
    acc.assign(size, T(0));
#pragma omp for schedule(static)
    for (int64_t r = 0; r < list.rows; ++r) {
      const T* g = grad_out + r * cout;
      for_each_corner<0>(list, corners, f, r, [&](int32_t cell, T w, const T* x) {
        T* a = acc.data() + int64_t(cell) * cout * C;
        for (int o = 0; o < cout; ++o) add_scaled<0>(C, w * g[o], x, a + int64_t(o) * C);
      });
    }
  }
  for (const auto& acc : partial)  // in thread order
    if (!acc.empty())
      for (int k = 0; k < cells; ++k)
        for (int o = 0; o < cout; ++o)
          for (int c = 0; c < C; ++c)
            grad_filters[(int64_t(k) * C + c) * cout + o] += acc[(int64_t(k) * cout + o) * C + c];
}

}  // namespace detail

// grad_filters[cell, :, :] += sum over rows and edges: (weight * feature(edge)) grad_out[r]^T.
// grad_out: [rows, cout]; grad_filters: [cells, C, cout]. Threads accumulate privately and are summed in
// thread order, so results are deterministic for a given thread count.
template <typename T, typename Index>
void filter_gradient(const EdgeList<Index>& list, const EdgeCorners<T>& corners, const EdgeFeatures<T>& f,
                     int cells, const T* grad_out, int cout, T* grad_filters) {
  using Mat = detail::RowMajor<T>;
  const int C = f.channels;
  const int64_t size = int64_t(cells) * C * cout;
  if (list.rows == 0 || size == 0) return;
  const int64_t live = detail::live_corners(corners);
  if (detail::prefer_direct_filter_gradient(live, list.rows, cells, cout))
    return detail::filter_gradient_direct(list, corners, f, cells, grad_out, cout, grad_filters);
  const bool dense = detail::prefer_dense(live, list.rows, cells);
  const int64_t bs = detail::block_rows<T>(dense, cells, C, list.rows);
  const int64_t blocks = (list.rows + bs - 1) / bs;
  std::vector<std::vector<T>> partial(omp_get_max_threads());
#pragma omp parallel if (blocks > 1)
  {
    std::vector<T>& acc = partial[omp_get_thread_num()];
    acc.assign(size, T(0));
    detail::Block<T>& b = detail::thread_block<T>();
    std::vector<T> g;
#pragma omp for schedule(static)
    for (int64_t blk = 0; blk < blocks; ++blk) {
      const int64_t first = blk * bs, count = std::min(bs, list.rows - first);
      detail::build_block(list, corners, f, cells, dense, first, count, b);
      Eigen::Map<const Mat> go(grad_out + first * cout, count, cout);
      if (dense) {
        const int64_t k = int64_t(cells) * C;
        gemm<T>(k, cout, count, b.a.data(), k, go.data(), acc.data(), true, /*a_transposed=*/true);
        continue;
      }
      for (int k = 0; k < cells; ++k) {
        const int32_t s0 = b.cell_start[k], m = b.cell_start[k + 1] - s0;
        if (m == 0) continue;
        g.resize(int64_t(m) * cout);
        Eigen::Map<Mat> gk(g.data(), m, cout);
        for (int32_t i = 0; i < m; ++i) gk.row(i) = go.row(b.slot_row[s0 + i]);
        gemm<T>(C, cout, m, b.a.data() + int64_t(s0) * C, C, g.data(), acc.data() + int64_t(k) * C * cout, true,
                /*a_transposed=*/true);
      }
    }
  }
  for (const auto& acc : partial)
    if (!acc.empty()) Eigen::Map<Eigen::Matrix<T, Eigen::Dynamic, 1>>(grad_filters, size) +=
                          Eigen::Map<const Eigen::Matrix<T, Eigen::Dynamic, 1>>(acc.data(), size);
}

}  // namespace dmcf::cpu
