// The CPU engine behind cconv, ascc and their gradients. Free of torch types: raw pointers, sizes, OpenMP
// and Eigen's GEMM.
//
// Every pass is "rows x edges x corners": row r owns the CSR edges [splits[r], splits[r+1]); edge e reads a
// feature vector (of its source point, of its row, or their sum) and scatters it into the kernel cells of
// its interpolation corners with weights that already hold every scale (corner weight, neighbour importance,
// input importance, normalisation). The forward, the feature gradient (the same pass over inverted lists
// with transposed filters) and the filter gradient (the im2col matrix times the output gradient) differ only
// in which lists, features and filter layout they get.
//
// Per block of rows the engine builds the im2col matrix in one of two forms:
//  - dense: [rows, cells * C] and one GEMM with the filters viewed as [cells * C, Cout]; right when most
//    cells of a row are touched (cross-scale and 3D convolutions);
//  - sparse: only the touched (row, cell) pairs, grouped by cell, and one small GEMM per cell; right for
//    DMCF's scale-0 layers, where ~5 neighbours touch ~20 of 64 cells.
// apply() may instead transform the sources first or multiply straight from the corners (apply_direct,
// apply_direct_wide, apply_by_cell), by the cost estimates next to each.
#pragma once

#include <omp.h>

#include <Eigen/Core>
#include <algorithm>
#include <atomic>
#include <cassert>
#include <cstdint>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <type_traits>
#include <utility>
#include <vector>

#include "cpu/csr_transpose.h"
#include "cpu/tiled_gemm.h"
#include "impl/filter_coordinates.h"

namespace dmcf::cpu {

using impl::Extents;
using impl::FilterGeometry;

// An array whose memory goes back to a per-thread free list instead of the allocator: repeated operator
// calls then reuse pages that are already mapped (a fresh page costs a fault on first touch, which was
// ~10% of a forward). Contents are unspecified on acquisition.
template <typename T>
class ReusedArray {
 public:
  ReusedArray() = default;
  explicit ReusedArray(size_t n) {
    auto& pool = free_list();
    if (!pool.empty()) {
      data_ = std::move(pool.back());
      pool.pop_back();
    }
    if (data_.size() < n) data_.resize(n);
  }
  ReusedArray(ReusedArray&& o) noexcept : data_(std::exchange(o.data_, {})) {}
  ReusedArray& operator=(ReusedArray&& o) noexcept {
    if (this != &o) {
      release();
      data_ = std::exchange(o.data_, {});
    }
    return *this;
  }
  ~ReusedArray() { release(); }
  T& operator[](int64_t i) { return data_[i]; }
  const T& operator[](int64_t i) const { return data_[i]; }
  T* data() { return data_.data(); }
  const T* data() const { return data_.data(); }

 private:
  void release() {
    if (data_.capacity()) free_list().push_back(std::exchange(data_, {}));
  }
  static std::vector<std::vector<T>>& free_list() {
    thread_local std::vector<std::vector<T>> pool;
    return pool;
  }
  std::vector<T> data_;
};

// Interpolation corners of every edge, scales folded into the weights: computed (compute_corners, which owns
// them) or given by the caller (dmcf::conv_corners' tensors).
template <typename T>
struct EdgeCorners {
  int per_edge = 0;
  int64_t size = 0;                // E * per_edge
  const int32_t* cell = nullptr;  // [size]
  const T* weight = nullptr;      // [size]
  ReusedArray<int32_t> own_cell;
  ReusedArray<T> own_weight;
};

namespace detail {

// Edges are mapped in chunks: gathered into structure-of-arrays buffers so that the mapping, the costly part
// (square roots, divisions, atan), runs as one vectorised loop.
constexpr int kCornerChunk = 256;

// Below this much work a parallel region costs more than it saves (and, on a loaded machine, waits for
// descheduled threads): such calls run on the calling thread. kSerialWork is in the multiply-adds of the
// cost models below (im2col_cost, direct_cost), kSerialEdges in edges mapped to corners. A call of the bench
// lattice's coarsest convolutions (2,304 points; 169 -> 79, 4 -> 4, 2,000 edges) took 0.114 ms on two threads
// with runtime widths, and takes 0.025 ms on one with apply_direct's fixed widths.
constexpr int64_t kSerialRows = 4096;
constexpr double kSerialWork = 1 << 18;
constexpr int64_t kSerialEdges = 4096;

template <impl::Mapping M, typename T>
void map_chunk(int n, T* x, T* y, T* z, const T* ex, const T* ey, const T* ez) {
  if constexpr (M == impl::Mapping::BallToCubeVolumePreserving) {
    bool planar = true;  // 2D data (DMCF's 2D models): z = 0 throughout
#pragma omp simd reduction(&& : planar)
    for (int i = 0; i < n; ++i) planar = planar && z[i] == T(0);
    if (planar) {
#pragma omp simd
      for (int i = 0; i < n; ++i) impl::map_to_unit_cube<M, true>(x[i], y[i], z[i], ex[i], ey[i], ez[i]);
      return;
    }
  }
#pragma omp simd
  for (int i = 0; i < n; ++i) impl::map_to_unit_cube<M>(x[i], y[i], z[i], ex[i], ey[i], ez[i]);
}

template <typename T>
void map_chunk(impl::Mapping m, int n, T* x, T* y, T* z, const T* ex, const T* ey, const T* ez) {
  switch (m) {
    case impl::Mapping::Identity: map_chunk<impl::Mapping::Identity>(n, x, y, z, ex, ey, ez); break;
    case impl::Mapping::BallToCubeRadial: map_chunk<impl::Mapping::BallToCubeRadial>(n, x, y, z, ex, ey, ez); break;
    case impl::Mapping::BallToCubeVolumePreserving:
      map_chunk<impl::Mapping::BallToCubeVolumePreserving>(n, x, y, z, ex, ey, ez);
      break;
  }
}

// The corners along each axis, one axis at a time so that the loop over the chunk vectorises (the
// interpolation switch inside impl::axis_corners is invariant in it).
template <typename T>
struct AxisChunk {
  alignas(64) int i0[kCornerChunk], i1[kCornerChunk];
  alignas(64) T w0[kCornerChunk], w1[kCornerChunk];
};

template <impl::Interpolation I, typename T>
void axis_chunk(const impl::FilterGeometry<T>& g, int axis, int n, const T* u, AxisChunk<T>& out) {
  const int size = g.size[axis];
  const bool align = g.align_corners;
  const T offset = g.offset[axis];
  if (size == 1) {  // impl::axis_corners: one corner, cell 0
    std::fill_n(out.i0, n, 0);
    std::fill_n(out.i1, n, 0);
    std::fill_n(out.w1, n, T(0));
#pragma omp simd
    for (int i = 0; i < n; ++i) out.w0[i] = impl::size_one_axis_weight<I>(align, offset, u[i]);
    return;
  }
#pragma omp simd
  for (int i = 0; i < n; ++i) {
    const impl::AxisCorners<T> a = impl::axis_corners_of<I>(size, align, offset, u[i]);
    out.i0[i] = a.index[0];
    out.i1[i] = I == impl::Interpolation::NearestNeighbor ? a.index[0] : a.index[1];
    out.w0[i] = a.weight[0];
    out.w1[i] = I == impl::Interpolation::NearestNeighbor ? T(0) : a.weight[1];
  }
}

template <typename T>
void axis_chunk(const impl::FilterGeometry<T>& g, int axis, int n, const T* u, AxisChunk<T>& out) {
  using impl::Interpolation;
  switch (g.interpolation) {
    case Interpolation::NearestNeighbor: return axis_chunk<Interpolation::NearestNeighbor>(g, axis, n, u, out);
    case Interpolation::Linear: return axis_chunk<Interpolation::Linear>(g, axis, n, u, out);
    case Interpolation::LinearBorder: return axis_chunk<Interpolation::LinearBorder>(g, axis, n, u, out);
  }
}

// Writes the corners of n edges (CX x CY x CZ per edge, x fastest: impl::unit_cube_corners' order), each
// weight times the edge's scale.
template <int CX, int CY, int CZ, typename T>
void combine_corners(const AxisChunk<T> (&a)[3], int W, int HW, int n, const T* scale, int32_t* cell, T* weight) {
  constexpr int kPer = CX * CY * CZ;
#pragma omp simd
  for (int i = 0; i < n; ++i) {
    int k = 0;
    for (int iz = 0; iz < CZ; ++iz)
      for (int iy = 0; iy < CY; ++iy)
        for (int ix = 0; ix < CX; ++ix, ++k) {
          const int cz = iz ? a[2].i1[i] : a[2].i0[i], cy = iy ? a[1].i1[i] : a[1].i0[i];
          const int cx = ix ? a[0].i1[i] : a[0].i0[i];
          const T wz = iz ? a[2].w1[i] : a[2].w0[i], wy = iy ? a[1].w1[i] : a[1].w0[i];
          const T wx = ix ? a[0].w1[i] : a[0].w0[i];
          cell[i * kPer + k] = cz * HW + cy * W + cx;
          weight[i * kPer + k] = wz * wy * wx * scale[i];
        }
  }
}

// The corners of a chunk of mapped positions u = (x, y, z).
template <typename T>
void store_corners(const impl::FilterGeometry<T>& g, int n, const T* x, const T* y, const T* z, const T* scale,
                   int32_t* cell, T* weight) {
  AxisChunk<T> a[3];
  const T* u[3] = {x, y, z};
  for (int axis = 0; axis < 3; ++axis) axis_chunk(g, axis, n, u[axis], a[axis]);
  const int W = g.size[0], HW = g.size[0] * g.size[1];
  // Corners per axis: 2 for a linear mode on an axis of size > 1, else 1 (FilterGeometry::num_corners).
  const bool linear = g.interpolation != impl::Interpolation::NearestNeighbor;
  const int cx = linear && g.size[0] > 1 ? 2 : 1, cy = linear && g.size[1] > 1 ? 2 : 1;
  const int cz = linear && g.size[2] > 1 ? 2 : 1;
  switch (cx * 100 + cy * 10 + cz) {
    case 221: return combine_corners<2, 2, 1>(a, W, HW, n, scale, cell, weight);
    case 222: return combine_corners<2, 2, 2>(a, W, HW, n, scale, cell, weight);
    case 111: return combine_corners<1, 1, 1>(a, W, HW, n, scale, cell, weight);
    case 211: return combine_corners<2, 1, 1>(a, W, HW, n, scale, cell, weight);
    case 121: return combine_corners<1, 2, 1>(a, W, HW, n, scale, cell, weight);
    case 112: return combine_corners<1, 1, 2>(a, W, HW, n, scale, cell, weight);
    case 212: return combine_corners<2, 1, 2>(a, W, HW, n, scale, cell, weight);
    default: return combine_corners<1, 2, 2>(a, W, HW, n, scale, cell, weight);
  }
}

}  // namespace detail

// Corners of every edge of rows with positions row_pos and edge sources src (relative position
// src_pos[j] - row_pos[r]) into cell and weight ([E * num_corners] each). Optional scales: edge_importance [E],
// src_importance [num sources], and normalize (1 / sum of edge importances of the row, when that sum is
// non-zero).
template <typename T, typename Index>
void compute_corners_into(const FilterGeometry<T>& geometry, int64_t rows, const int64_t* splits, const Index* src,
                          const T* row_pos, const T* src_pos, const Extents<T>& extents, const T* edge_importance,
                          const T* src_importance, bool normalize, int32_t* cell, T* weight) {
  const int per_edge = geometry.num_corners();
  const int64_t num_edges = splits[rows];
  std::vector<T> row_scale;
  if (normalize) {
    row_scale.resize(rows);
#pragma omp parallel for schedule(static) if (rows > detail::kSerialRows)
    for (int64_t r = 0; r < rows; ++r) {
      T n = T(0);
      for (int64_t e = splits[r]; e < splits[r + 1]; ++e) n += edge_importance ? edge_importance[e] : T(1);
      row_scale[r] = n != T(0) ? T(1) / n : T(1);
    }
  }
  constexpr int kChunk = detail::kCornerChunk;
  const int64_t chunks = (num_edges + kChunk - 1) / kChunk;
#pragma omp parallel if (num_edges > detail::kSerialEdges)
  {
    alignas(64) T x[kChunk], y[kChunk], z[kChunk], ex[kChunk], ey[kChunk], ez[kChunk], scale[kChunk];
#pragma omp for schedule(static)
    for (int64_t chunk = 0; chunk < chunks; ++chunk) {
      const int64_t e0 = chunk * kChunk, n = std::min<int64_t>(kChunk, num_edges - e0);
      int64_t r = std::upper_bound(splits, splits + rows + 1, e0) - splits - 1;  // the row holding edge e0
      // Row by row: the row's position, extents and scale are read once, and each row's edges run as a loop
      // of independent iterations (one edge at a time with the row found per edge, this gather took half
      // the corners' time).
      for (int64_t e = e0, end = e0 + n; e < end; ++r) {
        const int64_t row_end = std::min(splits[r + 1], end);
        const T ax = row_pos[3 * r], ay = row_pos[3 * r + 1], az = row_pos[3 * r + 2];
        T ext[3];
        extents.of_row(r, ext);
        const T rs = normalize ? row_scale[r] : T(1);
        const int i0 = static_cast<int>(e - e0), count = static_cast<int>(row_end - e);
        const Index* sj = src + e;
        const T* ei = edge_importance ? edge_importance + e : nullptr;
#pragma omp simd
        for (int k = 0; k < count; ++k) {
          const int64_t j = sj[k];
          const T* b = src_pos + 3 * j;
          x[i0 + k] = b[0] - ax;
          y[i0 + k] = b[1] - ay;
          z[i0 + k] = b[2] - az;
          ex[i0 + k] = ext[0];
          ey[i0 + k] = ext[1];
          ez[i0 + k] = ext[2];
          T s = rs;
          if (ei) s *= ei[k];
          if (src_importance) s *= src_importance[j];
          scale[i0 + k] = s;
        }
        e = row_end;
      }
      detail::map_chunk(geometry.mapping, static_cast<int>(n), x, y, z, ex, ey, ez);
      detail::store_corners(geometry, static_cast<int>(n), x, y, z, scale, cell + e0 * per_edge,
                            weight + e0 * per_edge);
    }
  }
}

template <typename T, typename Index>
EdgeCorners<T> compute_corners(const FilterGeometry<T>& geometry, int64_t rows, const int64_t* splits,
                               const Index* src, const T* row_pos, const T* src_pos, const Extents<T>& extents,
                               const T* edge_importance, const T* src_importance, bool normalize) {
  EdgeCorners<T> c;
  c.per_edge = geometry.num_corners();
  c.size = splits[rows] * c.per_edge;
  c.own_cell = ReusedArray<int32_t>(c.size);
  c.own_weight = ReusedArray<T>(c.size);
  compute_corners_into(geometry, rows, splits, src, row_pos, src_pos, extents, edge_importance, src_importance,
                       normalize, c.own_cell.data(), c.own_weight.data());
  c.cell = c.own_cell.data();
  c.weight = c.own_weight.data();
  return c;
}

// Corners the caller computed earlier (per_edge per edge, num_edges edges).
template <typename T>
EdgeCorners<T> given_corners(int per_edge, int64_t num_edges, const int32_t* cell, const T* weight) {
  EdgeCorners<T> c;
  c.per_edge = per_edge;
  c.size = num_edges * per_edge;
  c.cell = cell;
  c.weight = weight;
  return c;
}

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

template <typename T>
using RowMajor = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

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

// 64-byte aligned storage: the fill's vector updates then never straddle two cache lines.
template <typename T>
struct CacheLineAllocator {
  using value_type = T;
  CacheLineAllocator() = default;
  template <typename U>
  CacheLineAllocator(const CacheLineAllocator<U>&) {}
  T* allocate(size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), std::align_val_t(64))); }
  void deallocate(T* p, size_t) { ::operator delete(p, std::align_val_t(64)); }
  friend bool operator==(const CacheLineAllocator&, const CacheLineAllocator&) { return true; }
  friend bool operator!=(const CacheLineAllocator&, const CacheLineAllocator&) { return false; }
};

// The im2col matrix of one block of rows, dense or sparse (see the file comment).
template <typename T>
struct Block {
  int64_t first = 0, count = 0;
  bool dense = true;
  // sparse form: touched (row, cell) pairs grouped by cell; slot_of[r * cells + k] is their slot
  std::vector<int32_t> slot_of, touched, cell_start, cell_fill, slot_row;
  std::vector<T, CacheLineAllocator<T>> a;  // dense [count, cells * C] or sparse [slots, C]
  std::vector<uint64_t> cells_of;  // dense with at most 64 cells: each row's touched cells (RowSupport)
  // dense for bfloat16 products (build_block's rounded): each row of a also rounded, in to_bf16_pairs form
  bool bf16 = false;
  std::vector<uint32_t> words;
  RowSupport support(int C) const { return {cells_of.empty() ? nullptr : cells_of.data(), C}; }
};

// One scratch block per thread, kept between calls so that repeated operator calls reuse its memory.
template <typename T>
Block<T>& thread_block() {
  thread_local Block<T> block;
  return block;
}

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

// Non-zero corner weights (an upper bound of the touched (row, cell) pairs), estimated from 128 evenly spread
// runs of 32 consecutive corners: the count only steers the choice of strategy, and 32 is a multiple of the
// corners per edge (1, 2, 4 or 8), so a run holds each corner position equally often. It runs on one thread
// while the others wait: single corners spread over the list each missed the cache and the TLB.
template <typename T>
int64_t live_corners(const EdgeCorners<T>& corners) {
  constexpr int64_t kRuns = 128, kRun = 32;
  const auto live_in = [](const T* w, int64_t n) { return std::count_if(w, w + n, [](T x) { return x != T(0); }); };
  if (corners.size <= kRuns * kRun) return live_in(corners.weight, corners.size);
  int64_t live = 0;
  for (int64_t i = 0; i < kRuns; ++i) live += live_in(corners.weight + i * (corners.size - kRun) / kRuns, kRun);
  return live * corners.size / (kRuns * kRun);
}

// Dense im2col when the corners of an average row cover at least half of the cells.
inline bool prefer_dense(int64_t live, int64_t rows, int cells) { return 2 * live >= rows * int64_t(cells); }

// The filter gradient grouped by source costs sources * cells products of the filter; grouped by row (the
// im2col), one per touched (row, cell) pair. Grouping by source wins when many rows read few sources (a
// coarse-to-fine convolution).
inline bool prefer_by_source(int64_t live, int64_t rows, int64_t sources, int cells) {
  return 2 * sources * int64_t(cells) < std::min(live, rows * int64_t(cells));
}

// apply() with source features (pairs: ascc's f_i + f_j), in multiply-adds: the im2col fills cin values per
// live corner (reading two with pairs) and multiplies at most one [cin, cout] filter per touched (row, cell)
// pair, a GEMM too narrow to run at full rate below 8 output columns (priced as 8) and faster on the
// register tiles (gemm_price); transform-first multiplies every (source, cell) and then gathers cout values
// per live corner from rows of H [sources, cells, cout] in random order (with pairs, also the row's own,
// which stays in cache). Measured on DMCF's convolutions (2 cores, AMD EPYC): a gathered value costs about
// as much as 4 multiply-adds of Eigen's GEMM while H stays in cache (2.4 MB) and 24 once it does not
// (32 MB). So the im2col wins for coarse-to-fine convolutions (15k rows from 4k sources, 8 -> 32: 2.5
// against 9.1 ms; from 289 sources, 4 -> 32: 1.6 against 2.3 ms), transform-first for ascc with 2 or 3
// outputs (2D 15k points 32 -> 2: 4.9 against 5.9 ms; 3D kernel 6^3 32 -> 3: 11 against 20), where the direct
// products (direct_cost, below) now beat both.
template <typename T>
double im2col_cost(int64_t live, int64_t rows, int cells, int cin, int cout, bool pairs) {
  const double touched = std::min(double(live), double(rows) * cells);
  return double(live) * cin * (pairs ? 2 : 1) + touched * cin * std::max(cout, 8) * gemm_price<T>(cout);
}

template <typename T>
double transform_cost(int64_t live, int64_t sources, int cells, int cin, int cout, bool pairs) {
  const double h_bytes = double(sources) * cells * cout * sizeof(T);
  const double per_gathered = (h_bytes <= double(4 << 20) ? 4 : 24) + (pairs ? 1 : 0);
  return double(sources) * cells * cin * cout + double(live) * cout * per_gathered;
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

// apply() straight from the corners, in multiply-adds: every live corner multiplies its edge's feature
// with one [C, cout] filter, all of which stay in L1. Against the im2col and transform-first costs above
// (same units) this wins for narrow outputs on rows that touch few cells: ascc 32 -> 2 on DMCF's 15k
// points (transform-first: 15k x 64 x 64 products, then a gather from 7.8 MB of transformed sources).
inline double direct_cost(int64_t live, int cin, int cout) { return double(live) * cin * cout; }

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

// The widths apply_direct_wide has: 4 or 8 input channels, 16, 24 or 32 outputs, 4 or 8 corners an edge.
inline bool has_wide_direct(int cin, int cout, int per_edge) {
  return (cin == 4 || cin == 8) && (cout == 16 || cout == 24 || cout == 32) && (per_edge == 4 || per_edge == 8);
}

// The widths apply_by_cell has: 8 input channels into 32 outputs (whose filters outgrow L1, so that
// apply_direct_wide does not take them), 4 corners an edge (2D kernels; 3D ones were not measured).
inline bool has_by_cell(int cin, int cout, int per_edge) { return cin == 8 && cout == 32 && per_edge == 4; }

// apply_direct_wide in multiply-adds (im2col_cost's units), where it has the widths, the features are the
// sources' and the filters stay in L1 (32 KB): live * cin * cout at 0.4 each. Measured on DMCF's coarse-to-fine
// lists (bench lattice, 15k rows, ~48 live corners and ~44 touched cells a row; 2 threads, AVX-512, min of 60
// calls), against the im2col: 289 -> 15,129, 4 -> 32: 0.74 against 1.14 ms; 289 -> 3,969, 4 -> 16: 0.12
// against 0.26; 1,089 -> 3,969, 8 -> 16: 0.20 against 0.36; but 3,969 -> 15,129, 8 -> 32 (64 KB of filters):
// 1.74-1.76 against 1.80, or 1.90-1.95 with the channels in two groups of 4 each over a block of rows
// (apply_by_cell takes it). The feature gradients of fine-to-coarse convolutions into 4 channels run here too
// (the same pass over the inverted lists): 15k -> 289, 32 -> 4: 2.13-2.19 -> 1.68-1.73 ms for the backward;
// 15k -> 1,089, 24 -> 4: 2.94-3.01 -> 2.52-2.61. Other targets keep the im2col (not measured there).
template <typename T>
double wide_direct_cost(int64_t live, int cells, int cin, int cout, int per_edge, FeatureMode mode) {
#if defined(__AVX512F__)
  const bool fits = int64_t(cells) * cin * cout * int64_t(sizeof(T)) <= (32 << 10);
  if (mode == FeatureMode::Source && fits && has_wide_direct(cin, cout, per_edge))
    return 0.4 * double(live) * cin * cout;
#endif
  return INFINITY;
}

// apply_by_cell in multiply-adds (im2col_cost's units), where it has the widths and the features are the
// sources': live * cin * cout at 0.45 each. Measured on DMCF's lists (bench lattice, 2 threads, AVX-512, min
// of 60 calls): 3,969 -> 15,129, 8 -> 32: 1.50-1.64 against 1.89 ms for the im2col; 1,089 -> 15,129, 8 -> 32:
// 1.57 against 1.85. Not taken, where apply_direct_wide keeps each row's sums in registers: 4 -> 32 (1.16
// against 0.77 ms), 8 -> 16 (1,089 -> 3,969: 0.33 against 0.21); nor 16 -> 32, whose cells' filters go in two
// groups (2.86-2.91 against 2.89-2.95 for the im2col on 3,969 -> 15,129; 3.25-3.29 against 3.21-3.22 on
// 15,129 -> 15,129).
inline double by_cell_cost(int64_t live, int cin, int cout, int per_edge, FeatureMode mode) {
#if defined(__AVX512F__)
  if (mode == FeatureMode::Source && has_by_cell(cin, cout, per_edge)) return 0.45 * double(live) * cin * cout;
#endif
  return INFINITY;
}

template <typename T, typename Index>
void apply_by_cell(const EdgeList<Index>& list, const EdgeCorners<T>& corners, const EdgeFeatures<T>& f, int cells,
                   const T* filters, int cout, T* out, bool add) {
  assert(has_by_cell(f.channels, cout, corners.per_edge));
  apply_by_cell<8, 32, 4>(list, corners, f.src, cells, filters, out, add);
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

// Whether rows that read these corners are better grouped by source (see detail::prefer_by_source).
template <typename T>
bool reads_few_sources(const EdgeCorners<T>& corners, int64_t rows, int64_t sources, int cells) {
  return detail::prefer_by_source(detail::live_corners(corners), rows, sources, cells);
}

// How apply() writes its output: Set overwrites it (whatever the memory held: the operators allocate it
// uninitialised, and the dense im2col's GEMM writes it once instead of adding to zeros), Add adds to it.
enum class Write { Set, Add };

// out[r] (+)= sum over the edges of row r, corners c: weight * filters[cell_c]^T feature(edge).
// filters: [cells, C, cout] row-major; out: [rows, cout]. bf16: the dense im2col's products in bfloat16
// where the build and shapes allow (bf16_filters); the operators ask for it in their forward only.
// check_values: the sources and cells are checked here (ValuesOutOfRange), by the im2col fill as it reads
// them (ValueRange).
template <typename T, typename Index>
void apply(const EdgeList<Index>& list, const EdgeCorners<T>& corners, const EdgeFeatures<T>& f, int cells,
           const T* filters, int cout, T* out, Write write, bool bf16 = false, bool check_values = false) {
  using Mat = detail::RowMajor<T>;
  const int C = f.channels;
  const auto clear = [&] {
    if (write == Write::Set) std::fill(out, out + list.rows * cout, T(0));
  };
  if (list.rows == 0 || cout == 0) return;
  if (C == 0) return clear();
  const int64_t live = detail::live_corners(corners);
  // Pair features (ascc) transform once when rows and sources are one point set: H then serves both ends.
  const bool pairs = f.mode == FeatureMode::Sum;
  const bool transformable = f.mode == FeatureMode::Source || (pairs && f.row == f.src && f.sources == list.rows);
  const double im2col = detail::im2col_cost<T>(live, list.rows, cells, C, cout, pairs);
  const double transform = transformable ? detail::transform_cost<T>(live, f.sources, cells, C, cout, pairs) : INFINITY;
  const bool direct = cout < 8 && detail::direct_cost(live, C, cout) < std::min(im2col, transform);
  const bool wide_direct = !direct && detail::wide_direct_cost<T>(live, cells, C, cout, corners.per_edge, f.mode) <
                                    std::min(im2col, transform);
  // (Not against bfloat16 products: 3,969 -> 15k, 8 -> 32 took 1.51-1.66 ms grouped by cell, 1.31-1.32 so. Its
  // 32-bit corner counts hold any list whose corners do: int64 counts ran 1-2% slower.)
  const bool by_cell = !direct && !detail::bf16_products<T>(bf16, cout) && corners.size <= INT32_MAX &&
                       detail::by_cell_cost(live, C, cout, corners.per_edge, f.mode) < std::min(im2col, transform);
  if (direct || wide_direct || by_cell || transform < im2col) {
    if (check_values) detail::require_in_range(list, corners, cells, f.sources);
    if (wide_direct) return detail::apply_direct_wide(list, corners, f, filters, cout, out, write == Write::Add);
    if (by_cell) return detail::apply_by_cell(list, corners, f, cells, filters, cout, out, write == Write::Add);
    clear();
    if (direct) return detail::apply_direct(list, corners, f, cells, filters, cout, out);
    return detail::transform_then_gather(list, corners, f, cells, filters, cout, out);
  }
  const bool dense = detail::prefer_dense(live, list.rows, cells);
  const int64_t bs = detail::block_rows<T>(dense, cells, C, list.rows);
  const int64_t blocks = (list.rows + bs - 1) / bs;
  const std::vector<uint32_t> packed = detail::bf16_filters(bf16 && dense, filters, int64_t(cells) * C, cout);
  const std::vector<T> wide = dense ? detail::widened_filters(filters, int64_t(cells) * C, cout) : std::vector<T>();
  std::atomic<bool> out_of_range{false};
  const detail::ValueRange range{static_cast<uint64_t>(f.sources), static_cast<uint32_t>(cells)};
#pragma omp parallel if (blocks > 1 && im2col > detail::kSerialWork)
  {
    detail::Block<T>& b = detail::thread_block<T>();
    std::vector<T> tmp;
#pragma omp for schedule(dynamic, 1)
    for (int64_t blk = 0; blk < blocks; ++blk) {
      const int64_t first = blk * bs, count = std::min(bs, list.rows - first);
      if (!detail::build_block(list, corners, f, cells, dense, first, count, b, !packed.empty(),
                               check_values ? &range : nullptr)) {
        out_of_range.store(true, std::memory_order_relaxed);
        continue;
      }
      Eigen::Map<Mat> o(out + first * cout, count, cout);
      if (dense) {
        detail::dense_product(b, int64_t(cells) * C, C, filters, packed.empty() ? nullptr : packed.data(), wide,
                              cout, out + first * cout, write == Write::Add);
        continue;
      }
      if (write == Write::Set) o.setZero();
      for (int k = 0; k < cells; ++k) {
        const int32_t s0 = b.cell_start[k], m = b.cell_start[k + 1] - s0;
        if (m == 0) continue;
        tmp.resize(int64_t(m) * cout);
        gemm<T>(m, cout, C, b.a.data() + int64_t(s0) * C, C, filters + int64_t(k) * C * cout, tmp.data(), false);
        Eigen::Map<Mat> t(tmp.data(), m, cout);
        for (int32_t i = 0; i < m; ++i) o.row(b.slot_row[s0 + i]) += t.row(i);
      }
    }
  }
  if (out_of_range.load()) throw ValuesOutOfRange();
}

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
