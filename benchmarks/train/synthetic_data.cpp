// Writes a synthetic 2D data set fast, for the data-loading benchmark (bench_data.sh): LagrangeBench's layout
// (train.h5 and valid.h5 with one group per trajectory holding position [T, N, 2] float32, contiguous as h5py
// writes it, and particle_type [N] = 0, fluid; metadata.json beside), no SPH solver. The particles sit on a
// lattice of spacing 0.01 m and sway smoothly, so that a model trained on the demo's scale finds neighbours.
//
//   build/bin/bench_synthetic_data --out DIR [--trajectories N] [--frames T] [--particles P]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "data/hdf5_handle.h"

namespace {

namespace h5 = dmcf::data::h5;

void write_split(const std::string& file, int trajectories, hsize_t frames, hsize_t particles, int seed) {
  h5::quiet_errors();
  const h5::Handle f(H5Fcreate(file.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose,
                     file + ": cannot create");
  const std::vector<std::int64_t> types(particles, 0);
  std::vector<float> x(frames * particles * 2);
  const hsize_t side = hsize_t(std::ceil(std::sqrt(double(particles))));
  for (int k = 0; k < trajectories; ++k) {
    for (hsize_t t = 0; t < frames; ++t)
      for (hsize_t i = 0; i < particles; ++i) {
        const double phase = 0.1 * double(i % 97) + double(k + seed), time = 0.02 * double(t);
        x[(t * particles + i) * 2] = float(0.01 * double(i % side + 1) + 0.002 * std::sin(time + phase));
        x[(t * particles + i) * 2 + 1] = float(0.01 * double(i / side + 1) + 0.002 * std::cos(1.3 * time + phase));
      }
    char name[16];
    std::snprintf(name, sizeof name, "%05d", k);
    const h5::Handle g(H5Gcreate2(f.get(), name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
                       file + ": cannot create group " + name);
    h5::write_dataset(g.get(), "position", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, x.data(), {frames, particles, 2}, file);
    h5::write_dataset(g.get(), "particle_type", H5T_STD_I64LE, H5T_NATIVE_INT64, types.data(), {particles}, file);
    std::fprintf(stderr, "\r%s: %d/%d trajectories", file.c_str(), k + 1, trajectories);
  }
  std::fprintf(stderr, "\n");
}

}  // namespace

int main(int argc, char** argv) {
  std::string out;
  int trajectories = 168;
  long frames = 1000, particles = 6000;
  for (int i = 1; i < argc; ++i) {
    const auto next = [&] { return i + 1 < argc ? argv[++i] : (char*)""; };
    if (!std::strcmp(argv[i], "--out")) out = next();
    else if (!std::strcmp(argv[i], "--trajectories")) trajectories = std::atoi(next());
    else if (!std::strcmp(argv[i], "--frames")) frames = std::atol(next());
    else if (!std::strcmp(argv[i], "--particles")) particles = std::atol(next());
    else out.clear(), i = argc;
  }
  if (out.empty() || trajectories < 1 || frames < 2 || particles < 1) {
    std::fprintf(stderr, "usage: bench_synthetic_data --out DIR [--trajectories N] [--frames T] [--particles P]\n");
    return 2;
  }
  try {
    std::filesystem::create_directories(out);
    write_split(out + "/train.h5", trajectories, hsize_t(frames), hsize_t(particles), 0);
    write_split(out + "/valid.h5", 1, hsize_t(frames), hsize_t(particles), 1000);
    std::ofstream(out + "/metadata.json") << "{\"dim\": 2, \"dt\": 0.0025, \"sequence_length\": " << frames
                                          << ", \"bounds\": [[0, 1], [0, 1]], \"default_connectivity_radius\": 0.0225}\n";
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_synthetic_data: %s\n", e.what());
    return 1;
  }
  return 0;
}
