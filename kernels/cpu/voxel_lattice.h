// Multi-scale query points (cconv.md 5), free of torch types: the corners of the voxels that hold the
// points, with a 10% hysteresis band, deduplicated, in ascending lattice order (z, y, x).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace dmcf::cpu {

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
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  std::vector<T> out(keys.size() * 3);
  for (size_t p = 0; p < keys.size(); ++p)
    for (int a = 0; a < 3; ++a)
      out[3 * p + a] = static_cast<T>(voxel[a] > 0 ? double(keys[p][2 - a]) * voxel[a] + centre[a] : centre[a]);
  return out;
}

}  // namespace dmcf::cpu
