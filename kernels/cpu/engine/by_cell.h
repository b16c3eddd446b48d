// The direct strategy grouped by kernel cell: per block of rows the corners sorted by cell, each cell's
// filters in registers while its corners add into their rows.
#pragma once

#include <algorithm>
#include <cassert>
#include <cstdint>
#include <vector>

#include "cpu/engine/corners.h"
#include "cpu/engine/cost_model.h"
#include "cpu/engine/edges.h"
#include "cpu/engine/fill.h"
#include "cpu/engine/scratch.h"

namespace dmcf::cpu {

namespace detail {

// apply() straight from the corners, grouped by kernel cell: per block of rows, the corners are sorted by cell
// (a counting sort), and each cell's filters, kC x kGroup vectors of outputs, stay in registers while its corners
// add weight * sum_c x[c] filters[cell, c, :] into their rows' outputs (in L1 for the block). Where the filters
// of all cells outgrow L1 (8 -> 32: 64 KB), this reads them once a block instead of once a corner. Corners of
// weight zero add zeros, as in apply_direct_wide.
template <int kC, int kOut, int kPer, typename T, typename Index>
void apply_by_cell(const EdgeList<Index>& list, const EdgeCorners<T>& corners, const T* src, int cells,
                   const T* filters, T* out, bool add) {
  using V = Vectors<T, kOut>;
  using Vec = typename V::Vec;
  constexpr int kLanes = V::kLanes, kVecs = V::kCount;
  // Output vectors per pass over a block's cells: a cell's filters then take kC * kGroup registers, half of them.
  constexpr int kGroup = std::max(1, std::min(kVecs, kVectorRegisters / 2 / kC));
  static_assert(kVecs % kGroup == 0, "output groups");
  constexpr int64_t kBlock = 128;  // rows: their outputs (kBlock * kOut values) stay in L1
  const int64_t blocks = (list.rows + kBlock - 1) / kBlock;
  const bool parallel = blocks > 1 && direct_cost(corners.size, kC, kOut) > kSerialWork;
#pragma omp parallel if (parallel)
  {
    std::vector<int32_t> start(cells + 1), next(cells), row;
    std::vector<Index> source;
    std::vector<T> weight;
#pragma omp for schedule(dynamic, 1)
    for (int64_t blk = 0; blk < blocks; ++blk) {
      const int64_t r0 = blk * kBlock, r1 = std::min(list.rows, r0 + kBlock);
      const int64_t n = (list.splits[r1] - list.splits[r0]) * kPer;
      row.resize(n);
      source.resize(n);
      weight.resize(n);
      std::fill(start.begin(), start.end(), 0);
      for (int64_t e = list.splits[r0]; e < list.splits[r1]; ++e)
        for (int k = 0; k < kPer; ++k) ++start[corners.cell[list.id(e) * kPer + k] + 1];
      for (int c = 0; c < cells; ++c) start[c + 1] += start[c];
      std::copy(start.begin(), start.end() - 1, next.begin());
      for (int64_t r = r0; r < r1; ++r)
        for (int64_t e = list.splits[r]; e < list.splits[r + 1]; ++e) {
          const int64_t id = list.id(e) * kPer;
          for (int k = 0; k < kPer; ++k) {
            const int32_t at = next[corners.cell[id + k]]++;
            row[at] = static_cast<int32_t>(r - r0);
            source[at] = list.src[e];
            weight[at] = corners.weight[id + k];
          }
        }
      T* block_out = out + r0 * kOut;
      if (!add) std::fill(block_out, block_out + (r1 - r0) * kOut, T(0));
      for (int g = 0; g < kVecs; g += kGroup)
        for (int cell = 0; cell < cells; ++cell) {
          if (start[cell] == start[cell + 1]) continue;
          Vec f[kC][kGroup];
          const T* fc = filters + int64_t(cell) * kC * kOut + g * kLanes;
          for (int c = 0; c < kC; ++c)
            for (int v = 0; v < kGroup; ++v) f[c][v] = V::load(fc + c * kOut + v * kLanes);
          for (int32_t i = start[cell]; i < start[cell + 1]; ++i) {
            const T* x = src + int64_t(source[i]) * kC;
            // Two partial sums over the channels: one chain of kC multiply-adds had bound each corner.
            Vec t[kGroup], u[kGroup];
            for (int v = 0; v < kGroup; ++v) {
              t[v] = x[0] * f[0][v];
              u[v] = x[1] * f[1][v];
            }
            for (int c = 2; c < kC; c += 2)
              for (int v = 0; v < kGroup; ++v) {
                t[v] += x[c] * f[c][v];
                u[v] += x[c + 1] * f[c + 1][v];
              }
            T* o = block_out + int64_t(row[i]) * kOut + g * kLanes;
            const T w = weight[i];
            for (int v = 0; v < kGroup; ++v) V::store(o + v * kLanes, V::load(o + v * kLanes) + w * (t[v] + u[v]));
          }
        }
    }
  }
}

template <typename T, typename Index>
void apply_by_cell(const EdgeList<Index>& list, const EdgeCorners<T>& corners, const EdgeFeatures<T>& f, int cells,
                   const T* filters, int cout, T* out, bool add) {
  assert(has_by_cell(f.channels, cout, corners.per_edge));
  apply_by_cell<8, 32, 4>(list, corners, f.src, cells, filters, out, add);
}

}  // namespace detail

}  // namespace dmcf::cpu
