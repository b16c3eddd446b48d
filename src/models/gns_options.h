// The hyperparameters of the GNS baseline (Sanchez-Gonzalez et al. 2020; shared/reference/formats.md 1.5);
// defaults are the WBC-SPH setting. Torch-free, for the config reader.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

namespace dmcf {

struct GnsOptions {
  int dim = 2;
  double dt = 0.0025;  // seconds per step; GNS itself works in position units per step
  // Edges within this radius (inclusive, self edges included). 2 particle spacings, GNS's neighbourhood on
  // its water data sets (about 13 neighbours at rest).
  double connectivity_radius = 0.02;
  // Per-axis statistics of the finite-difference velocities and accelerations in position units per step
  // (a data set's metadata.json); empty: mean 0, std 1 on every axis.
  std::vector<double> vel_mean, vel_std, acc_mean, acc_std;
  // [min, max] per axis: the clipped distances to them are node features; empty: no such feature.
  std::vector<std::pair<double, double>> bounds;
  int64_t latent = 128;
  int64_t hidden_layers = 2;  // per MLP, each `latent` wide
  int64_t message_passing_steps = 10;
  int64_t type_embedding = 16;
};

}  // namespace dmcf
