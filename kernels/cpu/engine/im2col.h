// The im2col strategy: blocks of rows filled as dense or sparse matrices, and the dense products with the
// filters (in T or in bfloat16); the filter gradient builds the same blocks.
#pragma once

#include <omp.h>

#include <Eigen/Core>
#include <algorithm>
#include <cstdint>
#include <type_traits>
#include <vector>

#include "cpu/engine/corners.h"
#include "cpu/engine/edges.h"
#include "cpu/engine/fill.h"
#include "cpu/engine/scratch.h"
#include "cpu/tiled_gemm.h"

namespace dmcf::cpu {

namespace detail {

template <typename T>
using RowMajor = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Whether the dense im2col multiplies in bfloat16 when asked to: the build has the products, T is float and
// the tiles take cout columns.
template <typename T>
constexpr bool bf16_products([[maybe_unused]] bool asked, [[maybe_unused]] int cout) {
#if defined(DMCF_BF16_GEMM)
  return std::is_same_v<T, float> && asked && cout % Simd::kLanes == 0;
#else
  return false;
#endif
}

// The filters [k, cout] packed for bfloat16 dense products (pack_bf16_columns) where bf16_products; otherwise
// none, and apply() multiplies in T.
template <typename T>
std::vector<uint32_t> bf16_filters([[maybe_unused]] bool bf16, [[maybe_unused]] const T* filters,
                                   [[maybe_unused]] int64_t k, [[maybe_unused]] int cout) {
  std::vector<uint32_t> packed;
#if defined(DMCF_BF16_GEMM)
  if constexpr (std::is_same_v<T, float>) {
    if (bf16_products<T>(bf16, cout)) {
      packed.resize(bf16_words(k) * cout);
      pack_bf16_columns(k, cout, filters, packed.data());
    }
  }
#endif
  return packed;
}

// A filled row rounded for bfloat16 products while it is in L1 (a second pass over the block from L2 cost
// ~20% of the products' time). float only: bfloat16 products never run on other types.
template <typename T>
void round_row([[maybe_unused]] const T* row, [[maybe_unused]] int64_t k, [[maybe_unused]] uint32_t* out) {
#if defined(DMCF_BF16_GEMM)
  if constexpr (std::is_same_v<T, float>) to_bf16_pairs(row, k, out);
#endif
}

// The filters [k, cout] widened with zero columns to the register tiles' narrowest width when cout is narrower
// and a multiple of 4 (DMCF's coarse scales: 8 and 4 outputs, which Eigen multiplied, repacking the filters for
// every block); otherwise none. The tiles then multiply zeros too, and still ran faster (bench lattice, 2
// threads: 15k -> 1,089 points, 32 -> 8: 0.96-0.99 -> 0.85-0.88 ms; 15k -> 289, 32 -> 4: 0.58-0.68 -> 0.54-0.55).
template <typename T>
std::vector<T> widened_filters(const T* filters, int64_t k, int cout) {
  constexpr int width = tiled_gemm_width<T>();
  std::vector<T> wide;
  if (width == 0 || cout >= width || cout % 4 != 0) return wide;
  wide.assign(k * width, T(0));
  for (int64_t p = 0; p < k; ++p) std::copy(filters + p * cout, filters + (p + 1) * cout, wide.data() + p * width);
  return wide;
}

// out (+)= the dense block [count, k] times the filters [k, cout]; with packed (the filters from
// pack_bf16_columns) in bfloat16 products of the block's rounded rows; with wide (widened_filters) into
// scratch rows of the tiles' width, then their first cout columns.
template <typename T>
void dense_product(const Block<T>& b, int64_t k, int C, const T* filters, [[maybe_unused]] const uint32_t* packed,
                   const std::vector<T>& wide, int cout, T* out, bool add) {
#if defined(DMCF_BF16_GEMM)
  if constexpr (std::is_same_v<T, float>) {
    if (packed) return gemm_bf16(b.count, cout, k, b.words.data(), bf16_words(k), packed, out, add, b.support(C));
  }
#endif
  if (wide.empty()) return gemm<T>(b.count, cout, k, b.a.data(), k, filters, out, add, false, b.support(C));
  constexpr int width = tiled_gemm_width<T>();
  thread_local std::vector<T> rows;
  rows.resize(b.count * width);
  gemm<T>(b.count, width, k, b.a.data(), k, wide.data(), rows.data(), false, false, b.support(C));
  for (int64_t r = 0; r < b.count; ++r)
    for (int c = 0; c < cout; ++c) {
      const T v = rows[r * width + c];
      out[r * cout + c] = add ? out[r * cout + c] + v : v;
    }
}

// The block's im2col; with range (apply's check_values) false at the first edge outside it, the block then
// unspecified.
template <int kC, typename T, typename Index>
bool fill_block(const EdgeList<Index>& list, const EdgeCorners<T>& corners, const EdgeFeatures<T>& f, int cells,
                bool dense, int64_t first, int64_t count, Block<T>& b, const ValueRange* range) {
  const int C = f.channels, per = corners.per_edge;
  const bool runs = long_runs(list, cells);
  b.first = first;
  b.count = count;
  b.dense = dense;
  if (dense) {
    const int64_t width = int64_t(cells) * C, words = bf16_words(width);
    b.a.assign(count * width, T(0));
    if (b.bf16) b.words.resize(count * words);
    const bool marked = cells <= 64;  // the GEMM then skips the cells a tile's rows do not touch
    b.cells_of.assign(marked ? count : 0, 0);
    for (int64_t rl = 0; rl < count; ++rl) {
      const int64_t r = first + rl;
      T* row = b.a.data() + rl * width;
      uint64_t touched = 0;
      const bool read = add_row_corners<kC>(
          list, corners, f, r, runs,
          [&](int32_t cell) {
            touched |= uint64_t(1) << (cell & 63);
            return row + int64_t(cell) * C;
          },
          range);
      if (!read) return false;
      if (marked) b.cells_of[rl] = touched;
      if (b.bf16) round_row(row, width, b.words.data() + rl * words);
    }
    return true;
  }
  // Pass 1: which (row, cell) pairs are touched, counted per cell; corners of weight zero count too, as
  // add_corners_in_runs adds their zeros.
  b.slot_of.assign(count * cells, -1);
  b.touched.clear();
  b.cell_start.assign(cells + 1, 0);
  for (int64_t rl = 0; rl < count; ++rl) {
    const int64_t r = first + rl;
    for (int64_t e = list.splits[r]; e < list.splits[r + 1]; ++e) {
      const int64_t id = list.id(e) * per;
      if (range && !range->has_edge(list.src[e], corners.cell + id, per)) return false;
      for (int k = 0; k < per; ++k) {
        const int32_t key = static_cast<int32_t>(rl * cells + corners.cell[id + k]);
        if (b.slot_of[key] == -1) {
          b.slot_of[key] = 0;
          b.touched.push_back(key);
          ++b.cell_start[corners.cell[id + k] + 1];
        }
      }
    }
  }
  for (int k = 0; k < cells; ++k) b.cell_start[k + 1] += b.cell_start[k];
  // Slots in cell-major order, rows ascending within a cell (touched is in row order).
  b.cell_fill.assign(b.cell_start.begin(), b.cell_start.end() - 1);
  b.slot_row.resize(b.touched.size());
  for (const int32_t key : b.touched) {
    const int32_t slot = b.cell_fill[key % cells]++;
    b.slot_of[key] = slot;
    b.slot_row[slot] = key / cells;
  }
  // Pass 2: accumulate the features into their slots.
  b.a.assign(b.touched.size() * C, T(0));
  for (int64_t rl = 0; rl < count; ++rl) {
    const int32_t* slot = b.slot_of.data() + rl * cells;
    add_row_corners<kC>(list, corners, f, first + rl, runs,
                        [&](int32_t cell) { return b.a.data() + int64_t(slot[cell]) * C; });
  }
  return true;
}

template <typename T, typename Index>
bool build_block(const EdgeList<Index>& list, const EdgeCorners<T>& corners, const EdgeFeatures<T>& f, int cells,
                 bool dense, int64_t first, int64_t count, Block<T>& b, bool rounded = false,
                 const ValueRange* range = nullptr) {
  b.bf16 = rounded;
  switch (f.channels) {
    case 4: return fill_block<4>(list, corners, f, cells, dense, first, count, b, range);
    case 7: return fill_block<7>(list, corners, f, cells, dense, first, count, b, range);
    case 11: return fill_block<11>(list, corners, f, cells, dense, first, count, b, range);
    case 8: return fill_block<8>(list, corners, f, cells, dense, first, count, b, range);
    case 16: return fill_block<16>(list, corners, f, cells, dense, first, count, b, range);
    case 24: return fill_block<24>(list, corners, f, cells, dense, first, count, b, range);
    case 32: return fill_block<32>(list, corners, f, cells, dense, first, count, b, range);
    default: return fill_block<0>(list, corners, f, cells, dense, first, count, b, range);
  }
}

// Rows per block: the dense im2col block stays near 256 KB (L2); sparse blocks are larger so that the
// per-cell GEMMs have enough rows. Few rows are cut into about 8 blocks per thread so that the dynamic
// schedule balances them: fine-to-coarse convolutions have a few hundred rows of hundreds of edges (DMCF's
// 2,463 -> 79 points, 16 -> 4: two blocks of 64 and 15 rows left one of two threads idle 80% of the time).
template <typename T>
int64_t block_rows(bool dense, int cells, int channels, int64_t rows) {
  const int64_t row_bytes = int64_t(cells) * std::max(channels, 1) * int64_t(sizeof(T));
  const int64_t cap = dense ? std::clamp<int64_t>((256 << 10) / row_bytes, 8, 256) : 256;
  const int64_t parts = 8 * int64_t(omp_get_max_threads());
  return std::clamp<int64_t>((rows + parts - 1) / parts, dense ? 1 : 32, cap);
}

}  // namespace detail

}  // namespace dmcf::cpu
