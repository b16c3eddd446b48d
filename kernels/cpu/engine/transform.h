// The transform-first strategy (by source): every source times every cell's filters once, then gathered
// along the edges.
#pragma once

#include <omp.h>

#include <algorithm>
#include <cstdint>
#include <vector>

#include "cpu/engine/corners.h"
#include "cpu/engine/edges.h"
#include "cpu/engine/scratch.h"
#include "cpu/tiled_gemm.h"

namespace dmcf::cpu {

namespace detail {

// out[r] += sum along the edges of row r: weight * H[src(e), cell] (pairs: weight * (H[src(e), cell] +
// H[r, cell])), H = [sources, cells, cout]. kOut > 0 fixes cout at compile time (as for_each_corner's kC):
// the row's sum then stays in registers.
template <int kOut, bool kPairs, typename T, typename Index>
void gather_rows(const EdgeList<Index>& list, const EdgeCorners<T>& corners, const T* h, int cells, int cout_any,
                 T* out) {
  const int cout = kOut > 0 ? kOut : cout_any, per = corners.per_edge;
  const int64_t width = int64_t(cells) * cout;
  // By work, not rows: the 2,304-particle step's 79 -> 3,508 rows, 4 -> 32 (5.4M multiply-adds) ran on one
  // thread below 4,096 rows.
  const bool parallel = double(corners.size) * cout > kSerialWork;
#pragma omp parallel for schedule(dynamic, 64) if (parallel)
  for (int64_t r = 0; r < list.rows; ++r) {
    constexpr int kSum = kOut > 0 ? kOut : 1;
    alignas(64) T sum[kSum] = {};
    T* o = kOut > 0 ? sum : out + r * cout;
    const T* hr = h + r * width;
    for (int64_t e = list.splits[r]; e < list.splits[r + 1]; ++e) {
      const int64_t id = list.id(e) * per;
      const T* hj = h + int64_t(list.src[e]) * width;
      for (int k = 0; k < per; ++k) {
        const T w = corners.weight[id + k];
        if (w == T(0)) continue;
        const int64_t at = int64_t(corners.cell[id + k]) * cout;
#pragma omp simd
        for (int c = 0; c < cout; ++c) o[c] += w * (kPairs ? hj[at + c] + hr[at + c] : hj[at + c]);
      }
    }
    if constexpr (kOut > 0)
      for (int c = 0; c < kOut; ++c) out[r * kOut + c] += sum[c];
  }
}

template <bool kPairs, typename T, typename Index>
void gather_rows(const EdgeList<Index>& list, const EdgeCorners<T>& corners, const T* h, int cells, int cout,
                 T* out) {
  switch (cout) {
    case 2: return gather_rows<2, kPairs>(list, corners, h, cells, cout, out);
    case 3: return gather_rows<3, kPairs>(list, corners, h, cells, cout, out);
    case 4: return gather_rows<4, kPairs>(list, corners, h, cells, cout, out);
    case 8: return gather_rows<8, kPairs>(list, corners, h, cells, cout, out);
    case 16: return gather_rows<16, kPairs>(list, corners, h, cells, cout, out);
    case 32: return gather_rows<32, kPairs>(list, corners, h, cells, cout, out);
    default: return gather_rows<0, kPairs>(list, corners, h, cells, cout, out);
  }
}

// apply() for source features by transforming first: H[j, k] = filters[k]^T src[j] for every source j and
// cell k (one GEMM per chunk of sources), then the gather along the edges (pairs: rows are the sources).
template <typename T, typename Index>
void transform_then_gather(const EdgeList<Index>& list, const EdgeCorners<T>& corners, const EdgeFeatures<T>& f,
                           int cells, const T* filters, int cout, T* out) {
  const int C = f.channels;
  const int64_t width = int64_t(cells) * cout;
  // filters [cells, C, cout] -> [C, cells * cout], the right-hand side of the transform.
  std::vector<T> wide(int64_t(C) * width);
  for (int k = 0; k < cells; ++k)
    for (int c = 0; c < C; ++c)
      std::copy(filters + (int64_t(k) * C + c) * cout, filters + (int64_t(k) * C + c + 1) * cout,
                wide.data() + c * width + int64_t(k) * cout);
  ReusedArray<T> h(f.sources * width);
  // Chunks of 48 to 256 sources, about 4 per thread: 625 sources in chunks of 256 left one of two threads
  // with twice the other's rows.
  const int64_t parts = 4 * int64_t(omp_get_max_threads());
  const int64_t per_chunk = std::clamp<int64_t>((f.sources + parts - 1) / parts, 48, 256);
  const int64_t chunks = (f.sources + per_chunk - 1) / per_chunk;
  const bool parallel = chunks > 1 && double(f.sources) * C * width > kSerialWork;
#pragma omp parallel for schedule(dynamic, 1) if (parallel)
  for (int64_t chunk = 0; chunk < chunks; ++chunk) {
    const int64_t j0 = chunk * per_chunk, n = std::min(per_chunk, f.sources - j0);
    gemm<T>(n, width, C, f.src + j0 * C, C, wide.data(), &h[j0 * width], false);
  }
  if (f.mode == FeatureMode::Sum)
    gather_rows<true>(list, corners, h.data(), cells, cout, out);
  else
    gather_rows<false>(list, corners, h.data(), cells, cout, out);
}

}  // namespace detail

}  // namespace dmcf::cpu
