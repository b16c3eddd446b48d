// C++ entry points of the dmcf operators (libdmcf_ops.so). Each call goes through the dispatcher, so it
// picks the CPU or CUDA kernel and records autograd exactly as torch.ops.dmcf.* does from Python.
// Semantics: shared/reference/cconv.md. This header keeps torch/torch.h out of its includers.
#pragma once

#include <ATen/core/Tensor.h>

#include <string>
#include <tuple>
#include <vector>

namespace dmcf::ops {

// The interpolation corners of a convolution's edges: cells [E, C] int32 (kernel cell of each corner) and
// weights [E, C] (every scale folded in), C corners per edge (2 per axis of size > 1; 1 for nearest). Both
// undefined: cconv computes them itself.
struct Corners {
  at::Tensor cells, weights;
};

// Continuous convolution with Open3D's continuous_conv argument order and semantics. corners: those of
// conv_corners for the same arguments, a shortcut that leaves the result unchanged (CUDA computes its own).
at::Tensor cconv(const at::Tensor& filters, const at::Tensor& out_positions, const at::Tensor& extents,
                 const at::Tensor& offset, const at::Tensor& inp_positions, const at::Tensor& inp_features,
                 const at::Tensor& inp_importance, const at::Tensor& neighbors_index,
                 const at::Tensor& neighbors_importance, const at::Tensor& neighbors_row_splits,
                 bool align_corners = false, const std::string& coordinate_mapping = "ball_to_cube_radial",
                 bool normalize = false, const std::string& interpolation = "linear", const Corners& corners = {});

// The corners cconv uses for filters of kernel_size [D, H, W] (CPU tensors only).
Corners conv_corners(const std::vector<int64_t>& kernel_size, const at::Tensor& out_positions,
                     const at::Tensor& extents, const at::Tensor& offset, const at::Tensor& inp_positions,
                     const at::Tensor& inp_importance, const at::Tensor& neighbors_index,
                     const at::Tensor& neighbors_importance, const at::Tensor& neighbors_row_splits,
                     bool align_corners = false, const std::string& coordinate_mapping = "ball_to_cube_radial",
                     bool normalize = false, const std::string& interpolation = "linear");

// Antisymmetric continuous convolution: out_i = sum_j a_ij K(x_j - x_i)^T (f_i + f_j), fused.
at::Tensor ascc(const at::Tensor& filters, const at::Tensor& positions, const at::Tensor& extents,
                const at::Tensor& features, const at::Tensor& neighbors_index,
                const at::Tensor& neighbors_importance, const at::Tensor& neighbors_row_splits,
                bool align_corners = true, const std::string& coordinate_mapping = "ball_to_cube_volume_preserving",
                const std::string& interpolation = "linear");

// The gradient kernels that autograd calls: (d inp_features, d filters); a gradient not asked for is undefined.
std::tuple<at::Tensor, at::Tensor> cconv_backward(
    const at::Tensor& grad_output, const at::Tensor& filters, const at::Tensor& out_positions,
    const at::Tensor& extents, const at::Tensor& offset, const at::Tensor& inp_positions,
    const at::Tensor& inp_features, const at::Tensor& inp_importance, const at::Tensor& neighbors_index,
    const at::Tensor& neighbors_importance, const at::Tensor& neighbors_row_splits, bool align_corners,
    const std::string& coordinate_mapping, bool normalize, const std::string& interpolation,
    bool need_features_grad, bool need_filters_grad, const Corners& corners = {});
std::tuple<at::Tensor, at::Tensor> ascc_backward(
    const at::Tensor& grad_output, const at::Tensor& filters, const at::Tensor& positions, const at::Tensor& extents,
    const at::Tensor& features, const at::Tensor& neighbors_index, const at::Tensor& neighbors_importance,
    const at::Tensor& neighbors_row_splits, bool align_corners, const std::string& coordinate_mapping,
    const std::string& interpolation, bool need_features_grad, bool need_filters_grad);

// Fixed-radius neighbour lists in CSR form; rows sorted by point index.
struct Neighbors {
  at::Tensor index;       // [E] int32
  at::Tensor row_splits;  // [num_queries + 1] int64
  at::Tensor distances;   // [E] squared distances (empty unless requested)
};
Neighbors radius_search(const at::Tensor& points, const at::Tensor& queries, double radius,
                        bool ignore_query_point = false, bool return_distances = true);

// The lists radius_search returns with points and queries swapped (same radius): for each of the num_points
// points, the queries that list it, ascending; edge_of [E] int64: the input edge of each transposed edge, so
// that per-edge values follow by index_select (radius_search's distances exactly). CPU tensors only.
struct TransposedNeighbors {
  at::Tensor index;       // [E], the dtype of neighbors_index
  at::Tensor row_splits;  // [num_points + 1] int64
  at::Tensor edge_of;     // [E] int64
};
TransposedNeighbors transpose_neighbors(const at::Tensor& neighbors_index, const at::Tensor& neighbors_row_splits,
                                        int64_t num_points);

// Voxel-lattice query points of one scale (cconv.md 5).
at::Tensor query_points(const at::Tensor& positions, const std::vector<double>& voxel_size, int64_t stride);

// The precision of the CPU convolutions' dense forward products, process-wide: "float32" (default) or
// "bfloat16" (inference on CPUs with AVX512-BF16: products ~2e-3 relative off; throws where the build lacks it).
void set_matmul_precision(const std::string& precision);
std::string matmul_precision();

// Whether this library was built with the CUDA kernels (DMCF_WITH_CUDA): CUDA tensors need them.
bool cuda_kernels_registered();

}  // namespace dmcf::ops
