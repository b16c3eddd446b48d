// --device: which strings are devices, where each resolves on this build, and the one line a device this build
// cannot use gets. Holds with and without a GPU: the expectations follow what LibTorch sees.
#include <torch/cuda.h>

#include <catch2/catch.hpp>

#include <stdexcept>
#include <string>

#include "dmcf/ops.h"
#include "runtime/device.h"

namespace {

long gpus() { return dmcf::ops::cuda_kernels_registered() ? long(torch::cuda::device_count()) : 0; }

}  // namespace

TEST_CASE("is_device_spec: auto, cpu, cuda and cuda:N, nothing else", "[runtime]") {
  for (const char* s : {"auto", "cpu", "cuda", "cuda:0", "cuda:7", "cuda:1234"}) CHECK(dmcf::is_device_spec(s));
  for (const char* s : {"", "gpu", "CPU", "Cuda", "cuda:", "cuda:x", "cuda:-1", "cuda:12345", "cpu:0", " cuda", "cuda0"})
    CHECK_FALSE(dmcf::is_device_spec(s));
}

TEST_CASE("resolve_device: cpu is the CPU, auto the first GPU when there is one, cuda:N the Nth", "[runtime]") {
  CHECK(dmcf::resolve_device("cpu") == c10::Device(c10::kCPU));
  const long n = gpus();
  CHECK(dmcf::resolve_device("auto") == (n > 0 ? c10::Device(c10::kCUDA, 0) : c10::Device(c10::kCPU)));
  if (n > 0) {
    CHECK(dmcf::resolve_device("cuda") == c10::Device(c10::kCUDA, 0));
    CHECK(dmcf::resolve_device("cuda:" + std::to_string(n - 1)) == c10::Device(c10::kCUDA, int8_t(n - 1)));
  } else {
    CHECK_THROWS_AS(dmcf::resolve_device("cuda"), dmcf::DeviceUnavailable);
  }
}

TEST_CASE("resolve_device: a device beyond what LibTorch sees names both and any other form is refused",
          "[runtime]") {
  const std::string beyond = "cuda:" + std::to_string(gpus());
  CHECK_THROWS_WITH(dmcf::resolve_device(beyond), "--device " + beyond + ": " + dmcf::visible_devices());
  CHECK_THROWS_AS(dmcf::resolve_device("gpu"), std::invalid_argument);
  CHECK_THROWS_WITH(dmcf::resolve_device("gpu"), "device: expected auto, cpu, cuda or cuda:N, got 'gpu'");
}

TEST_CASE("visible_devices: names the LibTorch version and what it sees", "[runtime]") {
  const std::string v = dmcf::visible_devices();
  CHECK(v.rfind("LibTorch ", 0) == 0);
  const long n = gpus();
  if (n == 0)
    CHECK((v.find("without CUDA") != std::string::npos || v.find("without its CUDA kernels") != std::string::npos ||
           v.find("sees no CUDA device") != std::string::npos));
  else
    CHECK(v.find("sees " + std::to_string(n) + " CUDA device") != std::string::npos);
}
