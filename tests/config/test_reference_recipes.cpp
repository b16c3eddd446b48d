// The training recipes of the reference configs: each config's effective training settings (the file read over
// the defaults) against a table written from the reference implementation's configs (tum-pbs/DMCF:
// configs/WBC-SPH.yml, WaterRamps.yml, Liquid3d.yml, cconv.yml, other/pointnet.yml; the paper's appendix).
#include <catch2/catch.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "config/config.h"

namespace {

using Noise = dmcf::config::TrainConfig::Noise;

struct Recipe {
  std::string config;
  int64_t iterations;                  // the reference's epochs x iterations per epoch
  int64_t batch_size;
  std::vector<double> lr;              // optimizer.lr_values
  std::vector<int64_t> lr_boundaries;  // optimizer.lr_boundaries
  std::vector<double> window;          // windows
  std::vector<int64_t> window_boundaries;
  std::vector<double> wmax;            // max_warm_up
  std::vector<int64_t> wmax_boundaries;
  double max_density_error;            // max_dens_err (only read with a pre-rollout)
  double noise_std;                    // augment.jitter_inp.channels.pos, per axis
  bool rotation;                       // augment.rotate about rot_axis 1 (y)
  double loss_fac, loss_gamma, loss_neighbor_scale;
  std::vector<double> gravity;         // grav for data without gravity; WBC-SPH's data carry it per scene
  int64_t validation_steps;            // valid.time_end frames: the steps after the first
};

const std::vector<double> kHalving = {1e-3, 5e-4, 2.5e-4, 1.25e-4, 6.25e-5, 3.125e-5, 1.5625e-5};
const std::vector<int64_t> kHalvingAt = {20000, 25000, 30000, 35000, 40000, 45000};

const std::vector<Recipe> kRecipes = {
    {"wbc_sph.yaml", 50 * 1000, 2, kHalving, kHalvingAt, {3, 5}, {15000}, {0, 5, 10, 20}, {10000, 20000, 30000},
     0.2, 5e-4, false, 1000, 0.5, 0.0625, {}, 49},
    // The 20-step rollout training: 400 epochs of 100 iterations; the last learning rate is 1e-5, no halving.
    {"water_ramps.yaml", 400 * 100, 16, {1e-3, 5e-4, 2.5e-4, 1.25e-4, 6.25e-5, 3.125e-5, 1.5625e-5, 1e-5},
     {20000, 25000, 30000, 35000, 40000, 45000, 65000}, {3, 5, 10, 20}, {5000, 10000, 15000}, {0, 5, 10, 20},
     {20000, 25000, 30000}, 0.1, 0, false, 1000, 0.5, 0.0625, {0, -9.81}, 49},
    {"liquid3d.yaml", 50 * 1000, 8, kHalving, kHalvingAt, {2, 3}, {15000}, {0}, {}, 0.1, 1e-3, true, 128, 0.5,
     0.025, {0, -9.81, 0}, 9},
    {"cconv_wbc_sph.yaml", 50 * 1000, 2, kHalving, kHalvingAt, {2}, {}, {0}, {}, 0.2, 5e-4, false, 1000, 0.5,
     0.0625, {}, 49},
    {"pointnet_wbc_sph.yaml", 50 * 1000, 2, kHalving, kHalvingAt, {3, 5}, {15000}, {0}, {}, 0.2, 5e-4, false, 1000,
     0.5, 0.0625, {}, 49},
};

}  // namespace

TEST_CASE("reference configs train with the reference's recipe", "[train]") {
  for (const Recipe& r : kRecipes) {
    INFO(r.config);
    const dmcf::config::Config c = dmcf::config::load_config(std::string(DMCF_SOURCE_DIR) + "/configs/" + r.config);
    const dmcf::config::TrainConfig& t = c.train;
    CHECK(t.iterations == r.iterations);
    CHECK(t.batch_size == r.batch_size);
    CHECK(t.lr.values == r.lr);
    CHECK(t.lr.boundaries == r.lr_boundaries);
    CHECK(t.adam_eps == 1e-6);
    CHECK(t.window.values == r.window);
    CHECK(t.window.boundaries == r.window_boundaries);
    CHECK(t.time_blend == 200);
    CHECK(t.wmax.values == r.wmax);
    CHECK(t.wmax.boundaries == r.wmax_boundaries);
    CHECK(t.max_density_error == r.max_density_error);
    CHECK(t.noise == Noise::Jitter);  // on the first frame's positions
    CHECK(t.noise_std.value_or(-1) == r.noise_std);  // given: the default scales with the model's radius
    CHECK(t.rotation_augmentation == r.rotation);
    CHECK(t.loss_fac == r.loss_fac);
    CHECK(t.loss_gamma == r.loss_gamma);
    CHECK(t.loss_neighbor_scale == r.loss_neighbor_scale);
    CHECK(c.data.train_split == "train");
    CHECK(c.data.valid_split == "valid");
    CHECK(c.data.train_fraction == 1);
    CHECK(c.data.gravity == r.gravity);
    CHECK(t.validation_steps == r.validation_steps);
  }
}
