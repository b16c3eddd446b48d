// The wide direct strategy for narrow inputs and wide outputs: each row's sums in vector registers, the
// filters in their own layout, without an im2col.
#pragma once

#include <algorithm>
#include <cassert>
#include <cstdint>
#include <type_traits>

#include "cpu/engine/corners.h"
#include "cpu/engine/cost_model.h"
#include "cpu/engine/edges.h"
#include "cpu/engine/fill.h"
#include "cpu/engine/scratch.h"

namespace dmcf::cpu {

namespace detail {

// apply() straight from the corners for narrow inputs and wide outputs (a coarse scale read by a fine one:
// DMCF's 4 -> 32 onto 15k points): every corner adds weight * sum_c x[c] filters[cell, c, :] into the row's
// sum, with the filters in their own layout [cells, C, cout] (kC * kOut values a cell) held in L1. No im2col
// is written or multiplied. Each corner sums its channels before its weight scales them (scaling each channel
// first had cost a multiply per channel: 15k rows from 289 points, 4 -> 32, 0.82 against 0.74 ms), and the
// edges' corners go to kSets sums in turn, so that consecutive corners do not wait for each other.
template <int kC, int kOut, int kPer, typename T, typename Index>
void apply_direct_wide(const EdgeList<Index>& list, const EdgeCorners<T>& corners, const T* src, const T* filters,
                       T* out, bool add) {
  using V = Vectors<T, kOut>;
  using Vec = typename V::Vec;
  constexpr int kVecs = V::kCount, kLanes = V::kLanes;
  constexpr int kSets = std::max(1, std::min(kPer, kVectorRegisters / 2 / kVecs));  // half the registers
  const bool parallel = direct_cost(corners.size, kC, kOut) > kSerialWork;
#pragma omp parallel for schedule(dynamic, 64) if (parallel)
  for (int64_t r = 0; r < list.rows; ++r) {
    Vec acc[kSets][kVecs] = {};
    for (int64_t e = list.splits[r]; e < list.splits[r + 1]; ++e) {
      const int64_t id = list.id(e) * kPer;
      const T* x = src + int64_t(list.src[e]) * kC;
      for (int k = 0; k < kPer; ++k) {
        const T* wc = filters + int64_t(corners.cell[id + k]) * (kC * kOut);
        Vec t[kVecs];
        for (int v = 0; v < kVecs; ++v) t[v] = x[0] * V::load(wc + v * kLanes);
        for (int c = 1; c < kC; ++c)
          for (int v = 0; v < kVecs; ++v) t[v] += x[c] * V::load(wc + c * kOut + v * kLanes);
        const T w = corners.weight[id + k];
        for (int v = 0; v < kVecs; ++v) acc[k % kSets][v] += w * t[v];
      }
    }
    for (int k = 1; k < kSets; ++k)
      for (int v = 0; v < kVecs; ++v) acc[0][v] += acc[k][v];
    T* o = out + r * kOut;
    for (int v = 0; v < kVecs; ++v) V::store(o + v * kLanes, add ? V::load(o + v * kLanes) + acc[0][v] : acc[0][v]);
  }
}

// apply_direct_wide at runtime widths (has_wide_direct's) with source features.
template <typename T, typename Index>
void apply_direct_wide(const EdgeList<Index>& list, const EdgeCorners<T>& corners, const EdgeFeatures<T>& f,
                       const T* filters, int cout, T* out, bool add) {
  assert(has_wide_direct(f.channels, cout, corners.per_edge));
  const auto with = [&](auto c, auto o) {
    constexpr int kC = decltype(c)::value, kOut = decltype(o)::value;
    if (corners.per_edge == 4) return apply_direct_wide<kC, kOut, 4>(list, corners, f.src, filters, out, add);
    apply_direct_wide<kC, kOut, 8>(list, corners, f.src, filters, out, add);
  };
  const auto outputs = [&](auto c) {
    using std::integral_constant;
    if (cout == 32) return with(c, integral_constant<int, 32>());
    if (cout == 24) return with(c, integral_constant<int, 24>());
    with(c, integral_constant<int, 16>());
  };
  if (f.channels == 4) return outputs(std::integral_constant<int, 4>());
  outputs(std::integral_constant<int, 8>());
}

}  // namespace detail

}  // namespace dmcf::cpu
