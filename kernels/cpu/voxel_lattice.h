// Multi-scale query points (cconv.md 5), free of torch types: the corners of the voxels that hold the
// points, with a 10% hysteresis band, deduplicated, in ascending lattice order (z, y, x).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace dmcf::cpu {

// Sorts keys (z-major) and drops repeats. Most of the 8 keys per point repeat those of its neighbours:
// when the keys' bounding box has at most a few cells per key, an occupancy mask over it read in order
// does this in linear time (a sort of the 24-byte keys took ~7 ms for 15k points); scattered keys (a
// particle thrown far away) are sorted.
inline void deduplicate_sorted(std::vector<std::array<int64_t, 3>>& keys) {
  if (keys.empty()) return;
  std::array<int64_t, 3> lo = keys[0], hi = keys[0];
  for (const auto& k : keys)
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], k[a]), hi[a] = std::max(hi[a], k[a]);
  double cells = 1;  // in double: a scattered cloud's box overflows int64
  for (int a = 0; a < 3; ++a) cells *= double(hi[a] - lo[a] + 1);
  if (cells > 8.0 * double(keys.size()) + 4096) {
    std::sort(keys.begin(), keys.end());
    keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
    return;
  }
  const int64_t ny = hi[1] - lo[1] + 1, nx = hi[2] - lo[2] + 1;
  std::vector<uint8_t> used(static_cast<size_t>(cells), 0);
  for (const auto& k : keys) used[((k[0] - lo[0]) * ny + (k[1] - lo[1])) * nx + (k[2] - lo[2])] = 1;
  keys.clear();
  for (size_t c = 0; c < used.size(); ++c)
    if (used[c]) {
      const int64_t i = static_cast<int64_t>(c);
      keys.push_back({lo[0] + i / (ny * nx), lo[1] + i / nx % ny, lo[2] + i % nx});
    }
}

// voxel[a] = voxel_size[a] * stride; an axis with voxel 0 is not gridded (its coordinate is the centre).
template <typename T>
std::vector<T> voxel_lattice_points(const T* points, int64_t n, const double voxel[3]) {
  if (n == 0) return {};
  double centre[3] = {0, 0, 0};
  for (int64_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) centre[a] += points[3 * i + a];
  for (double& c : centre) c /= double(n);
  using Key = std::array<int64_t, 3>;  // lattice coordinates in (z, y, x) order, so sorting is z-major
  std::vector<Key> keys;
  keys.reserve(n * 8);
  for (int64_t i = 0; i < n; ++i) {
    for (const double band : {-0.1, 0.1}) {
      int64_t cell[3];
      for (int a = 0; a < 3; ++a)
        cell[a] = voxel[a] > 0 ? static_cast<int64_t>(std::floor((points[3 * i + a] - centre[a]) / voxel[a] + band)) : 0;
      for (int corner = 0; corner < 8; ++corner) {
        Key k;
        bool used = true;
        for (int a = 0; a < 3; ++a) {
          const int bit = (corner >> a) & 1;
          if (bit && voxel[a] <= 0) used = false;  // no corner offsets along an ungridded axis
          k[2 - a] = cell[a] + bit;
        }
        if (used) keys.push_back(k);
      }
    }
  }
  deduplicate_sorted(keys);
  std::vector<T> out(keys.size() * 3);
  for (size_t p = 0; p < keys.size(); ++p)
    for (int a = 0; a < 3; ++a)
      out[3 * p + a] = static_cast<T>(voxel[a] > 0 ? double(keys[p][2 - a]) * voxel[a] + centre[a] : centre[a]);
  return out;
}

}  // namespace dmcf::cpu
