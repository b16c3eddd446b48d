#include "output/output.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <set>
#include <stdexcept>
#include <system_error>
#include <thread>

namespace dmcf::output {

namespace fs = std::filesystem;

namespace {

// The temporaries being written; the interrupt watcher removes them. Commits (renames) hold the mutex, so
// the watcher sees each output either still temporary or complete.
std::mutex g_mutex;
std::set<fs::path> g_temporaries;

std::atomic<int> g_deferred{0};
volatile std::sig_atomic_t g_signal = 0;
int g_pipe[2] = {-1, -1};

// Async-signal-safe: records the signal, and unless deferred wakes the watcher through the pipe.
extern "C" void dmcf_output_on_signal(int s) {
  g_signal = s;
  if (g_deferred.load(std::memory_order_relaxed) > 0) return;
  const char c = char(s);
  const ssize_t written = ::write(g_pipe[1], &c, 1);
  (void)written;
}

// A normal thread, so it may allocate and walk directories, unlike the handler.
[[noreturn]] void watch_interrupts() {
  char c = 0;
  while (::read(g_pipe[0], &c, 1) != 1) {
  }
  const std::lock_guard<std::mutex> lock(g_mutex);
  std::string removed;
  for (const auto& t : g_temporaries) {
    std::error_code ec;
    if (fs::remove_all(t, ec) > 0) removed += (removed.empty() ? "" : ", ") + t.string();
  }
  const char* name = c == SIGINT ? "SIGINT" : c == SIGTERM ? "SIGTERM" : "a signal";
  if (removed.empty())
    std::fprintf(stderr, "dmcf: interrupted by %s\n", name);
  else
    std::fprintf(stderr, "dmcf: interrupted by %s; removed the partial output %s\n", name, removed.c_str());
  ::_exit(128 + c);
}

// Registers a temporary for the watcher while alive; removes what is left of it at the end of its scope
// (all of it after a failure, nothing after a commit renamed it away).
class Temporary {
 public:
  explicit Temporary(fs::path path) : path_(std::move(path)) {
    const std::lock_guard<std::mutex> lock(g_mutex);
    g_temporaries.insert(path_);
  }
  ~Temporary() {
    std::error_code ec;
    fs::remove_all(path_, ec);
    const std::lock_guard<std::mutex> lock(g_mutex);
    g_temporaries.erase(path_);
  }
  Temporary(const Temporary&) = delete;
  Temporary& operator=(const Temporary&) = delete;

 private:
  fs::path path_;
};

// "out/" names the directory "out".
fs::path normalized(const fs::path& p) {
  fs::path n = p.lexically_normal();
  if (n.filename().empty() && n.has_parent_path()) n = n.parent_path();
  if (n.empty()) throw std::runtime_error("output: the path is empty");
  return n;
}

void create_parent(const fs::path& p) {
  const fs::path parent = p.parent_path();
  if (parent.empty()) return;
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec || !fs::is_directory(parent))
    throw std::runtime_error(p.string() + ": cannot create the directory '" + parent.string() + "'" +
                             (ec ? " (" + ec.message() + ")" : std::string(" (a file of that name exists)")));
}

fs::path sibling(const fs::path& p, const char* what) {
  return p.parent_path() / (p.filename().string() + what + std::to_string(::getpid()));
}

}  // namespace

void check_target(const std::string& path, bool overwrite) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (!fs::exists(st) || overwrite) return;
  const bool dir = fs::is_directory(st);
  if (dir && fs::is_empty(path, ec)) return;
  throw std::runtime_error(path + (dir ? ": exists and is not an empty directory" : ": exists") +
                           " (pass --overwrite to replace it)");
}

void write_file(const fs::path& path, const std::function<void(const fs::path& tmp)>& write) {
  const fs::path target = normalized(path);
  create_parent(target);
  const fs::path tmp = sibling(target, ".partial-");
  const Temporary guard(tmp);
  write(tmp);
  const std::lock_guard<std::mutex> lock(g_mutex);
  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) throw std::runtime_error(target.string() + ": cannot move the finished file into place (" + ec.message() + ")");
}

void write_directory(const fs::path& dir, const std::function<void(const fs::path& tmp)>& fill,
                     const std::function<bool(const fs::path& existing)>& keep) {
  const fs::path target = normalized(dir);
  create_parent(target);
  const fs::path tmp = sibling(target, ".partial-");
  std::error_code ec;
  fs::remove_all(tmp, ec);
  if (!fs::create_directory(tmp, ec))
    throw std::runtime_error(target.string() + ": cannot create the directory '" + tmp.string() + "' (" +
                             ec.message() + ")");
  const Temporary guard(tmp);
  fill(tmp);
  if (keep && keep(target)) return;
  const std::lock_guard<std::mutex> lock(g_mutex);
  // An existing output moves aside first, so that nothing of it survives into the new one.
  const bool replacing = fs::exists(fs::symlink_status(target));
  const fs::path old = sibling(target, ".replaced-");
  if (replacing) fs::rename(target, old, ec);
  if (!ec) fs::rename(tmp, target, ec);
  if (ec) throw std::runtime_error(target.string() + ": cannot move the finished directory into place (" + ec.message() + ")");
  if (replacing) fs::remove_all(old, ec);
}

void handle_interrupts() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (::pipe2(g_pipe, O_CLOEXEC) != 0) throw std::runtime_error(std::string("pipe2: ") + std::strerror(errno));
    struct sigaction sa {};
    sa.sa_handler = dmcf_output_on_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART;
    ::sigaction(SIGINT, &sa, nullptr);
    ::sigaction(SIGTERM, &sa, nullptr);
    std::thread(watch_interrupts).detach();
  });
}

DeferInterrupts::DeferInterrupts() {
  handle_interrupts();
  g_signal = 0;
  g_deferred.fetch_add(1);
}

DeferInterrupts::~DeferInterrupts() { g_deferred.fetch_sub(1); }

int DeferInterrupts::signal() { return g_signal; }

}  // namespace dmcf::output
