// src/output on its own: atomic files and directories, the refusal of existing outputs, deferred interrupts.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <csignal>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "output/output.h"

namespace fs = std::filesystem;
using dmcf::output::check_target;
using dmcf::output::write_directory;
using dmcf::output::write_file;

namespace {

struct TempDir {
  fs::path path = fs::temp_directory_path() / ("dmcf-output-" + std::to_string(::getpid()));
  TempDir() {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
  std::size_t entries() const { return std::size_t(std::distance(fs::directory_iterator(path), fs::directory_iterator())); }
};

void put(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }
std::string get(const fs::path& p) {
  std::stringstream s;
  s << std::ifstream(p).rdbuf();
  return s.str();
}

}  // namespace

TEST_CASE("write_file: complete or not at all, replacing the target, parents made", "[cli]") {
  TempDir dir;
  const fs::path f = dir.path / "a/b/f.txt";
  write_file(f, [](const fs::path& tmp) {
    CHECK(tmp.parent_path().filename() == "b");
    CHECK(tmp.filename().string().rfind("f.txt.partial-", 0) == 0);
    put(tmp, "one");
  });
  CHECK(get(f) == "one");
  write_file(f, [](const fs::path& tmp) { put(tmp, "two"); });
  CHECK(get(f) == "two");
  CHECK_THROWS_WITH(write_file(f, [](const fs::path& tmp) {
                      put(tmp, "half");
                      throw std::runtime_error("disk full");
                    }),
                    "disk full");
  CHECK(get(f) == "two");
  CHECK(std::distance(fs::directory_iterator(f.parent_path()), fs::directory_iterator()) == 1);
  // A parent that cannot be made: a file of that name is there.
  CHECK_THROWS_WITH(write_file(f / "g.txt", [](const fs::path& tmp) { put(tmp, "x"); }),
                    Catch::Contains("f.txt/g.txt") && Catch::Contains("cannot create the directory"));
}

TEST_CASE("write_directory: a new directory replaces the old one whole, and a failure leaves the old one", "[cli]") {
  TempDir dir;
  const fs::path d = dir.path / "out";
  write_directory(d.string() + "/", [](const fs::path& tmp) { put(tmp / "old.txt", "old"); });
  CHECK(fs::exists(d / "old.txt"));
  CHECK_THROWS(write_directory(d, [](const fs::path& tmp) {
    put(tmp / "new.txt", "new");
    throw std::runtime_error("failed");
  }));
  CHECK(fs::exists(d / "old.txt"));
  CHECK_FALSE(fs::exists(d / "new.txt"));
  write_directory(d, [](const fs::path& tmp) { put(tmp / "new.txt", "new"); });
  CHECK_FALSE(fs::exists(d / "old.txt"));
  CHECK(get(d / "new.txt") == "new");
  CHECK(dir.entries() == 1);  // no temporary or replaced copy left
  // A file in the way is replaced too.
  put(dir.path / "file", "x");
  write_directory(dir.path / "file", [](const fs::path& tmp) { put(tmp / "in.txt", "in"); });
  CHECK(fs::is_directory(dir.path / "file"));
}

TEST_CASE("check_target: a missing path or an empty directory is free, anything else needs overwrite", "[cli]") {
  TempDir dir;
  CHECK_NOTHROW(check_target((dir.path / "missing").string(), false));
  fs::create_directories(dir.path / "empty");
  CHECK_NOTHROW(check_target((dir.path / "empty").string(), false));
  put(dir.path / "empty/x", "x");
  CHECK_THROWS_WITH(check_target((dir.path / "empty").string(), false),
                    Catch::EndsWith("empty: exists and is not an empty directory (pass --overwrite to replace it)"));
  CHECK_THROWS_WITH(check_target((dir.path / "empty/x").string(), false),
                    Catch::EndsWith("empty/x: exists (pass --overwrite to replace it)"));
  CHECK_NOTHROW(check_target((dir.path / "empty").string(), true));
  CHECK_NOTHROW(check_target((dir.path / "empty/x").string(), true));
}

TEST_CASE("DeferInterrupts: a signal is recorded for the loop instead of ending the process", "[cli]") {
  {
    const dmcf::output::DeferInterrupts defer;
    CHECK(dmcf::output::DeferInterrupts::signal() == 0);
    std::raise(SIGTERM);
    CHECK(dmcf::output::DeferInterrupts::signal() == SIGTERM);
  }
  const dmcf::output::DeferInterrupts again;  // a new guard starts clean
  CHECK(dmcf::output::DeferInterrupts::signal() == 0);
}
