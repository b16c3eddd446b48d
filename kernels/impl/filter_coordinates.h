// Filter coordinates of one neighbour pair: coordinate mapping, grid coordinates and interpolation
// corners (shared/reference/cconv.md 1.1-1.3). Plain templates over scalars, free of torch types, so the
// CPU kernels and the CUDA kernels compute exactly the same thing.
#pragma once

#include <cmath>
#include <cstdint>

#if defined(__CUDACC__)
#define DMCF_HD __host__ __device__ __forceinline__
#else
#define DMCF_HD inline
#endif

namespace dmcf::impl {

enum class Mapping : int { BallToCubeRadial = 0, BallToCubeVolumePreserving = 1, Identity = 2 };
enum class Interpolation : int { Linear = 0, LinearBorder = 1, NearestNeighbor = 2 };

// The most corners one pair touches: 2 per axis in 3D.
constexpr int kMaxCorners = 8;

// Kernel grid and how relative positions are mapped onto it.
template <typename T>
struct FilterGeometry {
  int size[3];  // (W, H, D): grid cells along x, y, z
  Mapping mapping;
  Interpolation interpolation;
  bool align_corners;
  T offset[3];  // used only when align_corners is false

  DMCF_HD int num_cells() const { return size[0] * size[1] * size[2]; }
  // Corners per pair: 2 per axis of size > 1 for the linear modes, 1 for nearest neighbour.
  DMCF_HD int num_corners() const {
    if (interpolation == Interpolation::NearestNeighbor) return 1;
    return (size[0] > 1 ? 2 : 1) * (size[1] > 1 ? 2 : 1) * (size[2] > 1 ? 2 : 1);
  }
};

// A kernel grid of filters [D, H, W, Cin, Cout]; offset: 3 values, or null for zeros (used only when
// align_corners is false).
template <typename T>
FilterGeometry<T> filter_geometry(int64_t depth, int64_t height, int64_t width, Mapping mapping,
                                  Interpolation interpolation, bool align_corners, const T* offset) {
  FilterGeometry<T> g;
  g.size[0] = static_cast<int>(width);   // x
  g.size[1] = static_cast<int>(height);  // y
  g.size[2] = static_cast<int>(depth);   // z
  g.mapping = mapping;
  g.interpolation = interpolation;
  g.align_corners = align_corners;
  for (int a = 0; a < 3; ++a) g.offset[a] = offset ? offset[a] : T(0);
  return g;
}

// Filter extents (contiguous [1 or rows, 1 or 3]): scalar or per axis, shared by all rows or one per row.
template <typename T>
struct Extents {
  const T* data;
  bool per_row;
  bool per_axis;

  DMCF_HD void of_row(int64_t r, T e[3]) const {
    const T* p = data + (per_row ? r * (per_axis ? 3 : 1) : 0);
    e[0] = p[0];
    e[1] = per_axis ? p[1] : p[0];
    e[2] = per_axis ? p[2] : p[0];
  }
};

// atan of an argument in [-1, 1], the only range the cylinder-to-cube map needs. float: a polynomial on
// [0, tan(pi/8)] after the reduction atan(t) = pi/4 + atan((t-1)/(t+1)), within ~2e-7 relative of atanf and
// several times faster; double: std::atan (the gradient checks run in double).
template <typename T>
DMCF_HD T atan_unit(T x) {
  return std::atan(x);
}

template <>
DMCF_HD float atan_unit<float>(float x) {
  const float a = std::fabs(x);
  const bool reduce = a > 0.414213562f;
  const float t = reduce ? (a - 1.0f) / (a + 1.0f) : a;
  const float z = t * t;
  const float p = (((8.05374449538e-2f * z - 1.38776856032e-1f) * z + 1.99777106478e-1f) * z - 3.33329491539e-1f) * z * t + t;
  return std::copysign(reduce ? 0.785398163f + p : p, x);
}

// The mappings below are branch-free (selects, not early returns) so that the CPU kernels vectorise them
// over edges and CUDA threads do not diverge. Values computed for an unselected case may be inf or NaN.

// Unit ball -> cube, radial stretch: u = q * |q|_2 / |q|_inf (result in [-1, 1]^3).
template <typename T>
DMCF_HD void ball_to_cube_radial(T& x, T& y, T& z) {
  const T ax = std::fabs(x), ay = std::fabs(y), az = std::fabs(z);
  const T m = ax > ay ? ax : ay;
  const T inf_norm = m > az ? m : az;
  const T s = inf_norm < T(1e-8) ? T(0) : std::sqrt(x * x + y * y + z * z) / inf_norm;
  x *= s;
  y *= s;
  z *= s;
}

// The cylinder -> cube step of ball_to_cube_volume_preserving: (x, y) of the cylinder's disk to the square.
template <typename T>
DMCF_HD void disk_to_square(T& x, T& y) {
  const T r2 = x * x + y * y;
  const T r = std::sqrt(r2);
  const bool x_major = std::fabs(y) <= std::fabs(x);
  const T t = std::copysign(r, x_major ? x : y);
  constexpr T kFourOverPi = T(1.27323954473516268615);
  const T a = t * kFourOverPi * atan_unit(x_major ? y / x : x / y);
  const bool axis = r2 < T(1e-12);
  const T nx = x_major ? t : a, ny = x_major ? a : t;
  x = axis ? T(0) : nx;
  y = axis ? T(0) : ny;
}

// Unit ball -> cylinder -> cube, volume preserving (result in [-1, 1]^3).
template <typename T>
DMCF_HD void ball_to_cube_volume_preserving(T& x, T& y, T& z) {
  // ball -> cylinder
  const T xy2 = x * x + y * y;
  const T n2 = xy2 + z * z;
  const T n = std::sqrt(n2);
  const bool cap = T(1.25) * z * z > xy2;
  const T s_cap = std::sqrt(T(3) * n / (n + std::fabs(z)));
  const T s_side = n / std::sqrt(xy2);
  const bool origin = n2 < T(1e-12);
  const T s = origin ? T(0) : (cap ? s_cap : s_side);
  x *= s;
  y *= s;
  z = origin ? T(0) : (cap ? std::copysign(n, z) : T(1.5) * z);
  disk_to_square(x, y);
}

// Relative position (x, y, z) = p (input minus output), in place -> u in [-0.5, 0.5]^3, for the filter
// extent (ex, ey, ez). The mapping is a template argument so that loops over edges can vectorise. kPlanar:
// the caller's z is 0 (planar data) and stays 0; the volume-preserving mapping's ball -> cylinder step is
// then the identity (s = |p| / |p| = 1 exactly), so only its cylinder -> cube step runs: the same values at
// half the square roots and divisions.
template <Mapping M, bool kPlanar = false, typename T>
DMCF_HD void map_to_unit_cube(T& x, T& y, T& z, T ex, T ey, T ez) {
  if (M == Mapping::Identity) {
    x /= ex;
    y /= ey;
    if (!kPlanar) z /= ez;
    return;
  }
  x = T(2) * x / ex;
  y = T(2) * y / ey;
  if (!kPlanar) z = T(2) * z / ez;
  if (M == Mapping::BallToCubeRadial)
    ball_to_cube_radial(x, y, z);
  else if (kPlanar)
    disk_to_square(x, y);
  else
    ball_to_cube_volume_preserving(x, y, z);
  x *= T(0.5);
  y *= T(0.5);
  if (!kPlanar) z *= T(0.5);
}

// Up to two (index, weight) pairs along one axis of the grid.
template <typename T>
struct AxisCorners {
  int count;
  int index[2];
  T weight[2];
};

// The corners along an axis of size > 1, the interpolation fixed at compile time (so that loops over
// positions vectorise); axis_corners below is the general entry point.
// s: the axis' size; offset: the geometry's offset along it.
template <Interpolation I, typename T>
DMCF_HD AxisCorners<T> axis_corners_of(int s, bool align_corners, T offset, T u) {
  AxisCorners<T> r;
  const T c = align_corners ? (u + T(0.5)) * T(s - 1) : u * T(s) + offset + T(s / 2) - (s % 2 == 0 ? T(0.5) : T(0));

  switch (I) {
    case Interpolation::NearestNeighbor: {
      int i = static_cast<int>(std::round(c));  // half away from zero
      i = i < 0 ? 0 : (i > s - 1 ? s - 1 : i);
      r.count = 1;
      r.index[0] = i;
      r.weight[0] = T(1);
      return r;
    }
    case Interpolation::Linear: {
      int i0 = static_cast<int>(c);  // truncation, then clamp to the edge
      i0 = i0 < 0 ? 0 : (i0 > s - 1 ? s - 1 : i0);
      const int i1 = i0 + 1 < s - 1 ? i0 + 1 : s - 1;
      T a = c - T(i0);
      a = a < T(0) ? T(0) : (a > T(1) ? T(1) : a);
      r.count = 2;
      r.index[0] = i0;
      r.index[1] = i1;
      r.weight[0] = T(1) - a;
      r.weight[1] = a;
      return r;
    }
    case Interpolation::LinearBorder:
    default: {
      const T f = std::floor(c);
      const int i0 = static_cast<int>(f);
      const T a = c - f;
      // Corners outside the grid read zero padding: keep their slot with weight 0 and a valid index.
      r.count = 2;
      r.index[0] = i0 < 0 ? 0 : (i0 > s - 1 ? s - 1 : i0);
      r.index[1] = i0 + 1 < 0 ? 0 : (i0 + 1 > s - 1 ? s - 1 : i0 + 1);
      r.weight[0] = (i0 >= 0 && i0 <= s - 1) ? T(1) - a : T(0);
      r.weight[1] = (i0 + 1 >= 0 && i0 + 1 <= s - 1) ? a : T(0);
      return r;
    }
  }
}

// The weight of the one cell of an axis of size 1, where both corners of a linear mode lie on cell 0 or
// outside the grid, so they merge into one corner. Nearest neighbour, linear (clamped to the edge) and aligned
// corners (c = 0) give weight 1. linear_border without aligned corners has c = u + offset (|u| <= 1/2 inside
// the filter): the corner on the far side of cell 0 reads the zero padding, which leaves cell 0 the weight
// 1 - |c| of its own corner (0 once |c| >= 1), as in Open3D.
template <Interpolation I, typename T>
DMCF_HD T size_one_axis_weight(bool align_corners, T offset, T u) {
  if (I != Interpolation::LinearBorder || align_corners) return T(1);
  const AxisCorners<T> a = axis_corners_of<Interpolation::LinearBorder>(1, false, offset, u);
  return a.weight[0] + a.weight[1];  // one of them is 0
}

template <typename T>
DMCF_HD AxisCorners<T> axis_corners(const FilterGeometry<T>& g, int axis, T u) {
  if (g.size[axis] == 1) {  // a size-1 axis (2D data): one corner, cell 0
    AxisCorners<T> r;
    r.count = 1;
    r.index[0] = 0;
    r.weight[0] = g.interpolation == Interpolation::LinearBorder
                      ? size_one_axis_weight<Interpolation::LinearBorder>(g.align_corners, g.offset[axis], u)
                      : T(1);
    return r;
  }
  switch (g.interpolation) {
    case Interpolation::NearestNeighbor: return axis_corners_of<Interpolation::NearestNeighbor>(g.size[axis], g.align_corners, g.offset[axis], u);
    case Interpolation::Linear: return axis_corners_of<Interpolation::Linear>(g.size[axis], g.align_corners, g.offset[axis], u);
    case Interpolation::LinearBorder:
    default: return axis_corners_of<Interpolation::LinearBorder>(g.size[axis], g.align_corners, g.offset[axis], u);
  }
}

// All interpolation corners of a mapped position u: cell k = z*H*W + y*W + x, x fastest.
// Writes g.num_corners() entries; returns that count.
template <typename T>
DMCF_HD int unit_cube_corners(const FilterGeometry<T>& g, const T u[3], int cell[kMaxCorners],
                              T weight[kMaxCorners]) {
  const AxisCorners<T> cx = axis_corners(g, 0, u[0]);
  const AxisCorners<T> cy = axis_corners(g, 1, u[1]);
  const AxisCorners<T> cz = axis_corners(g, 2, u[2]);
  const int W = g.size[0], HW = g.size[0] * g.size[1];
  int n = 0;
  for (int iz = 0; iz < cz.count; ++iz)
    for (int iy = 0; iy < cy.count; ++iy)
      for (int ix = 0; ix < cx.count; ++ix) {
        cell[n] = cz.index[iz] * HW + cy.index[iy] * W + cx.index[ix];
        weight[n] = cz.weight[iz] * cy.weight[iy] * cx.weight[ix];
        ++n;
      }
  return n;
}

// Window functions of the squared distance relative to the squared radius (cconv.md 2).
template <typename T>
DMCF_HD T window_poly6(T q) {
  T v = T(1) - q;
  v = v * v * v;
  return v < T(0) ? T(0) : (v > T(1) ? T(1) : v);
}

template <typename T>
DMCF_HD T window_peak(T q) {
  const T s = std::sqrt(q);
  return T(1) - T(2) * s + q;
}

}  // namespace dmcf::impl
