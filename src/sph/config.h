// Generator configs (configs/data/*.yaml): the solver settings, the failure limits, fixed scenes and the
// random WBC-SPH-like scene recipe. Every key is checked; an unknown key is an error naming the nearest valid one.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "sph/geometry.h"
#include "sph/solver.h"

namespace dmcf::sph {

// When a simulated scene is discarded and re-seeded (sph.md 2: expect failures).
struct Limits {
  double max_density_error = 0.05;  // max |rho/rho0 - 1| (an impact at speed U briefly reaches about U / c0)
  double max_mean_density_error = 0.02;  // mean |rho/rho0 - 1| over the fluid
  double max_mach = 0.3;            // max speed / c0
  double energy_rise = 0.05;        // rise of total energy above its minimum, relative to the scene's scale
  int max_attempts = 20;            // seeds tried per scene before giving up
};

// The random recipe: 1-3 fluid boxes/balls, 0-3 obstacles (rotated boxes, balls), random gravity.
struct RandomRecipe {
  std::vector<std::pair<std::string, long>> splits;  // scene counts per split, in config order
  std::array<long, 2> fluids{1, 3};
  std::array<double, 2> fluid_size{0.1, 0.5};
  std::array<long, 2> obstacles{0, 3};
  std::array<double, 2> obstacle_size{0.05, 0.3};
  std::array<double, 2> gravity{0, 1.5 * 9.81};  // magnitude range; the direction is uniform
  long min_particles = 1;                        // fewer fluid particles: the layout is drawn again
};

struct FixedScene {
  std::string split;
  Scene scene;
};

struct GeneratorConfig {
  std::string file;  // for messages
  std::string name;
  int dim = 2;
  std::uint64_t seed = 0;
  long frames = 100;        // stored frames per trajectory, the initial state included
  double frame_dt = 0.0025;
  std::array<std::array<double, 2>, 3> domain{};
  bool walls = true;
  double connectivity_radius = 0;  // metadata for the learned models; 0: 2.25 spacings
  SolverParams solver;
  Limits limits;
  std::optional<RandomRecipe> random;
  std::vector<FixedScene> scenes;
};

// Throws std::runtime_error "FILE:LINE: ..." naming the key, what was expected and what was found.
GeneratorConfig load_config(const std::string& file);
GeneratorConfig parse_config(const std::string& yaml, const std::string& file);

// The splits in writing order: train, valid, test first, then others in config order.
std::vector<std::string> split_names(const GeneratorConfig& c);

// A random scene of the recipe; the same seed gives the same scene.
Scene sample_random_scene(const GeneratorConfig& c, std::uint64_t seed);

// The seed of scene `index` of `split` at attempt `attempt` (attempts re-seed discarded scenes).
std::uint64_t scene_seed(std::uint64_t seed, const std::string& split, long index, int attempt);

}  // namespace dmcf::sph
