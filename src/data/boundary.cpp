#include "data/boundary.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <unordered_map>

namespace dmcf::data {

namespace {

// Far beyond the reference data sets' boundaries (185,447 samples in canyon); a guard against a spacing that
// does not fit the bounds' units.
constexpr std::int64_t kMaxWallPoints = std::int64_t(1) << 24;

}  // namespace

void sample_walls(const std::vector<std::array<double, 2>>& bounds, const WallSampling& s, std::vector<float>& points,
                  std::vector<float>& normals) {
  const int dim = int(bounds.size());
  if (s.layers <= 0) return;
  if (!(s.spacing > 0)) throw std::invalid_argument("wall sampling: spacing must be > 0");
  if (dim < 1 || dim > 3) throw std::invalid_argument("wall sampling: bounds must have 1 to 3 dimensions");
  // Cells per axis: the box's extent in whole cells plus the layers on both sides.
  std::array<std::int64_t, 3> cells{1, 1, 1};
  std::array<double, 3> origin{0, 0, 0};
  for (int d = 0; d < dim; ++d) {
    const std::int64_t inner = std::int64_t(std::llround((bounds[std::size_t(d)][1] - bounds[std::size_t(d)][0]) / s.spacing));
    cells[std::size_t(d)] = inner + 2 * s.layers;
    origin[std::size_t(d)] = bounds[std::size_t(d)][0] - s.layers * s.spacing;
  }
  std::int64_t total = 1, inner = 1;
  for (int d = 0; d < dim; ++d) total *= cells[std::size_t(d)], inner *= cells[std::size_t(d)] - 2 * s.layers;
  if (total - inner > kMaxWallPoints)
    throw std::runtime_error("wall sampling would create " + std::to_string(total - inner) + " points (" +
                             std::to_string(s.layers) + " layers at spacing " + std::to_string(s.spacing) +
                             "); choose a larger spacing or fewer layers");
  std::array<std::int64_t, 3> i{0, 0, 0};
  for (i[2] = 0; i[2] < cells[2]; ++i[2])
    for (i[1] = 0; i[1] < cells[1]; ++i[1])
      for (i[0] = 0; i[0] < cells[0]; ++i[0]) {
        // How many cells outside the box on each axis (<= 0 inside); the deepest axis gives the normal.
        int axis = -1;
        std::int64_t depth = 0, sign = 0;
        for (int d = 0; d < dim; ++d) {
          const std::int64_t below = s.layers - i[std::size_t(d)];
          const std::int64_t above = i[std::size_t(d)] - (cells[std::size_t(d)] - 1 - s.layers);
          if (below > depth) axis = d, depth = below, sign = +1;
          if (above > depth) axis = d, depth = above, sign = -1;
        }
        if (axis < 0) continue;
        for (int d = 0; d < dim; ++d) {
          points.push_back(float(origin[std::size_t(d)] + (double(i[std::size_t(d)]) + 0.5) * s.spacing));
          normals.push_back(d == axis ? float(sign) : 0.0f);
        }
      }
}

std::vector<float> estimate_normals(const std::vector<float>& points, int dim, double sigma) {
  if (!(sigma > 0)) throw std::invalid_argument("normal estimation: sigma must be > 0");
  const std::size_t n = points.size() / std::size_t(dim);
  const double cell = 3 * sigma;  // the kernel's cut-off: e^-9 of the centre weight
  // Hash grid of cut-off-sized cells: neighbours lie in the 3^dim cells around a point's own.
  const auto key = [&](const std::array<std::int64_t, 3>& c) {
    return (c[0] * 73856093) ^ (c[1] * 19349663) ^ (c[2] * 83492791);
  };
  const auto cell_of = [&](std::size_t p) {
    std::array<std::int64_t, 3> c{0, 0, 0};
    for (int d = 0; d < dim; ++d) c[std::size_t(d)] = std::int64_t(std::floor(points[p * dim + d] / cell));
    return c;
  };
  std::unordered_multimap<std::int64_t, std::size_t> grid;
  grid.reserve(n);
  for (std::size_t p = 0; p < n; ++p) grid.emplace(key(cell_of(p)), p);
  std::vector<float> normals(points.size(), 0.0f);
  const int reach[3] = {1, dim > 1 ? 1 : 0, dim > 2 ? 1 : 0};
  for (std::size_t p = 0; p < n; ++p) {
    const auto c = cell_of(p);
    double acc[3] = {0, 0, 0}, total = 0;
    for (std::int64_t dz = -reach[2]; dz <= reach[2]; ++dz)
      for (std::int64_t dy = -reach[1]; dy <= reach[1]; ++dy)
        for (std::int64_t dx = -reach[0]; dx <= reach[0]; ++dx) {
          const std::array<std::int64_t, 3> nc{c[0] + dx, c[1] + dy, c[2] + dz};
          const auto range = grid.equal_range(key(nc));
          for (auto it = range.first; it != range.second; ++it) {
            const std::size_t q = it->second;
            if (q == p || cell_of(q) != nc) continue;  // a hash collision, not a neighbour cell
            double d[3] = {0, 0, 0}, r2 = 0;
            for (int k = 0; k < dim; ++k) {
              d[k] = double(points[q * dim + k]) - points[p * dim + k];
              r2 += d[k] * d[k];
            }
            if (r2 > cell * cell) continue;
            const double w = std::exp(-r2 / (sigma * sigma));
            for (int k = 0; k < dim; ++k) acc[k] -= d[k] * w;
            total += std::sqrt(r2) * w;
          }
        }
    double len = 0;
    for (int k = 0; k < dim; ++k) len += acc[k] * acc[k];
    len = std::sqrt(len);
    if (len <= 1e-3 * total || len == 0) continue;  // contributions cancel: no preferred direction
    for (int k = 0; k < dim; ++k) normals[p * dim + k] = float(acc[k] / len);
  }
  return normals;
}

}  // namespace dmcf::data
