#include "runtime/device.h"

#include <ATen/detail/CUDAHooksInterface.h>
#include <torch/cuda.h>
#include <torch/version.h>

#include <cctype>

#include "dmcf/ops.h"

namespace dmcf {
namespace {

int64_t cuda_devices() { return ops::cuda_kernels_registered() ? int64_t(torch::cuda::device_count()) : 0; }

bool all_digits(const std::string& s) {
  if (s.empty() || s.size() > 4) return false;
  for (char c : s)
    if (!std::isdigit(static_cast<unsigned char>(c))) return false;
  return true;
}

// The CUDA index of "cuda" or "cuda:N", -1 for anything else.
int64_t cuda_index(const std::string& spec) {
  if (spec == "cuda") return 0;
  if (spec.rfind("cuda:", 0) == 0 && all_digits(spec.substr(5))) return std::stoll(spec.substr(5));
  return -1;
}

}  // namespace

std::string visible_devices() {
  std::string out = "LibTorch " TORCH_VERSION;
  const auto& hooks = at::detail::getCUDAHooks();
  if (!hooks.hasCUDART()) return out + " is built without CUDA";
  const long v = hooks.versionCUDART();  // 13000 for 13.0
  out += " (CUDA " + std::to_string(v / 1000) + "." + std::to_string(v % 1000 / 10) + ")";
  if (!ops::cuda_kernels_registered()) return out + "; dmcf is built without its CUDA kernels (DMCF_WITH_CUDA=OFF)";
  const int64_t n = cuda_devices();
  if (n == 0) return out + " sees no CUDA device";
  return out + " sees " + std::to_string(n) + " CUDA device" + (n == 1 ? " (cuda:0)" : "s (cuda:0 to cuda:" + std::to_string(n - 1) + ")");
}

bool is_device_spec(const std::string& spec) { return spec == "auto" || spec == "cpu" || cuda_index(spec) >= 0; }

c10::Device resolve_device(const std::string& spec) {
  if (!is_device_spec(spec))
    throw std::invalid_argument("device: expected auto, cpu, cuda or cuda:N, got '" + spec + "'");
  if (spec == "cpu") return c10::Device(c10::kCPU);
  const int64_t n = cuda_devices();
  if (spec == "auto") return n > 0 ? c10::Device(c10::kCUDA, 0) : c10::Device(c10::kCPU);
  const int64_t index = cuda_index(spec);
  if (index >= n)
    throw DeviceUnavailable("--device " + spec + ": " + visible_devices());
  return c10::Device(c10::kCUDA, static_cast<c10::DeviceIndex>(index));
}

}  // namespace dmcf
