// How dmcf writes its outputs, the same for every command: a file or directory is written into a temporary
// beside its target (parent directories created) and renamed into place only when complete; an existing
// output is refused unless the command was told to replace it (--overwrite), and then replaced whole;
// SIGINT/SIGTERM remove the temporaries being written, say so on stderr and exit 130/143. No torch here.
#pragma once

#include <filesystem>
#include <functional>
#include <string>

namespace dmcf::output {

// Refuses (std::runtime_error naming `path`) an existing file or non-empty directory unless `overwrite`.
// Commands call it before their work, so that a refusal costs nothing.
void check_target(const std::string& path, bool overwrite);

// write(tmp) writes the file; it is then renamed over `path`. On an exception the temporary is removed.
void write_file(const std::filesystem::path& path, const std::function<void(const std::filesystem::path& tmp)>& write);

// fill(tmp) fills a new directory; it then replaces `dir` (and everything in it) whole, unless `keep(dir)`
// accepts what is there by then (what another process wrote meanwhile), which is then kept instead.
void write_directory(const std::filesystem::path& dir,
                     const std::function<void(const std::filesystem::path& tmp)>& fill,
                     const std::function<bool(const std::filesystem::path& existing)>& keep = {});

// Installs the SIGINT/SIGTERM handling (idempotent): a signal removes the temporaries being written,
// prints one line and exits 128 + the signal.
void handle_interrupts();

// While one is alive, SIGINT/SIGTERM only record the signal (for a loop that stops at a safe point, as the
// trainer does after an iteration) instead of exiting.
class DeferInterrupts {
 public:
  DeferInterrupts();
  ~DeferInterrupts();
  DeferInterrupts(const DeferInterrupts&) = delete;
  DeferInterrupts& operator=(const DeferInterrupts&) = delete;
  // The signal received since construction, 0 if none.
  static int signal();
};

}  // namespace dmcf::output
