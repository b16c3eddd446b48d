// Helpers for the data-format tests: temporary directories, synthetic trajectories, hand-built protobuf, and
// the external sample files.
#pragma once

#include <sys/stat.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "data/model.h"
#include "data/protobuf.h"

namespace dmcf::data::test {

namespace fs = std::filesystem;

// A fresh directory under the system temp dir, removed with everything in it at scope exit.
class TempDir {
 public:
  TempDir() {
    static int counter = 0;
    path_ = fs::temp_directory_path() /
            ("dmcf-formats-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  std::string operator/(const std::string& name) const { return (path_ / name).string(); }
  std::string str() const { return path_.string(); }

 private:
  fs::path path_;
};

// The real files written by other projects (tests/data/external, PROVENANCE.md there).
inline std::string external(const std::string& rel) { return std::string(DMCF_EXTERNAL_DIR) + "/" + rel; }

inline std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  REQUIRE(in);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

inline void write_file(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
  REQUIRE(out);
}

// Bit-for-bit equality (== on floats would accept -0 for 0 and reject equal NaNs).
inline bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * 4) == 0);
}

// A trajectory of random positions, with types drawn from `types`.
inline Trajectory make_trajectory(std::int64_t key, int dim, std::int64_t frames, std::int64_t particles,
                                  std::vector<std::int64_t> types = {5}, unsigned seed = 1) {
  std::mt19937 rng(seed + unsigned(key));
  std::uniform_real_distribution<float> u(0.1f, 0.9f);
  Trajectory t;
  t.key = key;
  t.dim = dim;
  t.frames = frames;
  t.particles = particles;
  t.dt = 0.0025;
  t.position.resize(std::size_t(frames * particles * dim));
  for (auto& x : t.position) x = u(rng);
  for (std::int64_t i = 0; i < particles; ++i) t.particle_type.push_back(types[std::size_t(i) % types.size()]);
  return t;
}

inline Metadata gns_metadata(int dim, std::int64_t frames) {
  Metadata md;
  md.dim = dim;
  md.frames = frames;
  md.dt = 0.0025;
  md.connectivity_radius = 0.015;
  md.bounds.assign(std::size_t(dim), {0.1, 0.9});
  md.vel_mean.assign(std::size_t(dim), 0.0);
  md.vel_std.assign(std::size_t(dim), 0.001);
  md.acc_mean.assign(std::size_t(dim), 0.0);
  md.acc_std.assign(std::size_t(dim), 0.0001);
  md.roles = gns_roles();
  return md;
}

// Hand-built protobuf pieces for tests that need records our writer would never produce.
namespace proto {

inline std::string field(int number, const std::string& payload) {
  std::string out;
  pb::put_len_header(out, number, payload.size());
  return out + payload;
}
inline std::string bytes_feature(const std::vector<std::string>& values) {
  std::string list;
  for (const auto& v : values) list += field(1, v);
  return field(1, list);
}
inline std::string int64_feature_packed(const std::vector<std::int64_t>& values) {
  std::string packed;
  for (auto v : values) pb::put_varint(packed, std::uint64_t(v));
  return field(3, field(1, packed));
}
inline std::string entry(const std::string& key, const std::string& value) {
  return field(1, field(1, key) + field(2, value));
}
inline std::string raw(const void* p, std::size_t n) { return std::string(static_cast<const char*>(p), n); }

// A GNS record: context {key, particle_type}, feature_lists {position: one bytes value per frame}.
inline std::string gns_record(const std::vector<std::int64_t>& types, const std::vector<float>& position,
                              std::size_t frames) {
  std::string ctx = entry("key", int64_feature_packed({7})) +
                    entry("particle_type", bytes_feature({raw(types.data(), types.size() * 8)}));
  std::string list;
  const std::size_t per = position.size() / frames;
  for (std::size_t f = 0; f < frames; ++f) list += field(1, bytes_feature({raw(position.data() + f * per, per * 4)}));
  return field(1, ctx) + field(2, entry("position", list));
}

}  // namespace proto

}  // namespace dmcf::data::test
