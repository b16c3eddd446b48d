// Generates a GNS data set of at least --size-mb MB (default 512) and measures how fast one core reads it
// trajectory by trajectory (TFRecord framing, both CRCs, SequenceExample decoding, finite check) and the peak
// resident memory while iterating, against the largest trajectory. The file is written by a child process so
// that the writer's memory does not count in the reader's peak.
//
//   bench_formats [--size-mb N] [--dir PATH] [--runs R]
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "data/crc32c.h"
#include "data/dataset.h"

namespace fs = std::filesystem;
using namespace dmcf::data;

namespace {

constexpr int kDim = 2;
constexpr std::int64_t kFrames = 1001;  // WaterDropSample's sequence_length 1000 + 1

std::int64_t particles_of(int k) { return 5000 + 250 * (k % 5); }

void generate(const std::string& dir, std::uint64_t min_bytes) {
  Metadata md;
  md.dim = kDim;
  md.frames = kFrames;
  md.dt = 0.0025;
  md.connectivity_radius = 0.015;
  md.bounds = {{0.1, 0.9}, {0.1, 0.9}};
  md.vel_mean = md.acc_mean = {0.0, 0.0};
  md.vel_std = md.acc_std = {1e-3, 1e-3};
  md.roles = gns_roles();
  auto w = make_writer(Format::gns, dir, md);
  w->begin_split("train");
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(0.1f, 0.9f);
  std::uint64_t written = 0;
  for (int k = 0; written < min_bytes; ++k) {
    Trajectory t;
    t.key = k;
    t.dim = kDim;
    t.frames = kFrames;
    t.particles = particles_of(k);
    t.dt = md.dt;
    t.particle_type.assign(std::size_t(t.particles), 5);
    t.position.resize(std::size_t(kFrames * t.particles * kDim));
    for (auto& x : t.position) x = u(rng);
    w->write(t);
    written += t.position.size() * 4;
  }
  w->end_split();
  w->finish();
}

double cpu_seconds() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return double(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) + 1e-6 * double(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

long max_rss_kb() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_maxrss;
}

}  // namespace

int main(int argc, char** argv) {
  std::uint64_t size_mb = 512;
  std::string dir = "/tmp/dmcf-bench-gns";
  int runs = 3;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--size-mb" && i + 1 < argc) {
      size_mb = std::strtoull(argv[++i], nullptr, 10);
    } else if (a == "--dir" && i + 1 < argc) {
      dir = argv[++i];
    } else if (a == "--runs" && i + 1 < argc) {
      runs = std::atoi(argv[++i]);
    } else {
      std::fprintf(stderr, "usage: bench_formats [--size-mb N] [--dir PATH] [--runs R]\n");
      return 2;
    }
  }
  const long rss_start = max_rss_kb();
  fs::remove_all(dir);
  const pid_t child = fork();
  if (child == 0) {
    try {
      generate(dir, size_mb << 20);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "bench_formats: %s\n", e.what());
      _exit(1);
    }
    _exit(0);
  }
  int status = 0;
  waitpid(child, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) return 1;

  const DataSet ds = open_dataset(dir);
  const std::uint64_t file_bytes = fs::file_size(ds.splits.at(0).files.at(0));
  std::printf("file %s: %.1f MB, crc32c %s\n", ds.splits[0].files[0].c_str(), double(file_bytes) / 1e6,
              crc32c_hardware() ? "SSE4.2" : "table");
  std::uint64_t largest = 0;
  std::int64_t count = 0;
  for (int run = 0; run < runs; ++run) {
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = cpu_seconds();
    auto r = ds.open(ds.splits[0]);
    Trajectory t;
    count = 0;
    double checksum = 0;
    while (r->next(t)) {
      ++count;
      largest = std::max<std::uint64_t>(largest, t.position.size() * 4);
      checksum += t.position[t.position.size() / 2];
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double cpu = cpu_seconds() - c0;
    std::printf("run %d: %lld trajectories in %.3f s wall, %.3f s CPU: %.0f MB/s (checksum %.3f)\n", run + 1,
                static_cast<long long>(count), wall, cpu, double(file_bytes) / 1e6 / wall, checksum);
  }
  const long rss = max_rss_kb();
  std::printf("largest trajectory: %.1f MB of positions; peak RSS %.1f MB (%.2fx), of which %.1f MB before "
              "reading\n",
              double(largest) / 1e6, double(rss) * 1024 / 1e6, double(rss) * 1024 / double(largest),
              double(rss_start) * 1024 / 1e6);

  std::vector<unsigned char> buf(64u << 20, 0x5a);
  const auto c0 = std::chrono::steady_clock::now();
  const std::uint32_t c = crc32c(buf.data(), buf.size());
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - c0).count();
  std::printf("crc32c alone: %.0f MB/s over 64 MiB (crc 0x%08x)\n", double(buf.size()) / 1e6 / s, c);
  fs::remove_all(dir);
  return 0;
}
