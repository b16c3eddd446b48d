// The transpose of CSR neighbour lists, free of torch types: for each source point, the rows that list it, in
// ascending row order (a stable counting sort by source). The conv engine's backward runs over these inverted
// lists; dmcf::transpose_neighbors returns them as the lists of the opposite search direction.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

namespace dmcf::cpu {

// rows CSR rows (splits [rows + 1]) over sources [0, num_sources) -> out_splits [num_sources + 1], out_rows
// [E] (the row of each transposed edge) and out_edge [E] (the edge it is: edge_id[e], or e when edge_id is
// null).
template <typename Src, typename Row>
void transpose_csr(int64_t rows, const int64_t* splits, const Src* src, const int64_t* edge_id, int64_t num_sources,
                   int64_t* out_splits, Row* out_rows, int64_t* out_edge) {
  const int64_t num_edges = splits[rows];
  std::fill_n(out_splits, num_sources + 1, int64_t(0));
  for (int64_t e = 0; e < num_edges; ++e) ++out_splits[src[e] + 1];
  for (int64_t j = 0; j < num_sources; ++j) out_splits[j + 1] += out_splits[j];
  std::vector<int64_t> cursor(out_splits, out_splits + num_sources);
  for (int64_t r = 0; r < rows; ++r)
    for (int64_t e = splits[r]; e < splits[r + 1]; ++e) {
      const int64_t pos = cursor[src[e]]++;
      out_rows[pos] = static_cast<Row>(r);
      out_edge[pos] = edge_id ? edge_id[e] : e;
    }
}

}  // namespace dmcf::cpu
