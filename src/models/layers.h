// Small pieces every model builds from.
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/nn/modules/linear.h>

namespace dmcf {

// A Dense layer as the references (Keras defaults): Glorot-uniform weights, zero bias.
torch::nn::Linear glorot_dense(int64_t cin, int64_t cout);

// out += x weight^T (weight [cout, cin], a Linear's). Without gradients, a CPU product of many rows runs in
// row ranges on LibTorch's threads: dmcf sets OpenBLAS to one thread (configure_compute), which left the other
// threads idle during DMCF's dense layers.
void add_linear_product(at::Tensor& out, const at::Tensor& x, const at::Tensor& weight);

// out += bias + residual (either may be undefined; bias [cols], residual out's shape), then relu(out): what
// the next layer reads besides out itself. Without gradients, on contiguous CPU tensors of one floating type,
// one pass over out instead of ATen's three (the same sums, in the same order).
at::Tensor finish_layer(at::Tensor& out, const at::Tensor& bias, const at::Tensor& residual);

// [..., dim] -> [..., 3] with zeros for the missing axes (2D runs as 3D with z = 0).
at::Tensor pad_to3(const at::Tensor& t);

}  // namespace dmcf
