// The one place for the differences between LibTorch versions (Debian's 1.13, pip's 2.11) in dmcf's C++ code:
// they are all in the c10d API that the trainer uses (include only from distributed.cpp: these headers are
// heavy). The build's differences (pip's libraries, libstdc++'s order) are in cmake/DmcfTorch.cmake and
// cmake/DmcfDependencies.cmake.
//
// - LibTorch 1.13 (Debian 12): the Gloo declarations in ProcessGroupGloo.hpp are compiled only under
//   USE_C10D_GLOO, which Torch's CMake config does not define, and they include the gloo headers (Debian:
//   libgloo-dev); the symbols themselves are in libtorch_cpu. ProcessGroupGloo derives from ProcessGroup.
// - LibTorch 2.x: ProcessGroupGloo derives from c10d::Backend (ProcessGroup became a dispatching wrapper);
//   using the backend directly, as here, keeps working. Options, createDeviceFor*, TCPStoreOptions and
//   Work::wait keep their 1.13 signatures (2.x adds defaulted arguments only). The gloo headers are Debian's
//   for both (pip's torch ships none): only torch's own functions take or return gloo types here.
// - NCCL (CUDA builds of LibTorch, 2.x here): ProcessGroupNCCL, a c10d::Backend as Gloo's in 2.x.
#pragma once

#ifndef USE_C10D_GLOO
#define USE_C10D_GLOO 1
#endif

#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/PrefixStore.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>
#if DMCF_HAVE_NCCL
// CUDA LibTorch builds only (2.x here): ProcessGroupNCCL derives from c10d::Backend, as Gloo does in 2.x.
#include <torch/csrc/distributed/c10d/ProcessGroupNCCL.hpp>
#endif

#include <chrono>
#include <string>
#include <vector>

namespace dmcf::train::compat {

using GlooGroup = c10d::ProcessGroupGloo;
using GlooDevice = std::shared_ptr<::gloo::transport::Device>;

inline c10::intrusive_ptr<c10d::TCPStore> make_tcp_store(const std::string& host, int port, bool server,
                                                         int world_size, std::chrono::milliseconds timeout) {
  c10d::TCPStoreOptions o;
  o.port = static_cast<std::uint16_t>(port);
  o.isServer = server;
  o.numWorkers = static_cast<std::size_t>(world_size);
  o.waitWorkers = true;
  o.timeout = timeout;
  return c10::make_intrusive<c10d::TCPStore>(host, o);
}

// The local interface Gloo binds: GLOO_SOCKET_IFNAME (as torch.distributed reads it), else the loopback when
// the master is this machine's loopback, else the address this machine's hostname resolves to.
inline GlooDevice make_gloo_device(const std::string& interface, const std::string& loopback_host) {
  if (!interface.empty()) return GlooGroup::createDeviceForInterface(interface);
  if (!loopback_host.empty()) return GlooGroup::createDeviceForHostname(loopback_host);
  return GlooGroup::createDefaultDevice();
}

inline c10::intrusive_ptr<GlooGroup> make_gloo_group(const c10::intrusive_ptr<c10d::Store>& store, int rank,
                                                     int size, std::chrono::milliseconds timeout,
                                                     const GlooDevice& device) {
  auto options = GlooGroup::Options::create(timeout);
  options->devices.push_back(device);
  return c10::make_intrusive<GlooGroup>(store, rank, size, options);
}

#if DMCF_HAVE_NCCL
using NcclGroup = c10d::ProcessGroupNCCL;

// One GPU per rank: the communicator is made for the tensors' device on the first collective. The timeout
// applies to every collective only under blocking waits (TORCH_NCCL_BLOCKING_WAIT=1, which the caller sets).
inline c10::intrusive_ptr<NcclGroup> make_nccl_group(const c10::intrusive_ptr<c10d::Store>& store, int rank, int size,
                                                     std::chrono::milliseconds timeout) {
  auto options = NcclGroup::Options::create();
  options->timeout = timeout;
  return c10::make_intrusive<NcclGroup>(store, rank, size, options);
}
#endif

// Runs a summing all-reduce over `tensors` and waits; failures (a closed peer, the timeout) throw.
template <typename Group>
inline void allreduce_sum(Group& group, std::vector<at::Tensor>& tensors) {
  c10d::AllreduceOptions o;
  o.reduceOp = c10d::ReduceOp::SUM;
  group.allreduce(tensors, o)->wait();
}

}  // namespace dmcf::train::compat
