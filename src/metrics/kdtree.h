// A nanoflann KD-tree over a point set copied to double precision, dim 2 or 3 (nearest neighbour and
// fixed-radius queries for chamfer and the density).
#pragma once

#include <nanoflann.hpp>

#include <cstddef>
#include <vector>

namespace dmcf::metrics::detail {

struct PointCloud {
  std::vector<double> x;  // [n, dim]
  int dim = 0;
  size_t kdtree_get_point_count() const { return x.size() / size_t(dim); }
  double kdtree_get_pt(size_t i, size_t d) const { return x[i * size_t(dim) + d]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

using KDTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, PointCloud>, PointCloud, -1,
                                                   size_t>;

// Appends the points of a view to a cloud in double precision.
inline void append(PointCloud& cloud, const float* data, int64_t n, int dim) {
  cloud.dim = dim;
  cloud.x.insert(cloud.x.end(), data, data + n * dim);
}

}  // namespace dmcf::metrics::detail
