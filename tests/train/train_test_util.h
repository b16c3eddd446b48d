// What the trainer tests share: temporary paths, running commands, the tiny model config and the tiny SPH data
// set that `dmcf train` runs on in seconds.
#pragma once

#include <catch2/catch.hpp>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "data/dataset.h"

namespace dmcf::train::test {

namespace fs = std::filesystem;

inline fs::path temp(const std::string& name) {
  return fs::temp_directory_path() / ("dmcf-train-" + std::to_string(::getpid()) + "-" + name);
}

inline std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Runs a shell command line with stdout discarded; returns its exit status and stderr.
inline std::pair<int, std::string> run_command(const std::string& command) {
  const fs::path err = temp("stderr");
  const int status = std::system((command + " >/dev/null 2>" + err.string()).c_str());
  const std::string text = read(err);
  fs::remove(err);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, text};
}

inline std::pair<int, std::string> run_dmcf(const std::string& args) {
  return run_command(std::string(DMCF_BINARY) + " " + args);
}

// A tiny DMCF model for particles at spacing 0.05 (r0 = 2 spacings), two scales.
inline const char* const kModel = R"(model:
  name: dmcf
  dim: 2
  layer_channels: [[4], [8, 4], [8]]
  strides: [1, 2]
  particle_radii: [0.1, 0.2]
  voxel_size: [0.05, 0.05, 0]
  dt: 0.0025
  out_scale: [6.25e-6, 6.25e-6, 0]
)";

// Removes a directory when the test binary exits.
struct RemoveAtExit {
  fs::path path;
  ~RemoveAtExit() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

// A tiny SPH data set (generated once per test binary): 2 train and 1 valid scene of 40 frames.
inline const std::string& tiny_data() {
  static const RemoveAtExit cleanup{temp("data")};
  static const std::string dir = [] {
    const fs::path cfg = temp("data.yaml"), out = temp("data");
    std::ofstream(cfg) << "dim: 2\nframes: 40\nseed: 5\nsolver: {spacing: 0.05, sound_speed: 30}\n"
                          "random:\n  splits: {train: 2, valid: 1}\n  fluid_size: [0.2, 0.4]\n  min_particles: 10\n";
    fs::remove_all(out);
    const auto [code, err] = run_dmcf("generate --config " + cfg.string() + " --out " + out.string());
    INFO(err);
    REQUIRE(code == 0);
    fs::remove(cfg);
    return out.string();
  }();
  return dir;
}

// The tiny model with the given train section (YAML lines indented by two spaces).
inline fs::path write_config(const std::string& name, const std::string& train) {
  const fs::path p = temp(name);
  std::ofstream(p) << kModel << "train:\n" << train;
  return p;
}

// An HDF5 data set of two trajectories of `frames` frames of n particles in 2D with random positions: the
// first with velocities, the second without (its velocities then come from the metadata's rule, if any); then
// trajectories of `more_frames` frames without velocities.
inline fs::path write_random(const std::string& name, int64_t frames, int64_t n, bool forward_difference,
                      const std::vector<int64_t>& more_frames = {}) {
  const fs::path dir = temp(name);
  fs::remove_all(dir);
  dmcf::data::Metadata md;
  md.dim = 2;
  md.dt = 0.01;
  md.roles = dmcf::data::lagrangebench_roles();
  md.forward_difference_velocity = forward_difference;
  auto writer = dmcf::data::make_writer(dmcf::data::Format::hdf5, dir.string(), md);
  writer->begin_split("train");
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0, 1);
  std::vector<int64_t> lengths = {frames, frames};
  lengths.insert(lengths.end(), more_frames.begin(), more_frames.end());
  for (std::size_t k = 0; k < lengths.size(); ++k) {
    dmcf::data::Trajectory t;
    t.key = int64_t(k);
    t.dim = 2;
    t.frames = lengths[k];
    t.particles = n;
    t.dt = md.dt;
    t.particle_type.assign(std::size_t(n), 0);
    t.position.resize(std::size_t(t.frames * n * 2));
    for (auto& x : t.position) x = u(rng);
    if (k == 0) {
      t.velocity.resize(t.position.size());
      for (auto& v : t.velocity) v = u(rng);
    }
    writer->write(t);
  }
  writer->end_split();
  writer->finish();
  return dir;
}

// What GNS cannot hold of the SPH data (tiny_data).
inline dmcf::data::WriteOptions gns_losses() {
  dmcf::data::WriteOptions o;
  using dmcf::data::Field;
  o.allow_loss = {Field::velocity, Field::boundary, Field::mass, Field::scene_id, Field::gravity};
  return o;
}


}  // namespace dmcf::train::test
