// Naive LibTorch reference implementations of the dmcf operators, written from the formulas of
// shared/reference/cconv.md (not from the kernels). Used by the operator tests as the oracle and by the
// operator benchmark as the "naive composition" baseline.
//
// Everything here is a composition of ordinary ATen ops, so it runs on any device and ordinary autograd
// differentiates naive_cconv / naive_ascc w.r.t. filters and features. Like the real operators, no
// gradient flows to positions, extents, offset or the importances (they are detached).
#pragma once

#include <ATen/core/Tensor.h>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace dmcf::naive {

// Interpolation corners of the relative positions rel_pos [E, 3] (x_i - x_o) with per-edge extents
// ext [E, 3] on a kernel grid of size (D, H, W): cell [E, C] int64 (k = z*H*W + y*W + x, x fastest) and
// weight [E, C] in rel_pos' dtype. C = 1 for nearest_neighbor, else 8: two corners on every axis, a size-1
// axis included (both on cell 0 or outside the grid). offset is (x, y, z) in voxel units, used only when
// align_corners is false.
struct Corners {
  at::Tensor cell;
  at::Tensor weight;
};
Corners filter_corners(const at::Tensor& rel_pos, const at::Tensor& ext, std::array<int64_t, 3> kernel_dhw,
                       bool align_corners, const at::Tensor& offset, const std::string& mapping,
                       const std::string& interpolation);

// The mapping of cconv.md 1.1: rel_pos [E, 3] and ext [E, 3] -> u [E, 3] in [-0.5, 0.5]^3.
at::Tensor map_to_unit_cube(const at::Tensor& rel_pos, const at::Tensor& ext, const std::string& mapping);

// Continuous grid coordinates c [E, 3] (x, y, z) of cconv.md 1.2 for mapped positions u [E, 3], on every
// axis (size 1 too). Tests use it to keep nearest-neighbour rounding away from ties.
at::Tensor grid_coordinates(const at::Tensor& u, std::array<int64_t, 3> kernel_dhw, bool align_corners,
                            const at::Tensor& offset);

// extents [1,1], [1,3], [N,1] or [N,3] -> [N, 3].
at::Tensor expand_extents(const at::Tensor& extents, int64_t n);

// Output index of every edge of a CSR neighbour list: [E] int64.
at::Tensor edge_rows(const at::Tensor& neighbors_row_splits);

// cconv.md section 1, as an im2col matrix [No, K*Cin] filled with index_add and one mm with the filters
// viewed as [K*Cin, Cout]. Empty inp_importance / neighbors_importance mean all ones; neighbors_index may be
// int32 or int64.
at::Tensor naive_cconv(const at::Tensor& filters, const at::Tensor& out_positions, const at::Tensor& extents,
                       const at::Tensor& offset, const at::Tensor& inp_positions, const at::Tensor& inp_features,
                       const at::Tensor& inp_importance, const at::Tensor& neighbors_index,
                       const at::Tensor& neighbors_importance, const at::Tensor& neighbors_row_splits,
                       bool align_corners, const std::string& mapping, bool normalize,
                       const std::string& interpolation);

// cconv.md section 4: out_i = sum_n a_n K(x_j - x_i)^T (f_i + f_j), j = neighbors_index[n], over the given
// lists (P_D = P_Q = positions); no normalisation, offset 0.
at::Tensor naive_ascc(const at::Tensor& filters, const at::Tensor& positions, const at::Tensor& extents,
                      const at::Tensor& features, const at::Tensor& neighbors_index,
                      const at::Tensor& neighbors_importance, const at::Tensor& neighbors_row_splits,
                      bool align_corners, const std::string& mapping, const std::string& interpolation);

// Brute-force fixed-radius search (cconv.md 3): |x_j - q|^2 <= radius^2, rows sorted by j; with
// ignore_query_point, inputs whose coordinates equal the query exactly are dropped.
struct Neighbors {
  at::Tensor index;       // [E] int64
  at::Tensor row_splits;  // [Nq + 1] int64
  at::Tensor distances;   // [E] squared distances, dtype of points
};
Neighbors naive_radius_search(const at::Tensor& points, const at::Tensor& queries, double radius,
                              bool ignore_query_point);

// cconv.md 5: lattice query points of one scale (stride > 1), rows in lexicographic order of the cell
// index (z, y, x). An axis with voxel size 0 is not gridded: its coordinate is the mean.
at::Tensor naive_query_points(const at::Tensor& positions, const std::vector<double>& voxel_size, int64_t stride);

// The full antisymmetric ASCC kernel from a half kernel [D, H/2, W, Cin, Cout] (mirror axis y):
// cat([-flip(half, {z, y, x}), half], y) -> [D, H, W, Cin, Cout].
at::Tensor full_kernel_from_half(const at::Tensor& half);

// Window functions of q = d^2 / h^2 (cconv.md 2).
at::Tensor window_poly6(const at::Tensor& q);
at::Tensor window_peak(const at::Tensor& q);

}  // namespace dmcf::naive
