// The im2col fill: a row's edges added into the kernel cells of their corners, one corner at a time or in
// runs of edges that share cells, at compile-time widths held in vector registers.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <vector>

#include "cpu/engine/corners.h"
#include "cpu/engine/edges.h"

namespace dmcf::cpu {

namespace detail {

// d[0, n) += w * x, n = kC when kC > 0 (a compile-time width), else C.
template <int kC, typename T>
inline void add_scaled(int C, T w, const T* x, T* d) {
  const int n = kC > 0 ? kC : C;
#pragma omp simd
  for (int c = 0; c < n; ++c) d[c] += w * x[c];
}

// Calls add(cell, weight, x) for every live corner of the edges of row r, x the edge's feature (C values:
// the source's, the row's own, or with pairs their sum), read once per edge for all its corners. kC > 0
// fixes C at compile time (the widths DMCF uses, build_block): the feature then stays in registers and each
// corner is one vector multiply-add; against a runtime-length loop per corner, DMCF's fine-to-coarse
// convolutions (mostly fill) ran 1.4-1.5x faster. With range, false at the first edge whose source or
// cells are outside it (before reading through them).
template <int kC, typename T, typename Index, typename Add>
inline bool for_each_corner(const EdgeList<Index>& list, const EdgeCorners<T>& corners, const EdgeFeatures<T>& f,
                            int64_t r, Add&& add, const ValueRange* range = nullptr) {
  const int C = kC > 0 ? kC : f.channels, per = corners.per_edge;
  const T* own = f.row ? f.row + r * C : nullptr;
  const bool pairs = f.mode == FeatureMode::Sum;
  alignas(64) T fixed[kC > 0 ? kC : 1];
  T* copy = fixed;
  if constexpr (kC == 0) {
    thread_local std::vector<T> any;  // the pair sums of a runtime width
    if (pairs) {
      any.resize(C);
      copy = any.data();
    }
  }
  for (int64_t e = list.splits[r]; e < list.splits[r + 1]; ++e) {
    const int64_t id = list.id(e) * per;
    if (range && !range->has_edge(list.src[e], corners.cell + id, per)) return false;
    const T* x = f.mode == FeatureMode::Row ? own : f.src + int64_t(list.src[e]) * C;
    if (kC > 0 || pairs) {
#pragma omp simd
      for (int c = 0; c < C; ++c) copy[c] = pairs ? x[c] + own[c] : x[c];
      x = copy;
    }
    for (int k = 0; k < per; ++k) {
      const T w = corners.weight[id + k];
      if (w != T(0)) add(corners.cell[id + k], w, x);
    }
  }
  return true;
}

// The target's vector registers: their width in bytes and their number. GCC's vector extension lowers a
// vector wider than the registers through the stack (64-byte vectors on AVX2 ran the fill 9x slower).
#if defined(__AVX512F__)
constexpr int kVectorBytes = 64, kVectorRegisters = 32;
#elif defined(__AVX__)
constexpr int kVectorBytes = 32, kVectorRegisters = 16;
#else
constexpr int kVectorBytes = 16, kVectorRegisters = 16;
#endif

// kC values of T as vectors of GCC's (and Clang's) vector extension, at most a register each: the loops over
// them stay in registers where arrays of kC scalars, even with fixed sizes, were kept in memory.
template <typename T, int kC>
struct Vectors {
  static constexpr int kLanes =
      std::min<int>(kVectorBytes / sizeof(T), kC % 16 == 0 ? 16 : kC % 8 == 0 ? 8 : 4);
  static_assert(kC % kLanes == 0, "kC: a multiple of 4");
  static constexpr int kCount = kC / kLanes;
  typedef T Vec __attribute__((vector_size(kLanes * sizeof(T))));
  static Vec load(const T* p) {
    Vec v;
    std::memcpy(&v, p, sizeof(Vec));
    return v;
  }
  static void store(T* p, const Vec& v) { std::memcpy(p, &v, sizeof(Vec)); }
};

// The vectors of kC channels that add_corners_in_runs sums at once: kPer accumulators each plus the edge's
// and the row's feature must fit the registers (AVX-512 takes DMCF's 32 channels in one pass, AVX2 in two
// passes of 16 for 2D kernels, four of 8 for 3D).
template <typename T, int kC, int kPer>
constexpr int run_vectors() {
  int n = Vectors<T, kC>::kCount;
  while (n > 1 && ((kPer + 2) * n > kVectorRegisters - 2 || Vectors<T, kC>::kCount % n != 0)) --n;
  return n;
}

// The corners of row r's edges added into dest(cell) (kC values each), in runs: consecutive edges whose
// kPer corners hit the same cells (sources within one kernel cell of each other: at coarse scales a cell
// spans several neighbour spacings) are summed in vector registers, and each run updates its cells once.
// A read-modify-write of the block per corner had bound the fill of fine-to-coarse convolutions: on the
// bench lattice's 15k points (2 threads), 15k -> 289, 32 -> 4 (3.5 edges per run): 1.42-1.46 -> 0.68-0.71 ms;
// 15k -> 1089, 32 -> 8 (1.8 per run): 1.65-1.73 -> 1.04-1.11 ms; 15k -> 3969, 32 -> 16 (1.03 per run):
// 2.60-2.88 -> 2.29-2.61 ms; scale 0 and coarse-to-fine unchanged within the noise. Zero weights add zeros.
// Channels [c0, c0 + kVecs vectors) in one pass; kChecked: false at the first edge outside bounds, as
// for_each_corner with a range.
template <int kC, int kPer, int kVecs, bool kChecked, typename T, typename Index, typename Dest>
bool add_runs_of_channels(const EdgeList<Index>& list, const EdgeCorners<T>& corners, const EdgeFeatures<T>& f,
                          int64_t r, int c0, Dest& dest, const ValueRange bounds) {
  using V = Vectors<T, kC>;
  using Vec = typename V::Vec;
  constexpr int kLanes = V::kLanes;
  const auto load = V::load;
  Vec own[kVecs] = {};
  if (f.row)
    for (int v = 0; v < kVecs; ++v) own[v] = load(f.row + r * kC + c0 + v * kLanes);
  const int64_t end = list.splits[r + 1];
  int64_t e = list.splits[r];
  while (e < end) {
    int32_t run[kPer];
    std::copy_n(corners.cell + list.id(e) * kPer, kPer, run);
    if (kChecked && !bounds.has_cells<kPer>(run)) return false;  // the run's later edges have the same cells
    Vec acc[kPer][kVecs] = {};
    bool same;
    do {
      if (kChecked && !bounds.has_source(list.src[e])) return false;
      const T* w = corners.weight + list.id(e) * kPer;
      Vec x[kVecs];
      for (int v = 0; v < kVecs; ++v) {
        x[v] = f.mode == FeatureMode::Row ? own[v] : load(f.src + int64_t(list.src[e]) * kC + c0 + v * kLanes);
        if (f.mode == FeatureMode::Sum) x[v] += own[v];
      }
      for (int k = 0; k < kPer; ++k)
        for (int v = 0; v < kVecs; ++v) acc[k][v] += w[k] * x[v];
      same = ++e < end;
      for (int k = 0; k < kPer && same; ++k) same = corners.cell[list.id(e) * kPer + k] == run[k];
    } while (same);
    for (int k = 0; k < kPer; ++k) {
      T* d = dest(run[k]) + c0;
      for (int v = 0; v < kVecs; ++v) V::store(d + v * kLanes, load(d + v * kLanes) + acc[k][v]);
    }
  }
  return true;
}

template <int kC, int kPer, typename T, typename Index, typename Dest>
bool add_corners_in_runs(const EdgeList<Index>& list, const EdgeCorners<T>& corners, const EdgeFeatures<T>& f,
                         int64_t r, Dest&& dest, const ValueRange* range) {
  constexpr int kVecs = run_vectors<T, kC, kPer>(), kStep = kVecs * Vectors<T, kC>::kLanes;
  if (range && !add_runs_of_channels<kC, kPer, kVecs, true>(list, corners, f, r, 0, dest, *range)) return false;
  for (int c0 = range ? kStep : 0; c0 < kC; c0 += kStep)  // the first pass checked the values for all
    add_runs_of_channels<kC, kPer, kVecs, false>(list, corners, f, r, c0, dest, {});
  return true;
}

// Whether the list's runs are long: at least 6 edges per kernel cell a row. In one pass over the channels
// the run sums cost no more than a corner at a time, but where the registers need several passes (AVX2: 32
// channels in 2, 24 in 3) they pay only for long runs. AVX2 (AMD EPYC Zen 3), runs against a corner at a
// time, min of 20 calls: 15k -> 289 (12.6 edges a cell), 32 -> 4: 0.71x, 16 -> 4: 0.49x; 15k -> 3969 (3.1
// edges a cell), 32 -> 16: 1.12x; 15k -> 15k (0.2), 32 -> 32: 1.03x, 24 -> 16: 1.18x.
template <typename Index>
bool long_runs(const EdgeList<Index>& list, int cells) {
  return list.splits[list.rows] - list.splits[0] >= 6 * list.rows * int64_t(cells);
}

template <typename T, int kC, int kPer>
constexpr bool runs_in_one_pass() {
  return run_vectors<T, kC, kPer>() == Vectors<T, kC>::kCount;
}

// The corners of row r's edges added into dest(cell) (the im2col fill): in runs for the corners of linear
// interpolation (2D kernels: 4 per edge, 3D: 8) and widths a multiple of 4, in one pass or with long runs
// (long_runs: the list's, computed once per block), one corner at a time otherwise. range as
// for_each_corner's.
template <int kC, typename T, typename Index, typename Dest>
bool add_row_corners(const EdgeList<Index>& list, const EdgeCorners<T>& corners, const EdgeFeatures<T>& f, int64_t r,
                     bool long_runs, Dest&& dest, const ValueRange* range = nullptr) {
  if constexpr (kC > 0 && kC % 4 == 0) {
    if (corners.per_edge == 4 && (long_runs || runs_in_one_pass<T, kC, 4>()))
      return add_corners_in_runs<kC, 4>(list, corners, f, r, dest, range);
    if (corners.per_edge == 8 && (long_runs || runs_in_one_pass<T, kC, 8>()))
      return add_corners_in_runs<kC, 8>(list, corners, f, r, dest, range);
  }
  const int C = f.channels;
  return for_each_corner<kC>(
      list, corners, f, r, [&](int32_t cell, T w, const T* x) { add_scaled<kC>(C, w, x, dest(cell)); }, range);
}

}  // namespace detail

}  // namespace dmcf::cpu
