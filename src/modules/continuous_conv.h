// torch::nn modules around the dmcf operators: the continuous convolution (Ummenhofer et al.) and the
// antisymmetric continuous convolution of DMCF.
#pragma once

#include <torch/arg.h>
#include <torch/nn/cloneable.h>
#include <torch/nn/pimpl.h>

#include <string>
#include <vector>

#include "modules/neighbors.h"

namespace dmcf {

// Defaults follow Open3D's ContinuousConv layer so code written for it keeps its meaning.
struct ContinuousConvOptions {
  ContinuousConvOptions(int64_t in_channels, int64_t out_channels, std::vector<int64_t> kernel_size, double radius)
      : in_channels_(in_channels), out_channels_(out_channels), kernel_size_(std::move(kernel_size)), radius_(radius) {}
  TORCH_ARG(int64_t, in_channels);
  TORCH_ARG(int64_t, out_channels);
  TORCH_ARG(std::vector<int64_t>, kernel_size);  // [D, H, W]: cells along z, y, x
  TORCH_ARG(double, radius);                     // search radius; the filter extent is 2 * radius
  TORCH_ARG(std::string, window) = "none";
  TORCH_ARG(std::string, coordinate_mapping) = "ball_to_cube_radial";
  TORCH_ARG(std::string, interpolation) = "linear";
  TORCH_ARG(bool, align_corners) = true;
  TORCH_ARG(bool, normalize) = false;
  TORCH_ARG(bool, bias) = true;
  TORCH_ARG(bool, ignore_query_points) = false;
};

class ContinuousConvImpl : public torch::nn::Cloneable<ContinuousConvImpl> {
 public:
  explicit ContinuousConvImpl(ContinuousConvOptions options);
  void reset() override;

  // The neighbour list this layer would search for (to share it between layers with the same radius).
  NeighborList neighbors(const at::Tensor& inp_positions, const at::Tensor& out_positions) const;

  // Computes the interpolation corners of `list` for this layer once, so that the layers reading the list
  // skip that step; they must share this layer's kernel size, radius, mapping, interpolation, alignment and
  // normalisation. CPU only: on a GPU the convolution computes its own as it goes (a no-op there).
  void add_corners(NeighborList& list, const at::Tensor& inp_positions, const at::Tensor& out_positions) const;

  // out[o] = sum over inputs within the radius of out_positions[o] (+ bias). Pass `neighbors` to reuse a
  // list made by neighbors() or find_neighbors() with this layer's radius and window.
  at::Tensor forward(const at::Tensor& inp_features, const at::Tensor& inp_positions, const at::Tensor& out_positions,
                     const NeighborList* neighbors = nullptr);
  // forward() without the bias (for callers that sum several layers and add their biases once).
  at::Tensor convolve(const at::Tensor& inp_features, const at::Tensor& inp_positions,
                      const at::Tensor& out_positions, const NeighborList* neighbors = nullptr);

  ContinuousConvOptions options;
  at::Tensor kernel;  // [D, H, W, Cin, Cout]
  at::Tensor bias;    // [Cout] or undefined

 private:
  Window window_;
};
TORCH_MODULE(ContinuousConv);

// cat({a(a_features), b(b_features)}, 1) for two layers with the same settings onto the same points, whose
// sources are the two parts of one point set (a's first): one convolution over `list` (that point set ->
// out_positions, the layers' radius and window) with the kernels side by side, each reading only its own
// part's channels. Without normalisation (it would mix the parts' importances).
at::Tensor forward_parts(const ContinuousConvImpl& a, const ContinuousConvImpl& b, const at::Tensor& a_features,
                         const at::Tensor& b_features, const at::Tensor& inp_positions,
                         const at::Tensor& out_positions, const NeighborList& list);

// The ASCC layer (cconv.md 4): the parameter is half a kernel [D, H/2, W, Cin, Cout] (mirror axis y); the
// full kernel concat(-flip_zyx(half), half) makes every pair term antisymmetric, so outputs sum to zero.
struct AntisymmetricConvOptions {
  AntisymmetricConvOptions(int64_t in_channels, int64_t out_channels, std::vector<int64_t> kernel_size, double radius)
      : in_channels_(in_channels), out_channels_(out_channels), kernel_size_(std::move(kernel_size)), radius_(radius) {}
  TORCH_ARG(int64_t, in_channels);
  TORCH_ARG(int64_t, out_channels);
  TORCH_ARG(std::vector<int64_t>, kernel_size);  // full kernel [D, H, W]; H must be even
  TORCH_ARG(double, radius);
  TORCH_ARG(std::string, window) = "peak";
  TORCH_ARG(std::string, coordinate_mapping) = "ball_to_cube_volume_preserving";
  TORCH_ARG(std::string, interpolation) = "linear";
  TORCH_ARG(bool, align_corners) = true;
};

class AntisymmetricConvImpl : public torch::nn::Cloneable<AntisymmetricConvImpl> {
 public:
  explicit AntisymmetricConvImpl(AntisymmetricConvOptions options);
  void reset() override;

  // The full kernel, built differentiably from the half kernel.
  at::Tensor full_kernel() const;

  // Neighbours of each point among the same points, the point itself excluded; filtered from `with_self`
  // when given (positions -> positions within this layer's radius, itself included) instead of searched.
  NeighborList neighbors(const at::Tensor& positions, const NeighborList* with_self = nullptr) const;

  at::Tensor forward(const at::Tensor& features, const at::Tensor& positions, const NeighborList* neighbors = nullptr);

  AntisymmetricConvOptions options;
  at::Tensor half_kernel;  // [D, H/2, W, Cin, Cout]

 private:
  Window window_;
};
TORCH_MODULE(AntisymmetricConv);

// concat(-flip_zyx(half), half) along y: K[D-1-z, H-1-y, W-1-x] = -K[z, y, x].
at::Tensor antisymmetric_kernel(const at::Tensor& half);

}  // namespace dmcf
