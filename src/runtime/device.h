// The device a command computes on (`--device auto|cpu|cuda|cuda:N`).
#pragma once

#include <c10/core/Device.h>

#include <stdexcept>
#include <string>

namespace dmcf {

// A device string this build cannot run on: CUDA asked for where LibTorch sees no GPU, an index beyond the
// GPUs it sees, or a build without the operators' CUDA kernels. The message names what was asked for and what
// LibTorch sees.
struct DeviceUnavailable : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Whether a string is a device: "auto", "cpu", "cuda" or "cuda:N".
bool is_device_spec(const std::string& spec);

// The device a string names. "auto": the first CUDA device LibTorch sees when the operators have CUDA kernels,
// else the CPU; "cuda" is device 0. Throws std::invalid_argument for another form, DeviceUnavailable for a
// device this build cannot use.
c10::Device resolve_device(const std::string& spec);

// What LibTorch sees, for messages: "LibTorch 2.11.0 (CUDA 13.0) sees 1 CUDA device (cuda:0)", "... sees no
// CUDA device", "LibTorch 1.13.1 is built without CUDA".
std::string visible_devices();

}  // namespace dmcf
