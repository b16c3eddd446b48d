// Data-parallel `dmcf train` over c10d's Gloo on loopback: 2 processes train the weights of 1 process with the
// same global batch and seed; only rank 0 writes; resume refuses another world size; a signal on one rank stops
// both; a killed or frozen rank makes rank 0 exit non-zero with a message within DMCF_DIST_TIMEOUT.
#include <ATen/ATen.h>
#include <arpa/inet.h>
#include <catch2/catch.hpp>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <torch/torch.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>

#include "config/config.h"
#include "model_file/model_file.h"
#include "train_test_util.h"

namespace fs = std::filesystem;
using namespace dmcf::train::test;

namespace {

// A TCP port that is free on the loopback now.
int free_port() {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  REQUIRE(s >= 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  REQUIRE(::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0);
  socklen_t len = sizeof a;
  REQUIRE(::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len) == 0);
  ::close(s);
  return ntohs(a.sin_port);
}

std::set<std::string> files_under(const fs::path& dir) {
  std::set<std::string> names;
  for (const auto& e : fs::recursive_directory_iterator(dir)) names.insert(fs::relative(e.path(), dir).string());
  return names;
}

std::size_t csv_rows(const fs::path& p) {
  const std::string t = read(p);
  const auto lines = std::size_t(std::count(t.begin(), t.end(), '\n'));
  return lines ? lines - 1 : 0;
}

// One rank of a 2-process `dmcf train`, started directly (not through launch.sh) so a test can signal it.
struct Rank {
  pid_t pid = -1;
  fs::path err;
};

Rank start_rank(int rank, int port, int timeout_s, const std::vector<std::string>& args) {
  Rank r;
  r.err = temp("port" + std::to_string(port) + "-rank" + std::to_string(rank) + ".err");
  r.pid = fork();
  REQUIRE(r.pid >= 0);
  if (r.pid == 0) {
    setenv("RANK", std::to_string(rank).c_str(), 1);
    setenv("LOCAL_RANK", std::to_string(rank).c_str(), 1);
    setenv("WORLD_SIZE", "2", 1);
    setenv("MASTER_ADDR", "127.0.0.1", 1);
    setenv("MASTER_PORT", std::to_string(port).c_str(), 1);
    setenv("DMCF_DIST_TIMEOUT", std::to_string(timeout_s).c_str(), 1);
    std::freopen(r.err.c_str(), "w", stderr);
    std::freopen("/dev/null", "w", stdout);
    std::signal(SIGPIPE, SIG_DFL);  // an ignored signal stays ignored across exec: the test checks dmcf's own
    std::vector<const char*> argv{DMCF_BINARY};
    for (const auto& a : args) argv.push_back(a.c_str());
    argv.push_back(nullptr);
    execv(DMCF_BINARY, const_cast<char* const*>(argv.data()));
    _exit(127);
  }
  return r;
}

// Waits up to `seconds` for the rank; returns its wait status, or -1 (and kills it) when it did not exit.
int wait_rank(const Rank& r, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  int status = 0;
  while (std::chrono::steady_clock::now() < end) {
    if (waitpid(r.pid, &status, WNOHANG) == r.pid) return status;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  kill(r.pid, SIGKILL);
  waitpid(r.pid, &status, 0);
  return -1;
}

// A wait status in words, for failure messages.
std::string status_text(int s) {
  if (s == -1) return "did not exit";
  if (WIFEXITED(s)) return "exit code " + std::to_string(WEXITSTATUS(s));
  if (WIFSIGNALED(s)) return std::string("killed by signal ") + strsignal(WTERMSIG(s));
  return "wait status " + std::to_string(s);
}

// Whether the process ignores `sig`, from the SigIgn mask in /proc/PID/status.
bool ignores(pid_t pid, int sig) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(f, line);)
    if (line.rfind("SigIgn:", 0) == 0) return (std::stoull(line.substr(7), nullptr, 16) >> (sig - 1)) & 1;
  return false;
}

bool wait_for_rows(const fs::path& csv, std::size_t rows, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (csv_rows(csv) >= rows) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

const std::string kLong = "  iterations: 100000\n  batch_size: 2\n  window: [1]\n  window_boundaries: []\n"
                          "  wmax: [0]\n  wmax_boundaries: []\n  validate_every: 0\n  checkpoint_every: 1000\n";

}  // namespace

// The commands that start 2 local ranks of `dmcf train ...` on a free port: scripts/launch.sh, and torchrun
// (--no-python, its agent hosting the store) where the build found one beside its Python's torch.
std::vector<std::string> launchers() {
  std::vector<std::string> out{DMCF_SOURCE_DIR "/scripts/launch.sh --nproc 2 --master-port PORT --"};
#ifdef DMCF_TORCHRUN
  out.push_back(DMCF_TORCHRUN " --no_python --nproc_per_node 2 --master_port PORT");  // 1.13 has only these spellings
#endif
  return out;
}

TEST_CASE("dmcf train on 2 processes equals 1 process with the same global batch, and only rank 0 writes", "[train]") {
  std::string launcher = GENERATE(from_range(launchers()));
  launcher.replace(launcher.find("PORT"), 4, std::to_string(free_port()));
  INFO("launcher: " << launcher);
  // Noise, a pre-rollout and validation on: every random draw must match, and the validation is sharded.
  const fs::path cfg = write_config("equal.yaml",
                                    "  iterations: 3\n  batch_size: 4\n  lr: 3e-3\n  lr_boundaries: []\n"
                                    "  window: [2]\n  window_boundaries: []\n  wmax: [2]\n  wmax_boundaries: []\n"
                                    "  checkpoint_every: 3\n  validate_every: 3\n  validation_steps: 4\n"
                                    "  validation_trajectories: 2\n");
  const fs::path one = temp("run-one"), two = temp("run-two");
  fs::remove_all(one);
  fs::remove_all(two);
  const std::string train = std::string(DMCF_BINARY) + " train --threads 1 --config " + cfg.string() + " --data " +
                            tiny_data();
  const auto single = run_command(train + " --out " + one.string());
  INFO(single.second);
  REQUIRE(single.first == 0);
  const auto launched = run_command("DMCF_DIST_TIMEOUT=20 " + launcher + " " + train + " --out " + two.string());
  INFO(launched.second);
  REQUIRE(launched.first == 0);

  CHECK(files_under(two) == files_under(one));  // rank 1 wrote nothing of its own
  const auto a = dmcf::load_model((one / "model").string()), b = dmcf::load_model((two / "model").string());
  torch::manual_seed(uint64_t(a.config.train.seed));  // the weights before training, as the trainer makes them
  const auto initial = dmcf::build_model(a.config);
  double diff = 0, moved = 0, scale = 0;
  for (const auto& p : a.model->named_parameters()) {
    const at::Tensor q = b.model->named_parameters()[p.key()], p0 = initial->named_parameters()[p.key()];
    diff = std::max(diff, (p.value() - q).abs().max().item<double>());
    moved = std::max(moved, (p.value() - p0).abs().max().item<double>());
    scale = std::max(scale, p.value().abs().max().item<double>());
  }
  INFO("max |w1 - w2| " << diff << ", max |w1 - w0| " << moved << ", max |w1| " << scale);
  CHECK(diff <= 1e-6 * std::max(1.0, scale));
  CHECK(moved > 1e-4);  // 3 Adam steps of lr 3e-3 moved the weights far beyond the tolerance

  // The logged loss and validation are the single-process ones (summed across ranks).
  const auto rows = [](const fs::path& p) {
    std::vector<std::vector<double>> out;
    std::istringstream in(read(p));
    std::string line, cell;
    std::getline(in, line);
    while (std::getline(in, line)) {
      std::stringstream ls(line);
      out.emplace_back();
      while (std::getline(ls, cell, ',')) out.back().push_back(cell.empty() ? NAN : std::stod(cell));
    }
    return out;
  };
  const auto ra = rows(one / "metrics.csv"), rb = rows(two / "metrics.csv");
  REQUIRE(ra.size() == 3);
  REQUIRE(rb.size() == 3);
  for (std::size_t k = 0; k < 3; ++k) {
    CHECK(rb[k][1] == Approx(ra[k][1]).epsilon(1e-5));  // loss
    CHECK(rb[k][5] == ra[k][5]);                        // mean pre-rollout steps
  }
  REQUIRE(ra[2].size() == 8);
  REQUIRE(rb[2].size() == 8);
  CHECK(rb[2][7] == Approx(ra[2][7]).epsilon(1e-5));  // validation mean distance

  // Resume with another world size is refused, naming both.
  const auto resumed = run_command(train + " --out " + two.string() + " --resume --set train.iterations=4");
  CHECK(resumed.first == 1);
  CHECK_THAT(resumed.second, Catch::Contains("trained by 2 process") && Catch::Contains("same world size"));
  fs::remove_all(one);
  fs::remove_all(two);
  fs::remove(cfg);
}

TEST_CASE("dmcf train on 2 processes: SIGINT on rank 1 stops both and rank 0 writes the checkpoint", "[train]") {
  const fs::path cfg = write_config("sigint.yaml", kLong), out = temp("run-sigint");
  fs::remove_all(out);
  const std::vector<std::string> args{"train", "--threads", "1", "--config", cfg.string(), "--data", tiny_data(),
                                      "--out", out.string()};
  const int port = free_port();
  const Rank r0 = start_rank(0, port, 20, args), r1 = start_rank(1, port, 20, args);
  CHECK(wait_for_rows(out / "metrics.csv", 2, 30));
  kill(r1.pid, SIGINT);
  const int s0 = wait_rank(r0, 25), s1 = wait_rank(r1, 25);
  INFO("rank 0 (" << status_text(s0) << "): " << read(r0.err) << "\nrank 1 (" << status_text(s1)
                   << "): " << read(r1.err));
  REQUIRE(s0 != -1);
  REQUIRE(s1 != -1);
  CHECK((WIFEXITED(s0) && WEXITSTATUS(s0) == 130));
  CHECK((WIFEXITED(s1) && WEXITSTATUS(s1) == 130));
  char name[32];
  std::snprintf(name, sizeof name, "iter-%08zu.pt", csv_rows(out / "metrics.csv"));
  CHECK(fs::exists(out / "checkpoints" / name));
  CHECK(read(r1.err).empty());  // only rank 0 logs
  fs::remove(r0.err);
  fs::remove(r1.err);
  fs::remove_all(out);
  fs::remove(cfg);
}

TEST_CASE("dmcf train on 2 processes: a killed or frozen rank makes rank 0 exit non-zero with a message", "[train]") {
  // Both cases at once, each a pair of ranks on its own port and run directory.
  struct Case {
    int sig, timeout;
    fs::path out;
    Rank r0, r1;
  };
  const fs::path cfg = write_config("kill.yaml", kLong);
  std::vector<Case> cases{{SIGKILL, 10, temp("run-kill"), {}, {}}, {SIGSTOP, 4, temp("run-stop"), {}, {}}};
  for (auto& k : cases) {
    fs::remove_all(k.out);
    const std::vector<std::string> args{"train", "--threads", "1", "--config", cfg.string(), "--data", tiny_data(),
                                        "--out", k.out.string()};
    const int port = free_port();
    k.r0 = start_rank(0, port, k.timeout, args);
    k.r1 = start_rank(1, port, k.timeout, args);
  }
  for (auto& k : cases) {
    CHECK(wait_for_rows(k.out / "metrics.csv", 1, 30));
    // A write to the dead rank's reset connection must fail in Gloo, not kill rank 0 with SIGPIPE.
    CHECK(ignores(k.r0.pid, SIGPIPE));
    kill(k.r1.pid, k.sig);
  }
  for (auto& k : cases) {
    INFO((k.sig == SIGKILL ? "SIGKILL" : "SIGSTOP"));
    const auto t0 = std::chrono::steady_clock::now();
    const int s0 = wait_rank(k.r0, k.timeout + 10);
    const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    kill(k.r1.pid, SIGKILL);
    waitpid(k.r1.pid, nullptr, 0);
    const std::string err = read(k.r0.err);
    INFO("rank 0 (" << status_text(s0) << " after " << took << " s): " << err);
    REQUIRE(s0 != -1);  // it exited by itself
    CHECK((WIFEXITED(s0) && WEXITSTATUS(s0) == 1));
    CHECK_THAT(err, Catch::Contains("rank 0 of 2") && Catch::Contains("failed") &&
                        Catch::Contains("DMCF_DIST_TIMEOUT"));
    fs::remove(k.r0.err);
    fs::remove(k.r1.err);
    fs::remove_all(k.out);
  }
  fs::remove(cfg);
}
