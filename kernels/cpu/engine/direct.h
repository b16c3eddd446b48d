// The direct strategy for narrow outputs: every live corner multiplies its edge's feature with its cell's
// filters, without an im2col.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "cpu/engine/corners.h"
#include "cpu/engine/cost_model.h"
#include "cpu/engine/edges.h"
#include "cpu/engine/fill.h"
#include "cpu/engine/scratch.h"

namespace dmcf::cpu {

namespace detail {

// out[r] += sum over the row's live corners: weight * filters[cell]^T feature(edge), with the filters
// transposed to [cells, cout, C] so that each output is a C-long product. kC, kOut > 0 fix C and cout at
// compile time: the row's partial products then stay in registers (a buffer in memory made each corner wait
// for the previous one's store) until one horizontal sum per output.
template <int kC, int kOut, typename T, typename Index>
void apply_direct(const EdgeList<Index>& list, const EdgeCorners<T>& corners, const EdgeFeatures<T>& f, int cells,
                  const T* filters, int cout_any, T* out) {
  const int C = kC > 0 ? kC : f.channels, cout = kOut > 0 ? kOut : cout_any;
  std::vector<T> wt(int64_t(cells) * cout * C);  // [cells, cout, C]
  for (int k = 0; k < cells; ++k)
    for (int c = 0; c < C; ++c)
      for (int o = 0; o < cout; ++o) wt[(int64_t(k) * cout + o) * C + c] = filters[(int64_t(k) * C + c) * cout + o];
  const bool parallel = direct_cost(corners.size, C, cout) > kSerialWork;
#pragma omp parallel if (parallel)
  {
    constexpr int kAcc = kC > 0 && kOut > 0 ? kC * kOut : 1;
    alignas(64) T fixed[kAcc];
    std::vector<T> any(kAcc > 1 ? 0 : int64_t(cout) * C);
    T* acc = kAcc > 1 ? fixed : any.data();
#pragma omp for schedule(dynamic, 64)
    for (int64_t r = 0; r < list.rows; ++r) {
      std::fill(acc, acc + cout * C, T(0));
      for_each_corner<kC>(list, corners, f, r, [&](int32_t cell, T w, const T* x) {
        const T* wc = wt.data() + int64_t(cell) * cout * C;
        for (int o = 0; o < cout; ++o) {
#pragma omp simd
          for (int c = 0; c < C; ++c) acc[o * C + c] += w * x[c] * wc[o * C + c];
        }
      });
      for (int o = 0; o < cout; ++o) {
        T sum = T(0);
#pragma omp simd reduction(+ : sum)
        for (int c = 0; c < C; ++c) sum += acc[o * C + c];
        out[r * cout + o] += sum;
      }
    }
  }
}

template <int kOut, typename T, typename Index>
void apply_direct(const EdgeList<Index>& list, const EdgeCorners<T>& corners, const EdgeFeatures<T>& f, int cells,
                  const T* filters, int cout, T* out) {
  switch (f.channels) {
    case 4: return apply_direct<4, kOut>(list, corners, f, cells, filters, cout, out);
    case 8: return apply_direct<8, kOut>(list, corners, f, cells, filters, cout, out);
    case 16: return apply_direct<16, kOut>(list, corners, f, cells, filters, cout, out);
    case 24: return apply_direct<24, kOut>(list, corners, f, cells, filters, cout, out);
    case 32: return apply_direct<32, kOut>(list, corners, f, cells, filters, cout, out);
    default: return apply_direct<0, 0>(list, corners, f, cells, filters, cout, out);
  }
}

template <typename T, typename Index>
void apply_direct(const EdgeList<Index>& list, const EdgeCorners<T>& corners, const EdgeFeatures<T>& f, int cells,
                  const T* filters, int cout, T* out) {
  switch (cout) {
    case 2: return apply_direct<2>(list, corners, f, cells, filters, cout, out);
    case 3: return apply_direct<3>(list, corners, f, cells, filters, cout, out);
    case 4: return apply_direct<4>(list, corners, f, cells, filters, cout, out);
    default: return apply_direct<0, 0>(list, corners, f, cells, filters, cout, out);
  }
}

}  // namespace detail

}  // namespace dmcf::cpu
