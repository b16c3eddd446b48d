#include "modules/continuous_conv.h"

#include <torch/nn/init.h>

#include <c10/core/InferenceMode.h>

#include <map>
#include <mutex>
#include <stdexcept>
#include <tuple>
#include <vector>

#include "dmcf/ops.h"

namespace dmcf {
namespace {

void check_kernel_size(const char* layer, const std::vector<int64_t>& k) {
  if (k.size() != 3 || k[0] < 1 || k[1] < 1 || k[2] < 1)
    throw std::invalid_argument(std::string(layer) + ": kernel_size: expected 3 positive sizes [D, H, W]");
}

// A tensor of `shape` filled with `value`, of like's dtype and device: the constant inputs of the operator
// calls (the extents, no offset, no input importance), made once and kept for the process. Three fresh ones
// per call were 9 allocating ATen calls around each of a DMCF step's ~60 convolution and corner calls. Never
// freed: a static tensor destroyed at exit could outlive LibTorch's allocators. Made outside inference mode,
// so that a later training step may save them for backward.
const at::Tensor& constant(const at::Tensor& like, std::vector<int64_t> shape, double value) {
  using Key = std::tuple<int, int, int, std::vector<int64_t>, double>;
  static std::mutex mutex;
  static auto* cache = new std::map<Key, at::Tensor>();
  const Key key{static_cast<int>(like.scalar_type()), static_cast<int>(like.device().type()), like.device().index(),
                shape, value};
  const std::lock_guard<std::mutex> lock(mutex);
  auto it = cache->find(key);
  if (it == cache->end()) {
    const c10::InferenceMode normal_tensors(false);
    it = cache->emplace(key, at::full(shape, value, like.options().requires_grad(false))).first;
  }
  return it->second;
}

const at::Tensor& extent_of(double radius, const at::Tensor& like) { return constant(like, {1, 1}, 2 * radius); }
const at::Tensor& no_offset(const at::Tensor& like) { return constant(like, {3}, 0); }
const at::Tensor& none_like(const at::Tensor& like) { return constant(like, {0}, 0); }

// dmcf::cconv of `kernel` over `neighbors` with the settings o (no offset, no input importance).
at::Tensor cconv_over(const at::Tensor& kernel, const ContinuousConvOptions& o, const at::Tensor& inp_features,
                      const at::Tensor& inp_positions, const at::Tensor& out_positions, const NeighborList& neighbors) {
  return ops::cconv(kernel, out_positions, extent_of(o.radius(), kernel), no_offset(kernel), inp_positions,
                    inp_features, none_like(kernel), neighbors.index, neighbors.importance, neighbors.row_splits,
                    o.align_corners(), o.coordinate_mapping(), o.normalize(), o.interpolation(),
                    {neighbors.corner_cells, neighbors.corner_weights});
}

}  // namespace

ContinuousConvImpl::ContinuousConvImpl(ContinuousConvOptions options_) : options(std::move(options_)) {
  check_kernel_size("ContinuousConv", options.kernel_size());
  window_ = parse_window(options.window());
  reset();
}

void ContinuousConvImpl::reset() {
  const auto& k = options.kernel_size();
  kernel = register_parameter(
      "kernel", torch::empty({k[0], k[1], k[2], options.in_channels(), options.out_channels()}));
  torch::nn::init::uniform_(kernel, -0.05, 0.05);
  if (options.bias())
    bias = register_parameter("bias", torch::zeros({options.out_channels()}));
  else
    bias = at::Tensor();
}

NeighborList ContinuousConvImpl::neighbors(const at::Tensor& inp_positions, const at::Tensor& out_positions) const {
  return find_neighbors(inp_positions, out_positions, options.radius(), window_, options.ignore_query_points());
}

void ContinuousConvImpl::add_corners(NeighborList& list, const at::Tensor& inp_positions,
                                     const at::Tensor& out_positions) const {
  if (!out_positions.is_cpu()) return;
  const auto c = ops::conv_corners(options.kernel_size(), out_positions, extent_of(options.radius(), out_positions),
                                   no_offset(out_positions), inp_positions, none_like(out_positions), list.index,
                                   list.importance, list.row_splits, options.align_corners(),
                                   options.coordinate_mapping(), options.normalize(), options.interpolation());
  list.corner_cells = c.cells;
  list.corner_weights = c.weights;
}

at::Tensor ContinuousConvImpl::forward(const at::Tensor& inp_features, const at::Tensor& inp_positions,
                                       const at::Tensor& out_positions, const NeighborList* neighbors) {
  const at::Tensor out = convolve(inp_features, inp_positions, out_positions, neighbors);
  return bias.defined() ? out + bias : out;
}

at::Tensor ContinuousConvImpl::convolve(const at::Tensor& inp_features, const at::Tensor& inp_positions,
                                        const at::Tensor& out_positions, const NeighborList* neighbors) {
  NeighborList own;
  if (!neighbors) {
    own = this->neighbors(inp_positions, out_positions);
    neighbors = &own;
  }
  return cconv_over(kernel, options, inp_features, inp_positions, out_positions, *neighbors);
}

at::Tensor forward_parts(const ContinuousConvImpl& a, const ContinuousConvImpl& b, const at::Tensor& a_features,
                         const at::Tensor& b_features, const at::Tensor& inp_positions,
                         const at::Tensor& out_positions, const NeighborList& list) {
  const ContinuousConvOptions &x = a.options, &y = b.options;
  if (x.kernel_size() != y.kernel_size() || x.radius() != y.radius() || x.window() != y.window() ||
      x.coordinate_mapping() != y.coordinate_mapping() || x.interpolation() != y.interpolation() ||
      x.align_corners() != y.align_corners() || x.normalize() || y.normalize())
    throw std::invalid_argument("forward_parts: expected two layers with the same settings and no normalisation");
  const int64_t ca = x.in_channels(), cb = y.in_channels(), oa = x.out_channels(), ob = y.out_channels();
  const auto& k = x.kernel_size();
  const auto zeros = [&](int64_t rows, int64_t cols) {
    return at::zeros({k[0], k[1], k[2], rows, cols}, a.kernel.options());
  };
  // [D, H, W, ca + cb, oa + ob]: a's kernel top left, b's bottom right.
  const at::Tensor kernel =
      at::cat({at::cat({a.kernel, zeros(ca, ob)}, 4), at::cat({zeros(cb, oa), b.kernel}, 4)}, 3);
  const auto fopts = a_features.options().requires_grad(false);
  const at::Tensor features = at::cat({at::cat({a_features, at::zeros({a_features.size(0), cb}, fopts)}, 1),
                                       at::cat({at::zeros({b_features.size(0), ca}, fopts), b_features}, 1)},
                                      0);
  const at::Tensor out = cconv_over(kernel, x, features, inp_positions, out_positions, list);
  if (!a.bias.defined() && !b.bias.defined()) return out;
  const auto bias_of = [&](const at::Tensor& bias, int64_t n) {
    return bias.defined() ? bias : at::zeros({n}, a.kernel.options().requires_grad(false));
  };
  return out + at::cat({bias_of(a.bias, oa), bias_of(b.bias, ob)});
}

at::Tensor antisymmetric_kernel(const at::Tensor& half) {
  return at::cat({-at::flip(half, {0, 1, 2}), half}, 1);
}

AntisymmetricConvImpl::AntisymmetricConvImpl(AntisymmetricConvOptions options_) : options(std::move(options_)) {
  check_kernel_size("AntisymmetricConv", options.kernel_size());
  if (options.kernel_size()[1] % 2 != 0)
    throw std::invalid_argument("AntisymmetricConv: kernel_size: expected an even H (the mirrored axis y), got " +
                                std::to_string(options.kernel_size()[1]));
  window_ = parse_window(options.window());
  reset();
}

void AntisymmetricConvImpl::reset() {
  const auto& k = options.kernel_size();
  half_kernel = register_parameter(
      "half_kernel", torch::empty({k[0], k[1] / 2, k[2], options.in_channels(), options.out_channels()}));
  torch::nn::init::uniform_(half_kernel, -0.05, 0.05);
}

at::Tensor AntisymmetricConvImpl::full_kernel() const { return antisymmetric_kernel(half_kernel); }

NeighborList AntisymmetricConvImpl::neighbors(const at::Tensor& positions, const NeighborList* with_self) const {
  if (with_self) return without_coincident(*with_self, options.radius(), window_);
  return find_neighbors(positions, positions, options.radius(), window_, /*ignore_query_points=*/true);
}

at::Tensor AntisymmetricConvImpl::forward(const at::Tensor& features, const at::Tensor& positions,
                                          const NeighborList* neighbors) {
  NeighborList own;
  if (!neighbors) {
    own = this->neighbors(positions);
    neighbors = &own;
  }
  return ops::ascc(full_kernel(), positions, extent_of(options.radius(), half_kernel), features, neighbors->index,
                   neighbors->importance, neighbors->row_splits, options.align_corners(),
                   options.coordinate_mapping(), options.interpolation());
}

}  // namespace dmcf
