// The one place that declares the dmcf operator schemas. Backends register kernels for them in
// kernels/cpu, kernels/cuda and kernels/autograd. Saved TorchScript files name these schemas: keep them stable.
#include <ATen/core/dispatch/Dispatcher.h>
#include <torch/library.h>

#include "dmcf/ops.h"

TORCH_LIBRARY(dmcf, m) {
  m.def(
      "cconv(Tensor filters, Tensor out_positions, Tensor extents, Tensor offset, Tensor inp_positions, "
      "Tensor inp_features, Tensor inp_importance, Tensor neighbors_index, Tensor neighbors_importance, "
      "Tensor neighbors_row_splits, bool align_corners=False, str coordinate_mapping=\"ball_to_cube_radial\", "
      "bool normalize=False, str interpolation=\"linear\", Tensor? corner_cells=None, "
      "Tensor? corner_weights=None) -> Tensor");
  m.def(
      "cconv_backward(Tensor grad_output, Tensor filters, Tensor out_positions, Tensor extents, Tensor offset, "
      "Tensor inp_positions, Tensor inp_features, Tensor inp_importance, Tensor neighbors_index, "
      "Tensor neighbors_importance, Tensor neighbors_row_splits, bool align_corners, str coordinate_mapping, "
      "bool normalize, str interpolation, bool need_features_grad, bool need_filters_grad, "
      "Tensor? corner_cells=None, Tensor? corner_weights=None) -> (Tensor, Tensor)");
  // The interpolation corners cconv computes from everything but the filters and features; convolutions
  // that share them (DMCF: every layer between the same two scales) pass them to cconv instead.
  m.def(
      "conv_corners(int[] kernel_size, Tensor out_positions, Tensor extents, Tensor offset, Tensor inp_positions, "
      "Tensor inp_importance, Tensor neighbors_index, Tensor neighbors_importance, Tensor neighbors_row_splits, "
      "bool align_corners=False, str coordinate_mapping=\"ball_to_cube_radial\", bool normalize=False, "
      "str interpolation=\"linear\") -> (Tensor, Tensor)");
  m.def(
      "ascc(Tensor filters, Tensor positions, Tensor extents, Tensor features, Tensor neighbors_index, "
      "Tensor neighbors_importance, Tensor neighbors_row_splits, bool align_corners=True, "
      "str coordinate_mapping=\"ball_to_cube_volume_preserving\", str interpolation=\"linear\") -> Tensor");
  m.def(
      "ascc_backward(Tensor grad_output, Tensor filters, Tensor positions, Tensor extents, Tensor features, "
      "Tensor neighbors_index, Tensor neighbors_importance, Tensor neighbors_row_splits, bool align_corners, "
      "str coordinate_mapping, str interpolation, bool need_features_grad, bool need_filters_grad) -> "
      "(Tensor, Tensor)");
  m.def(
      "radius_search(Tensor points, Tensor queries, float radius, bool ignore_query_point=False, "
      "bool return_distances=True) -> (Tensor, Tensor, Tensor)");
  // The lists of the opposite search direction (points and queries swapped, same radius): the same edges
  // regrouped by point, rows ascending, and for each the edge of the input lists it is (CPU only).
  m.def(
      "transpose_neighbors(Tensor neighbors_index, Tensor neighbors_row_splits, int num_points) -> "
      "(Tensor, Tensor, Tensor)");
  m.def("query_points(Tensor positions, float[] voxel_size, int stride) -> Tensor");
  // The precision of the CPU convolutions' dense forward products, for the whole process: "float32" (the
  // default) or "bfloat16" (inputs rounded to bfloat16, sums in float; CPUs with AVX512-BF16 only).
  m.def("set_matmul_precision(str precision) -> ()");
  m.def("matmul_precision() -> str");
}

namespace dmcf::ops {

namespace {
template <typename Signature>
c10::TypedOperatorHandle<Signature> op(const char* name) {
  return c10::Dispatcher::singleton().findSchemaOrThrow(name, "").typed<Signature>();
}

c10::optional<at::Tensor> optional(const at::Tensor& t) {
  return t.defined() ? c10::optional<at::Tensor>(t) : c10::nullopt;
}
}  // namespace

at::Tensor cconv(const at::Tensor& filters, const at::Tensor& out_positions, const at::Tensor& extents,
                 const at::Tensor& offset, const at::Tensor& inp_positions, const at::Tensor& inp_features,
                 const at::Tensor& inp_importance, const at::Tensor& neighbors_index,
                 const at::Tensor& neighbors_importance, const at::Tensor& neighbors_row_splits, bool align_corners,
                 const std::string& coordinate_mapping, bool normalize, const std::string& interpolation,
                 const Corners& corners) {
  static auto handle = op<at::Tensor(const at::Tensor&, const at::Tensor&, const at::Tensor&, const at::Tensor&,
                                     const at::Tensor&, const at::Tensor&, const at::Tensor&, const at::Tensor&,
                                     const at::Tensor&, const at::Tensor&, bool, c10::string_view, bool,
                                     c10::string_view, const c10::optional<at::Tensor>&,
                                     const c10::optional<at::Tensor>&)>("dmcf::cconv");
  return handle.call(filters, out_positions, extents, offset, inp_positions, inp_features, inp_importance,
                     neighbors_index, neighbors_importance, neighbors_row_splits, align_corners, coordinate_mapping,
                     normalize, interpolation, optional(corners.cells), optional(corners.weights));
}

Corners conv_corners(const std::vector<int64_t>& kernel_size, const at::Tensor& out_positions,
                     const at::Tensor& extents, const at::Tensor& offset, const at::Tensor& inp_positions,
                     const at::Tensor& inp_importance, const at::Tensor& neighbors_index,
                     const at::Tensor& neighbors_importance, const at::Tensor& neighbors_row_splits, bool align_corners,
                     const std::string& coordinate_mapping, bool normalize, const std::string& interpolation) {
  static auto handle = op<std::tuple<at::Tensor, at::Tensor>(
      c10::ArrayRef<int64_t>, const at::Tensor&, const at::Tensor&, const at::Tensor&, const at::Tensor&,
      const at::Tensor&, const at::Tensor&, const at::Tensor&, const at::Tensor&, bool, c10::string_view, bool,
      c10::string_view)>("dmcf::conv_corners");
  auto [cells, weights] = handle.call(kernel_size, out_positions, extents, offset, inp_positions, inp_importance,
                                      neighbors_index, neighbors_importance, neighbors_row_splits, align_corners,
                                      coordinate_mapping, normalize, interpolation);
  return {cells, weights};
}

at::Tensor ascc(const at::Tensor& filters, const at::Tensor& positions, const at::Tensor& extents,
                const at::Tensor& features, const at::Tensor& neighbors_index, const at::Tensor& neighbors_importance,
                const at::Tensor& neighbors_row_splits, bool align_corners, const std::string& coordinate_mapping,
                const std::string& interpolation) {
  static auto handle = op<at::Tensor(const at::Tensor&, const at::Tensor&, const at::Tensor&, const at::Tensor&,
                                     const at::Tensor&, const at::Tensor&, const at::Tensor&, bool, c10::string_view,
                                     c10::string_view)>("dmcf::ascc");
  return handle.call(filters, positions, extents, features, neighbors_index, neighbors_importance,
                     neighbors_row_splits, align_corners, coordinate_mapping, interpolation);
}

std::tuple<at::Tensor, at::Tensor> cconv_backward(
    const at::Tensor& grad_output, const at::Tensor& filters, const at::Tensor& out_positions,
    const at::Tensor& extents, const at::Tensor& offset, const at::Tensor& inp_positions,
    const at::Tensor& inp_features, const at::Tensor& inp_importance, const at::Tensor& neighbors_index,
    const at::Tensor& neighbors_importance, const at::Tensor& neighbors_row_splits, bool align_corners,
    const std::string& coordinate_mapping, bool normalize, const std::string& interpolation, bool need_features_grad,
    bool need_filters_grad, const Corners& corners) {
  static auto handle =
      op<std::tuple<at::Tensor, at::Tensor>(const at::Tensor&, const at::Tensor&, const at::Tensor&, const at::Tensor&,
                                            const at::Tensor&, const at::Tensor&, const at::Tensor&, const at::Tensor&,
                                            const at::Tensor&, const at::Tensor&, const at::Tensor&, bool,
                                            c10::string_view, bool, c10::string_view, bool, bool,
                                            const c10::optional<at::Tensor>&, const c10::optional<at::Tensor>&)>(
          "dmcf::cconv_backward");
  return handle.call(grad_output, filters, out_positions, extents, offset, inp_positions, inp_features, inp_importance,
                     neighbors_index, neighbors_importance, neighbors_row_splits, align_corners, coordinate_mapping,
                     normalize, interpolation, need_features_grad, need_filters_grad, optional(corners.cells),
                     optional(corners.weights));
}

std::tuple<at::Tensor, at::Tensor> ascc_backward(
    const at::Tensor& grad_output, const at::Tensor& filters, const at::Tensor& positions, const at::Tensor& extents,
    const at::Tensor& features, const at::Tensor& neighbors_index, const at::Tensor& neighbors_importance,
    const at::Tensor& neighbors_row_splits, bool align_corners, const std::string& coordinate_mapping,
    const std::string& interpolation, bool need_features_grad, bool need_filters_grad) {
  static auto handle =
      op<std::tuple<at::Tensor, at::Tensor>(const at::Tensor&, const at::Tensor&, const at::Tensor&, const at::Tensor&,
                                            const at::Tensor&, const at::Tensor&, const at::Tensor&, const at::Tensor&,
                                            bool, c10::string_view, c10::string_view, bool, bool)>(
          "dmcf::ascc_backward");
  return handle.call(grad_output, filters, positions, extents, features, neighbors_index, neighbors_importance,
                     neighbors_row_splits, align_corners, coordinate_mapping, interpolation, need_features_grad,
                     need_filters_grad);
}

Neighbors radius_search(const at::Tensor& points, const at::Tensor& queries, double radius, bool ignore_query_point,
                        bool return_distances) {
  static auto handle =
      op<std::tuple<at::Tensor, at::Tensor, at::Tensor>(const at::Tensor&, const at::Tensor&, double, bool, bool)>(
          "dmcf::radius_search");
  auto [index, splits, distances] = handle.call(points, queries, radius, ignore_query_point, return_distances);
  return {index, splits, distances};
}

TransposedNeighbors transpose_neighbors(const at::Tensor& neighbors_index, const at::Tensor& neighbors_row_splits,
                                        int64_t num_points) {
  static auto handle =
      op<std::tuple<at::Tensor, at::Tensor, at::Tensor>(const at::Tensor&, const at::Tensor&, int64_t)>(
          "dmcf::transpose_neighbors");
  auto [index, splits, edge_of] = handle.call(neighbors_index, neighbors_row_splits, num_points);
  return {index, splits, edge_of};
}

at::Tensor query_points(const at::Tensor& positions, const std::vector<double>& voxel_size, int64_t stride) {
  static auto handle = op<at::Tensor(const at::Tensor&, c10::ArrayRef<double>, int64_t)>("dmcf::query_points");
  return handle.call(positions, voxel_size, stride);
}

void set_matmul_precision(const std::string& precision) {
  static auto handle = op<void(c10::string_view)>("dmcf::set_matmul_precision");
  handle.call(precision);
}

std::string matmul_precision() {
  static auto handle = op<std::string()>("dmcf::matmul_precision");
  return handle.call();
}

bool cuda_kernels_registered() {
  static const bool registered =
      c10::Dispatcher::singleton().findSchemaOrThrow("dmcf::cconv", "").hasKernelForDispatchKey(c10::DispatchKey::CUDA);
  return registered;
}

}  // namespace dmcf::ops
