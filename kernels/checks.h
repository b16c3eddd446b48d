// Argument validation of the dmcf operators, shared by every backend. Each failure is a c10::Error whose
// message names the operator, the argument, what was expected and what was given.
#pragma once

#include <ATen/core/Tensor.h>

#include <array>
#include <cstdint>

#include "impl/filter_coordinates.h"

namespace dmcf {

impl::Mapping parse_mapping(const char* op, c10::string_view name);
impl::Interpolation parse_interpolation(const char* op, c10::string_view name);

// Whether a check reads the values of neighbour indices and corner cells (one pass over each) or leaves them
// to the kernel: the CPU forward of cconv with given corners checks them block by block right before its fill
// reads them (cpu::apply throws cpu::ValuesOutOfRange; the adapter then checks with Values::Read, which names
// the bad argument).
enum class Values { Read, LeftToKernel };

// Sizes every convolution check derives.
struct ConvSizes {
  int64_t num_out, num_inp, num_edges, cin, cout;
};

// dmcf::cconv and its backward (grad_output, when defined, must be [num_out, cout]).
ConvSizes check_cconv(const char* op, const at::Tensor& filters, const at::Tensor& out_positions,
                      const at::Tensor& extents, const at::Tensor& offset, const at::Tensor& inp_positions,
                      const at::Tensor& inp_features, const at::Tensor& inp_importance,
                      const at::Tensor& neighbors_index, const at::Tensor& neighbors_importance,
                      const at::Tensor& neighbors_row_splits, const at::Tensor& grad_output = {},
                      Values values = Values::Read);

// dmcf::conv_corners: kernel_size [D, H, W] >= 1 and the positions, extents, offset, importances and lists
// as dmcf::cconv checks them, sharing out_positions' floating dtype and device. Returns the number of edges.
int64_t check_conv_corners(const char* op, c10::ArrayRef<int64_t> kernel_size, const at::Tensor& out_positions,
                           const at::Tensor& extents, const at::Tensor& offset, const at::Tensor& inp_positions,
                           const at::Tensor& inp_importance, const at::Tensor& neighbors_index,
                           const at::Tensor& neighbors_importance, const at::Tensor& neighbors_row_splits);

// Corners given to cconv or its backward: both or neither; cells int32 and weights of the filters' dtype, both
// [num_edges, per_edge] on the filters' device.
void check_given_corners(const char* op, const c10::optional<at::Tensor>& cells,
                         const c10::optional<at::Tensor>& weights, const at::Tensor& filters, int64_t num_edges,
                         int per_edge, Values values = Values::Read);

// dmcf::ascc and its backward.
ConvSizes check_ascc(const char* op, const at::Tensor& filters, const at::Tensor& positions,
                     const at::Tensor& extents, const at::Tensor& features, const at::Tensor& neighbors_index,
                     const at::Tensor& neighbors_importance, const at::Tensor& neighbors_row_splits,
                     const at::Tensor& grad_output = {});

// dmcf::radius_search: points [N, 3] (N < 2^31: int32 indices), queries [M, 3], same floating dtype and
// device; radius > 0.
void check_radius_search(const char* op, const at::Tensor& points, const at::Tensor& queries, double radius);

// dmcf::transpose_neighbors: CSR lists (index int32 or int64 with values in [0, num_points), splits int64 from
// 0 to E, non-decreasing) on one device. Returns the number of query points (rows).
int64_t check_transpose_neighbors(const char* op, const at::Tensor& neighbors_index,
                                  const at::Tensor& neighbors_row_splits, int64_t num_points);

// dmcf::query_points: positions [N, 3] floating, 3 voxel sizes >= 0 (one > 0), stride >= 1. Returns the
// voxel size times the stride.
std::array<double, 3> check_query_points(const char* op, const at::Tensor& positions,
                                         c10::ArrayRef<double> voxel_size, int64_t stride);

}  // namespace dmcf
