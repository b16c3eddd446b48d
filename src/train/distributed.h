// Data-parallel training over LibTorch's c10d (ProcessGroupGloo, or ProcessGroupNCCL for CUDA devices, over a
// TCPStore): the process group of
// `dmcf train` when WORLD_SIZE > 1, with torchrun's environment (RANK, LOCAL_RANK, WORLD_SIZE, MASTER_ADDR,
// MASTER_PORT). Rank 0 hosts the store. Every collective fails with a clear error after the timeout
// (DMCF_DIST_TIMEOUT seconds, default 60) when a rank died or hangs, instead of waiting forever.
#pragma once

#include <ATen/core/Tensor.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace dmcf::train {

struct DistEnv {
  int rank = 0;
  int local_rank = 0;
  int world_size = 1;
  int local_world_size = 1;  // ranks on this machine (LOCAL_WORLD_SIZE; WORLD_SIZE when unset)
  std::string master_addr = "127.0.0.1";
  int master_port = 29500;
  std::chrono::seconds timeout{60};
  // torchrun's agent hosts the store (TORCHELASTIC_USE_AGENT_STORE=True): every rank joins it as a client,
  // under the prefix of the restart (TORCHELASTIC_RESTART_COUNT), as torch.distributed does.
  bool agent_store = false;
  int restart_count = 0;
};

// Reads the torchrun variables (those of its agent's store too) and DMCF_DIST_TIMEOUT; unset WORLD_SIZE means
// one process. Throws naming the
// variable, what was expected and what was found.
DistEnv dist_env_from_environment();

class ProcessGroup {
 public:
  // Joins the group: rank 0 starts the TCPStore server and waits for the others, then Gloo (a CPU `device`) or
  // NCCL (a CUDA one: this rank's GPU) connects all ranks. Collectives take tensors on `device`.
  ProcessGroup(const DistEnv& env, c10::Device device);
  ~ProcessGroup();
  ProcessGroup(const ProcessGroup&) = delete;
  ProcessGroup& operator=(const ProcessGroup&) = delete;

  int rank() const { return env_.rank; }
  int size() const { return env_.world_size; }

  // Sums float64 values across ranks in place.
  void sum(std::vector<double>& values);
  // Sums every parameter's gradient across ranks in place, through flat buckets of at most `bucket_bytes`
  // per dtype. An undefined gradient counts as zero; it stays undefined only where it is undefined on every
  // rank (as a single process would leave it).
  void sum_gradients(const std::vector<at::Tensor>& parameters, int64_t bucket_bytes = 25 << 20);

  // Rank 0 publishes `bytes` (prefixed by `ok`) under `key`; the others wait for them (up to the timeout). A
  // non-ok message makes the receivers throw it, so an error on rank 0 stops every rank with its message.
  void publish(const std::string& key, bool ok, const std::string& bytes);
  std::string receive(const std::string& key);

 private:
  struct Impl;
  DistEnv env_;
  c10::Device device_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dmcf::train
