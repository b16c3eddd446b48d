// Interpolation corners of the edges: relative positions mapped to the unit cube chunk by chunk, then each
// edge's kernel cells and weights with every scale folded in (EdgeCorners: computed or given).
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "cpu/engine/scratch.h"
#include "impl/filter_coordinates.h"

namespace dmcf::cpu {

using impl::Extents;
using impl::FilterGeometry;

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

}  // namespace dmcf::cpu
