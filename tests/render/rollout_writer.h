// Writes small rollout.h5 files for the render tests, well-formed or not (the layout `dmcf rollout` writes).
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <cstdio>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace render_test {

struct Traj {
  std::vector<float> position;                    // [T, N, dim]
  std::optional<std::vector<float>> ground_truth; // [T, N, dim]
  std::vector<std::uint8_t> fluid;                // [N]
  std::vector<float> boundary;                    // [Nb, dim]
  std::size_t T = 0, N = 0;
  bool write_position = true;
};

inline void write_dataset(hid_t g, const char* name, hid_t type, std::vector<hsize_t> dims, const void* data) {
  const hid_t space = H5Screate_simple(int(dims.size()), dims.data(), nullptr);
  const hid_t d = H5Dcreate2(g, name, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (d < 0) throw std::runtime_error(std::string("cannot create dataset ") + name);
  std::size_t n = 1;
  for (auto x : dims) n *= x;
  if (n && H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
    throw std::runtime_error(std::string("cannot write dataset ") + name);
  H5Dclose(d);
  H5Sclose(space);
}

// A rollout.h5 as `dmcf rollout` writes it (root dt, dim, model; groups 00000, ...).
inline void write_rollout(const std::string& path, double dt, int dim, const std::vector<Traj>& trajs) {
  const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (f < 0) throw std::runtime_error("cannot create " + path);
  const hid_t scalar = H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate2(f, "dt", H5T_NATIVE_DOUBLE, scalar, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, H5T_NATIVE_DOUBLE, &dt);
  H5Aclose(a);
  a = H5Acreate2(f, "dim", H5T_NATIVE_INT, scalar, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, H5T_NATIVE_INT, &dim);
  H5Aclose(a);
  const hid_t str = H5Tcopy(H5T_C_S1);
  H5Tset_size(str, H5T_VARIABLE);
  const char* model = "test-model";
  a = H5Acreate2(f, "model", str, scalar, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, str, &model);
  H5Aclose(a);
  H5Tclose(str);
  H5Sclose(scalar);
  for (std::size_t i = 0; i < trajs.size(); ++i) {
    const Traj& t = trajs[i];
    char name[32];
    std::snprintf(name, sizeof name, "%05zu", i);
    const hid_t g = H5Gcreate2(f, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const hsize_t D = hsize_t(dim);
    if (t.write_position) write_dataset(g, "position", H5T_NATIVE_FLOAT, {t.T, t.N, D}, t.position.data());
    if (t.ground_truth) write_dataset(g, "ground_truth", H5T_NATIVE_FLOAT, {t.ground_truth->size() / (t.N * D), t.N, D}, t.ground_truth->data());
    std::vector<std::int64_t> types(t.N, 5);
    write_dataset(g, "particle_type", H5T_NATIVE_INT64, {t.N}, types.data());
    write_dataset(g, "fluid", H5T_NATIVE_UINT8, {t.N}, t.fluid.data());
    write_dataset(g, "boundary", H5T_NATIVE_FLOAT, {t.boundary.size() / D, D}, t.boundary.data());
    H5Gclose(g);
  }
  H5Fclose(f);
}

}  // namespace render_test
