// The edges the engine walks: CSR lists and their inversion, the feature each edge reads, and the checks
// that sources and kernel cells are in range.
#pragma once

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "cpu/csr_transpose.h"
#include "cpu/engine/corners.h"
#include "cpu/engine/scratch.h"

namespace dmcf::cpu {

// CSR rows over edges. edge_id maps an edge of this list to its entry in EdgeCorners (null: the same
// position), which lets inverted lists reuse the corners of the original ones.
template <typename Index>
struct EdgeList {
  int64_t rows;
  const int64_t* splits;
  const Index* src;
  const int64_t* edge_id;

  int64_t id(int64_t e) const { return edge_id ? edge_id[e] : e; }
};

// Transposed neighbour lists: for each source point, the rows that read it, in ascending row order.
struct InvertedLists {
  std::vector<int64_t> splits, src, edge_id;
  EdgeList<int64_t> view() const {
    return {static_cast<int64_t>(splits.size()) - 1, splits.data(), src.data(), edge_id.data()};
  }
};

template <typename Index>
InvertedLists invert(const EdgeList<Index>& list, int64_t num_sources) {
  InvertedLists inv;
  const int64_t num_edges = list.splits[list.rows];
  inv.splits.resize(num_sources + 1);
  inv.src.resize(num_edges);
  inv.edge_id.resize(num_edges);
  transpose_csr(list.rows, list.splits, list.src, list.edge_id, num_sources, inv.splits.data(), inv.src.data(),
                inv.edge_id.data());
  return inv;
}

// Which vector edge (r, j) contributes: the source's feature, the row's own, or their sum (ASCC).
enum class FeatureMode { Source, Row, Sum };

template <typename T>
struct EdgeFeatures {
  FeatureMode mode;
  const T* src;  // [sources, channels]
  const T* row;  // [rows, channels]
  int channels;
  int64_t sources;  // rows of src
};

// apply()'s report that an edge's source or a corner's cell is out of range (asked for by check_values): the
// caller then names the bad argument. Thrown after the parallel regions, with the output unspecified.
struct ValuesOutOfRange : std::runtime_error {
  ValuesOutOfRange() : std::runtime_error("dmcf: a neighbour index or corner cell out of range") {}
};

namespace detail {

// Whether the edges of rows [r0, r1) read sources in [0, sources) and kernel cells in [0, cells) (as unsigned
// values, so that negative ones fail too).
template <typename T, typename Index>
bool rows_in_range(const EdgeList<Index>& list, const EdgeCorners<T>& corners, int64_t r0, int64_t r1, int cells,
                   int64_t sources) {
  const int64_t e0 = list.splits[r0], e1 = list.splits[r1];
  if (e1 <= e0) return true;
  uint64_t src = 0;
  for (int64_t e = e0; e < e1; ++e) src = std::max(src, static_cast<uint64_t>(static_cast<int64_t>(list.src[e])));
  uint32_t cell = 0;
  const int per = corners.per_edge;
  if (!list.edge_id) {
    for (int64_t i = e0 * per; i < e1 * per; ++i) cell = std::max(cell, static_cast<uint32_t>(corners.cell[i]));
  } else {
    for (int64_t e = e0; e < e1; ++e)
      for (int k = 0; k < per; ++k)
        cell = std::max(cell, static_cast<uint32_t>(corners.cell[list.edge_id[e] * per + k]));
  }
  return src < uint64_t(sources) && cell < uint32_t(cells);
}

// rows_in_range of all rows, in parallel; throws ValuesOutOfRange.
template <typename T, typename Index>
void require_in_range(const EdgeList<Index>& list, const EdgeCorners<T>& corners, int cells, int64_t sources) {
  constexpr int64_t kRows = 1024;
  const int64_t chunks = (list.rows + kRows - 1) / kRows;
  bool ok = true;
#pragma omp parallel for schedule(dynamic, 1) reduction(&& : ok) if (list.splits[list.rows] > kSerialEdges)
  for (int64_t c = 0; c < chunks; ++c)
    ok = rows_in_range(list, corners, c * kRows, std::min(list.rows, (c + 1) * kRows), cells, sources) && ok;
  if (!ok) throw ValuesOutOfRange();
}

// The sources and kernel cells the im2col fill may read, checked as it reads each edge (apply's
// check_values). A separate pass over each block's edges just before its fill had cost DMCF's 15k step
// 68.2-69.8 ms against 66.0-67.1 unchecked; checked in the fill, 67.2-68.3 (5 alternating rounds; a pass per
// row instead, in another 5: 67.1-67.8 against 67.7-68.1). As unsigned values, so that negative ones fail too.
struct ValueRange {
  uint64_t sources;
  uint32_t cells;
  template <typename Index>
  bool has_source(Index j) const { return static_cast<uint64_t>(static_cast<int64_t>(j)) < sources; }
  bool has_cell(int32_t c) const { return static_cast<uint32_t>(c) < cells; }
  template <int n>
  bool has_cells(const int32_t* c) const {
    bool in = true;
    for (int k = 0; k < n; ++k) in &= has_cell(c[k]);
    return in;
  }
  // An edge: its source and the cells of its per corners, starting at c.
  template <typename Index>
  bool has_edge(Index src, const int32_t* c, int per) const {
    if (!has_source(src)) return false;
    for (int k = 0; k < per; ++k)
      if (!has_cell(c[k])) return false;
    return true;
  }
};

}  // namespace detail

}  // namespace dmcf::cpu
