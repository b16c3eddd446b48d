// The transpose of CSR neighbour lists, free of torch types: for each source point, the rows that list it, in
// ascending row order (a stable counting sort by source). The conv engine's backward runs over these inverted
// lists; dmcf::transpose_neighbors returns them as the lists of the opposite search direction.
#pragma once

#include <omp.h>

#include <algorithm>
#include <cstdint>
#include <utility>
#include <vector>

namespace dmcf::cpu {

// rows CSR rows (splits [rows + 1]) over sources [0, num_sources) -> out_splits [num_sources + 1], out_rows
// [E] (the row of each transposed edge) and out_edge [E] (the edge it is: edge_id[e], or e when edge_id is
// null). Threads count and place the edges of consecutive row ranges; each thread's entries of a source
// follow those of the threads before it, so the order is the serial one (DMCF's 15k lists: ~0.4 ms serial).
template <typename Src, typename Row>
void transpose_csr(int64_t rows, const int64_t* splits, const Src* src, const int64_t* edge_id, int64_t num_sources,
                   int64_t* out_splits, Row* out_rows, int64_t* out_edge) {
  const int64_t num_edges = splits[rows];
  const int threads = static_cast<int>(std::clamp<int64_t>(num_edges / 32768, 1, omp_get_max_threads()));
  std::vector<int64_t> first_row;              // thread t's rows: [first_row[t], first_row[t + 1])
  std::vector<std::vector<int64_t>> cursor;    // per thread: its count, then its first position, per source
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num(), team = omp_get_num_threads();
#pragma omp single
    {
      first_row.assign(team + 1, rows);
      for (int u = 1; u < team; ++u)  // the row holding edge E * u / team
        first_row[u] = std::upper_bound(splits, splits + rows + 1, num_edges * u / team) - splits - 1;
      first_row[0] = 0;
      cursor.resize(team);
    }
    std::vector<int64_t> count(num_sources, 0);
    for (int64_t e = splits[first_row[t]]; e < splits[first_row[t + 1]]; ++e) ++count[src[e]];
    cursor[t] = std::move(count);
#pragma omp barrier
#pragma omp single
    {
      int64_t at = 0;
      for (int64_t j = 0; j < num_sources; ++j) {
        out_splits[j] = at;
        for (int u = 0; u < team; ++u) at += std::exchange(cursor[u][j], at);
      }
      out_splits[num_sources] = at;
    }
    int64_t* next = cursor[t].data();
    for (int64_t r = first_row[t]; r < first_row[t + 1]; ++r)
      for (int64_t e = splits[r]; e < splits[r + 1]; ++e) {
        const int64_t pos = next[src[e]]++;
        out_rows[pos] = static_cast<Row>(r);
        out_edge[pos] = edge_id ? edge_id[e] : e;
      }
  }
}

}  // namespace dmcf::cpu
