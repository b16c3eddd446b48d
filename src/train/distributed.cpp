#include "train/distributed.h"

#include <ATen/ATen.h>

#include <csignal>
#include <cstdlib>
#include <map>
#include <stdexcept>

#if DMCF_HAVE_C10D
#include "train/c10d_compat.h"
#endif

namespace dmcf::train {
namespace {

// An environment variable as an integer in [lo, hi], or `fallback` when unset.
int env_int(const char* name, int fallback, int lo, int hi, const std::string& hint = "") {
  const char* v = std::getenv(name);
  if (!v) return fallback;
  const std::string s(v);
  char* end = nullptr;
  const long x = s.empty() ? 0 : std::strtol(s.c_str(), &end, 10);
  if (s.empty() || *end != '\0' || x < lo || x > hi)
    throw std::runtime_error(std::string("environment variable ") + name + ": expected an integer in [" +
                             std::to_string(lo) + ", " + std::to_string(hi) + "]" + hint + ", got '" + s + "'");
  return int(x);
}

std::string first_line(const std::string& s) { return s.substr(0, s.find('\n')); }

}  // namespace

DistEnv dist_env_from_environment() {
  DistEnv e;
  e.world_size = env_int("WORLD_SIZE", 1, 1, 1 << 20);
  const std::string of_world = " (WORLD_SIZE=" + std::to_string(e.world_size) + ")";
  e.rank = env_int("RANK", 0, 0, e.world_size - 1, of_world);
  e.local_rank = env_int("LOCAL_RANK", e.rank, 0, e.world_size - 1, of_world);
  e.local_world_size = env_int("LOCAL_WORLD_SIZE", e.world_size, 1, e.world_size, of_world);
  e.timeout = std::chrono::seconds(env_int("DMCF_DIST_TIMEOUT", 60, 1, 1 << 24, " seconds"));
  const char* agent = std::getenv("TORCHELASTIC_USE_AGENT_STORE");
  e.agent_store = agent && std::string(agent) == "True";
  e.restart_count = env_int("TORCHELASTIC_RESTART_COUNT", 0, 0, 1 << 20);
  if (e.world_size > 1) {
    const char* addr = std::getenv("MASTER_ADDR");
    if (!addr || !*addr)
      throw std::runtime_error("environment variable MASTER_ADDR is not set" + of_world +
                               ": start the ranks with scripts/launch.sh, or set MASTER_ADDR and MASTER_PORT");
    e.master_addr = addr;
    if (!std::getenv("MASTER_PORT"))
      throw std::runtime_error("environment variable MASTER_PORT is not set" + of_world);
    e.master_port = env_int("MASTER_PORT", 0, 1, 65535);
  }
  return e;
}

#if DMCF_HAVE_C10D

struct ProcessGroup::Impl {
  c10::intrusive_ptr<c10d::Store> store;
  c10::intrusive_ptr<compat::GlooGroup> gloo;
#if DMCF_HAVE_NCCL
  c10::intrusive_ptr<compat::NcclGroup> nccl;
#endif
  // A summing all-reduce with the group's backend, waited for.
  void allreduce_sum(std::vector<at::Tensor>& tensors) {
#if DMCF_HAVE_NCCL
    if (nccl) return compat::allreduce_sum(*nccl, tensors);
#endif
    compat::allreduce_sum(*gloo, tensors);
  }
};

namespace {

// Runs a step that talks to the other ranks; turns its failure into one clear message.
template <typename F>
void collective(const DistEnv& env, const char* what, F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    throw std::runtime_error("rank " + std::to_string(env.rank) + " of " + std::to_string(env.world_size) + ": " +
                             what + " failed: another rank stopped, died or does not answer within " +
                             std::to_string(env.timeout.count()) + " s (DMCF_DIST_TIMEOUT): " + first_line(e.what()));
  }
}

}  // namespace

ProcessGroup::ProcessGroup(const DistEnv& env, c10::Device device)
    : env_(env), device_(device), impl_(std::make_unique<Impl>()) {
#if !DMCF_HAVE_NCCL
  if (device.is_cuda())
    throw std::runtime_error("WORLD_SIZE=" + std::to_string(env.world_size) + " on " + device.str() +
                             ": this dmcf was built without c10d's NCCL backend (a CUDA LibTorch and nccl.h)");
#else
  // Collectives then wait on the CPU, so that a dead or silent rank gives an error after the timeout.
  if (device.is_cuda()) setenv("TORCH_NCCL_BLOCKING_WAIT", "1", 0);
#endif
  // Gloo writes with writev, which raises SIGPIPE on a connection a dead rank reset: without this the signal
  // kills the process before Gloo can report the broken pipe (Python, torch.distributed's usual host, ignores it).
  std::signal(SIGPIPE, SIG_IGN);
  const std::chrono::milliseconds timeout = env.timeout;
  const bool loopback = env.master_addr == "localhost" || env.master_addr.rfind("127.", 0) == 0;
  const char* ifname = std::getenv("GLOO_SOCKET_IFNAME");
  collective(env, ("joining the process group at " + env.master_addr + ":" + std::to_string(env.master_port)).c_str(),
             [&] {
               impl_->store = compat::make_tcp_store(env.master_addr, env.master_port,
                                                     env.rank == 0 && !env.agent_store, env.world_size, timeout);
               if (env.agent_store)
                 impl_->store = c10::make_intrusive<c10d::PrefixStore>(
                     "/worker/attempt_" + std::to_string(env.restart_count), impl_->store);
#if DMCF_HAVE_NCCL
               if (device.is_cuda()) {
                 impl_->nccl = compat::make_nccl_group(impl_->store, env.rank, env.world_size, timeout);
                 return;
               }
#endif
               const auto gloo_device = compat::make_gloo_device(ifname ? ifname : "", loopback ? "127.0.0.1" : "");
               impl_->gloo = compat::make_gloo_group(impl_->store, env.rank, env.world_size, timeout, gloo_device);
             });
}

ProcessGroup::~ProcessGroup() = default;

void ProcessGroup::sum(std::vector<double>& values) {
  std::vector<at::Tensor> t{at::tensor(values, at::kDouble).to(device_)};
  collective(env_, "summing the loss across ranks", [&] { impl_->allreduce_sum(t); });
  t[0] = t[0].cpu();
  const double* p = t[0].data_ptr<double>();
  values.assign(p, p + values.size());
}

void ProcessGroup::sum_gradients(const std::vector<at::Tensor>& parameters, int64_t bucket_bytes) {
  // Which gradients exist anywhere: a parameter no rank reached keeps an undefined gradient.
  std::vector<float> has(parameters.size());
  for (std::size_t k = 0; k < parameters.size(); ++k) has[k] = parameters[k].grad().defined() ? 1.f : 0.f;
  std::vector<at::Tensor> defined{at::tensor(has, at::kFloat).to(device_)};
  collective(env_, "all-reducing gradients", [&] { impl_->allreduce_sum(defined); });
  defined[0] = defined[0].cpu();
  const float* anywhere = defined[0].data_ptr<float>();

  // Buckets of consecutive parameters of one dtype, flattened into one tensor each.
  std::map<at::ScalarType, std::vector<std::vector<std::size_t>>> buckets;
  std::map<at::ScalarType, int64_t> filled;
  for (std::size_t k = 0; k < parameters.size(); ++k) {
    if (anywhere[k] == 0) continue;
    const at::ScalarType t = parameters[k].scalar_type();
    const int64_t bytes = parameters[k].numel() * int64_t(parameters[k].element_size());
    auto& list = buckets[t];
    if (list.empty() || filled[t] + bytes > bucket_bytes) list.emplace_back(), filled[t] = 0;
    list.back().push_back(k);
    filled[t] += bytes;
  }
  for (auto& [type, list] : buckets) {
    for (const auto& bucket : list) {
      std::vector<at::Tensor> flat_parts;
      for (std::size_t k : bucket) {
        const at::Tensor& p = parameters[k];
        flat_parts.push_back(p.grad().defined() ? p.grad().reshape({-1}) : at::zeros({p.numel()}, p.options()));
      }
      std::vector<at::Tensor> flat{at::cat(flat_parts)};
      collective(env_, "all-reducing gradients", [&] { impl_->allreduce_sum(flat); });
      int64_t offset = 0;
      for (std::size_t k : bucket) {
        at::Tensor p = parameters[k];
        const at::Tensor summed = flat[0].slice(0, offset, offset + p.numel()).view(p.sizes());
        offset += p.numel();
        if (p.grad().defined()) p.mutable_grad().copy_(summed);
        else p.mutable_grad() = summed.clone();
      }
    }
  }
}

void ProcessGroup::publish(const std::string& key, bool ok, const std::string& bytes) {
  std::vector<uint8_t> v;
  v.reserve(bytes.size() + 1);
  v.push_back(ok ? 'S' : 'E');
  v.insert(v.end(), bytes.begin(), bytes.end());
  collective(env_, "publishing the start state", [&] { impl_->store->set("dmcf/" + key, v); });
  if (ok) return;
  // Rank 0 is about to stop, and its store with it: first let the others read why (as far as they answer).
  std::vector<std::string> read;
  for (int r = 1; r < env_.world_size; ++r) read.push_back("dmcf/" + key + "-read-" + std::to_string(r));
  try {
    impl_->store->wait(read, env_.timeout);
  } catch (const std::exception&) {  // a rank that does not answer learns of the stop from its own timeout
  }
}

std::string ProcessGroup::receive(const std::string& key) {
  std::vector<uint8_t> v;
  collective(env_, "waiting for rank 0's start state", [&] {
    v = impl_->store->get("dmcf/" + key);
    impl_->store->set("dmcf/" + key + "-read-" + std::to_string(env_.rank), std::vector<uint8_t>{1});
  });
  const std::string bytes(v.begin() + (v.empty() ? 0 : 1), v.end());
  if (v.empty() || v[0] != 'S') throw std::runtime_error("rank 0 stopped: " + bytes);
  return bytes;
}

#else  // built without the gloo headers

struct ProcessGroup::Impl {};

ProcessGroup::ProcessGroup(const DistEnv& env, c10::Device device) : env_(env), device_(device) {
  throw std::runtime_error("WORLD_SIZE=" + std::to_string(env.world_size) +
                           ": this dmcf was built without c10d's Gloo backend (install libgloo-dev and reconfigure)");
}
ProcessGroup::~ProcessGroup() = default;
void ProcessGroup::sum(std::vector<double>&) {}
void ProcessGroup::sum_gradients(const std::vector<at::Tensor>&, int64_t) {}
void ProcessGroup::publish(const std::string&, bool, const std::string&) {}
std::string ProcessGroup::receive(const std::string&) { return {}; }

#endif

}  // namespace dmcf::train
