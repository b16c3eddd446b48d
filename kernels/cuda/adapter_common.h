// What the torch-facing CUDA adapters share (kernels/cuda/*_adapter.cpp; each registers one operator family
// for the CUDA dispatch key and calls the torch-free launch functions of the matching .cu file).
#pragma once

#include <ATen/ATen.h>
#include <c10/cuda/CUDAGuard.h>
#include <c10/cuda/CUDAStream.h>

#include <exception>
#include <vector>

#include "cuda/launch.h"
#include "tensor_views.h"

namespace dmcf::cuda {

// Scratch from torch's caching allocator on the call's device. Blocks go back when the call returns; the
// allocator hands them out again only after the work queued on this stream, so kernels still running are safe.
class TorchScratch final : public Scratch {
 public:
  explicit TorchScratch(c10::Device device) : device_(device) {}
  void* allocate(size_t bytes) override {
    blocks_.push_back(at::empty({static_cast<int64_t>(bytes)}, at::TensorOptions().device(device_).dtype(at::kByte)));
    return blocks_.back().data_ptr();
  }

 private:
  c10::Device device_;
  std::vector<at::Tensor> blocks_;
};

// Runs fn(ctx) on the device of `like`, on its current stream. A failure of the torch-free side (a
// std::runtime_error naming the kernel or CUDA call) becomes a c10::Error that names the operator too.
template <typename F>
void run_on_device(const char* op, const at::Tensor& like, F&& fn) {
  const c10::cuda::CUDAGuard guard(like.device());
  TorchScratch scratch(like.device());
  const Context ctx{c10::cuda::getCurrentCUDAStream(like.device().index()).stream(), &scratch};
  try {
    fn(ctx);
  } catch (const c10::Error&) {
    throw;
  } catch (const std::exception& e) {
    TORCH_CHECK(false, op, ": ", e.what());
  }
}

}  // namespace dmcf::cuda
