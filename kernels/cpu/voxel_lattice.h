// Multi-scale query points (cconv.md 5), free of torch types: the corners of the voxels that hold the
// points, with a 10% hysteresis band, deduplicated, in ascending lattice order (z, y, x).
#pragma once

#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace dmcf::cpu {

// voxel[a] = voxel_size[a] * stride; an axis with voxel 0 is not gridded (its coordinate is the centre).
// Most corners repeat those of neighbouring points: when the lattice's bounding box has at most a few
// cells per corner, the corners are marked in an occupancy mask over it, read in order (linear time; a sort
// of the 24-byte keys took ~7 ms for 15k points, collecting the keys before marking them ~1 ms); scattered
// points (a particle thrown far away) have their keys sorted.
template <typename T>
std::vector<T> voxel_lattice_points(const T* points, int64_t n, const double voxel[3]) {
  if (n == 0) return {};
  double centre[3] = {0, 0, 0};
  for (int64_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) centre[a] += points[3 * i + a];
  for (double& c : centre) c /= double(n);
  using Key = std::array<int64_t, 3>;  // lattice coordinates in (z, y, x) order, so sorting is z-major
  const auto cell_of = [&](const T* p, double band) {
    Key k;
    for (int a = 0; a < 3; ++a)
      k[2 - a] = voxel[a] > 0 ? static_cast<int64_t>(std::floor((p[a] - centre[a]) / voxel[a] + band)) : 0;
    return k;
  };
  std::vector<Key> offsets;  // the corner offsets {0, 1} along the gridded axes
  for (int corner = 0; corner < 8; ++corner) {
    Key off;
    bool used = true;
    for (int a = 0; a < 3; ++a) {
      off[2 - a] = (corner >> a) & 1;
      if (off[2 - a] && voxel[a] <= 0) used = false;
    }
    if (used) offsets.push_back(off);
  }
  // Every point's two band cells (the second only where it differs) plus the offsets, for points [i0, i1).
  const auto for_each_corner = [&](int64_t i0, int64_t i1, auto&& f) {
    const auto corners_of = [&](const Key& c) {
      for (const Key& off : offsets) f(Key{c[0] + off[0], c[1] + off[1], c[2] + off[2]});
    };
    for (int64_t i = i0; i < i1; ++i) {
      const Key a = cell_of(points + 3 * i, -0.1), b = cell_of(points + 3 * i, 0.1);
      corners_of(a);
      if (b != a) corners_of(b);
    }
  };
  // The lattice's bounding box: cell_of is monotone in each coordinate, so its extremes are the cells of the
  // points' extremes; the last offset has every gridded bit set.
  T low[3] = {points[0], points[1], points[2]}, high[3] = {points[0], points[1], points[2]};
  for (int64_t i = 1; i < n; ++i)
    for (int a = 0; a < 3; ++a) {
      low[a] = std::min(low[a], points[3 * i + a]);
      high[a] = std::max(high[a], points[3 * i + a]);
    }
  const Key lo = cell_of(low, -0.1);
  Key hi = cell_of(high, 0.1);
  for (int k = 0; k < 3; ++k) hi[k] += offsets.back()[k];
  double cells = 1;  // in double: a scattered cloud's box overflows int64
  for (int k = 0; k < 3; ++k) cells *= double(hi[k] - lo[k] + 1);
  std::vector<Key> keys;
  if (cells > 16.0 * double(n) * double(offsets.size()) + 4096) {
    keys.reserve(2 * n * offsets.size());
    for_each_corner(0, n, [&](const Key& k) { keys.push_back(k); });
    std::sort(keys.begin(), keys.end());
    keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  } else {
    const int64_t ny = hi[1] - lo[1] + 1, nx = hi[2] - lo[2] + 1;
    std::vector<uint8_t> used;  // assigned, not sized at construction: GCC 12 then warns falsely (free-nonheap-object)
    used.assign(static_cast<size_t>(cells), 0);
    // In parallel: threads may mark a cell at once, all with the same value (relaxed atomic stores, plain
    // byte stores on x86). The bench lattice's 15k points, 2 threads: 0.16-0.22 -> 0.13-0.19 ms a call.
    uint8_t* mark = used.data();
#pragma omp parallel if (n > 4096)
    {
      const int64_t t = omp_get_thread_num(), team = omp_get_num_threads();
      for_each_corner(n * t / team, n * (t + 1) / team, [&](const Key& k) {
        __atomic_store_n(mark + ((k[0] - lo[0]) * ny + (k[1] - lo[1])) * nx + (k[2] - lo[2]), uint8_t(1),
                         __ATOMIC_RELAXED);
      });
    }
    for (size_t c = 0; c < used.size(); ++c)
      if (used[c]) {
        const int64_t i = static_cast<int64_t>(c);
        keys.push_back({lo[0] + i / (ny * nx), lo[1] + i / nx % ny, lo[2] + i % nx});
      }
  }
  std::vector<T> out(keys.size() * 3);
  for (size_t p = 0; p < keys.size(); ++p)
    for (int a = 0; a < 3; ++a)
      out[3 * p + a] = static_cast<T>(voxel[a] > 0 ? double(keys[p][2 - a]) * voxel[a] + centre[a] : centre[a]);
  return out;
}

}  // namespace dmcf::cpu
