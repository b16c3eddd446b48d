// Small pieces every model builds from.
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/nn/modules/linear.h>

namespace dmcf {

// A Dense layer as the references (Keras defaults): Glorot-uniform weights, zero bias.
torch::nn::Linear glorot_dense(int64_t cin, int64_t cout);

// [..., dim] -> [..., 3] with zeros for the missing axes (2D runs as 3D with z = 0).
at::Tensor pad_to3(const at::Tensor& t);

}  // namespace dmcf
