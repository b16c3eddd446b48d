// Validation against physics (sph.md 3) at coarse sizes that run in seconds.
#include <catch2/catch.hpp>
#include <omp.h>

#include <cmath>
#include <cstring>

#include "sph/generate.h"
#include "sph/solver.h"
#include "sph/validation.h"
#include "sph_test_util.h"

using namespace dmcf::sph;

namespace {

// A tank of width 0.2 m with H of water; gravity ramps up over 0.1 s.
GeneratorConfig tank(double H) {
  return test::config_from(R"(
dim: 2
domain: [[0, 0.2], [0, 0.4]]
solver: {spacing: 0.01, sound_speed: 55, artificial_viscosity: 0.1, gravity_ramp: 0.1}
scenes:
  - gravity: [0, -9.81]
    fluids: [{box: {min: [0, 0], max: [0.2, )" + std::to_string(H) + R"(]}}]
)");
}


}  // namespace

TEST_CASE("hydrostatic tank: pressure profile, rest and free surface after settling", "[sph]") {
  const double H = GENERATE(0.1, 0.25), g = 9.81;
  const GeneratorConfig c = tank(H);
  Simulation sim(c.scenes[0].scene, c.solver);
  const double surface0 = max_coordinate(sim.positions(), 2, 1);
  for (int f = 0; f < 160; ++f) REQUIRE(sim.advance(0.0025));  // 0.4 s: ramp and settling
  const auto x = sim.positions();
  const double error = hydrostatic_pressure_error(sim, c.solver.rho0, g, H);
  const Diagnostics d = sim.diagnostics();
  INFO("H " << H << ": L2 pressure error " << error << ", max speed " << d.max_speed);
  CHECK(error < 0.03);
  CHECK(d.max_speed < 0.01 * std::sqrt(g * H));
  CHECK(std::abs(max_coordinate(x, 2, 1) - surface0) < 0.5 * c.solver.dx);
  CHECK(d.in_solid == 0);
  CHECK(d.outside == 0);
}

TEST_CASE("dam break front follows Koshizuka & Oka within 10% up to T = 2.5", "[sph]") {
  // dx = 0.02 (10 x 20 particles); the same setup at dx = 0.01 is configs/data/dam_break_2d.yaml.
  const GeneratorConfig c = test::config_from(R"(
dim: 2
domain: [[0, 1.2], [0, 0.6]]
solver: {spacing: 0.02, sound_speed: 55, artificial_viscosity: 0.1}
scenes:
  - gravity: [0, -9.81]
    fluids: [{box: {min: [0, 0], max: [0.2, 0.4]}}]
)");
  const double a = 0.2, dx = c.solver.dx, tscale = std::sqrt(2 * 9.81 / a);
  Simulation sim(c.scenes[0].scene, c.solver);
  std::vector<double> T{0}, Z{(max_coordinate(sim.positions(), 2, 0) + 0.5 * dx) / a};
  while (T.back() < 2.5) {
    REQUIRE(sim.advance(0.0025));
    T.push_back(sim.time() * tscale);
    Z.push_back((max_coordinate(sim.positions(), 2, 0) + 0.5 * dx) / a);
  }
  const double experiment[][2] = {{0, 1.0},        {0.381, 1.111}, {0.769, 1.252}, {1.153, 1.505},
                                  {1.537, 1.892}, {1.935, 2.241}, {2.323, 2.615}};
  for (const auto& e : experiment) {
    std::size_t i = 1;
    while (T[i] < e[0]) ++i;
    const double w = (e[0] - T[i - 1]) / (T[i] - T[i - 1]);
    const double z = e[0] == 0 ? Z[0] : Z[i - 1] + w * (Z[i] - Z[i - 1]);
    INFO("T " << e[0] << ": Z " << z << " against " << e[1]);
    CHECK(std::abs(z / e[1] - 1) < 0.10);
  }
}

TEST_CASE("two drops colliding without gravity and walls conserve momentum to rounding", "[sph]") {
  const GeneratorConfig c = test::config_from(R"(
dim: 2
walls: false
solver: {spacing: 0.01, sound_speed: 55, artificial_viscosity: 0.1}
scenes:
  - fluids:
      - {ball: {center: [0.38, 0.5], radius: 0.06}, velocity: [1.0, 0.1]}
      - {ball: {center: [0.62, 0.52], radius: 0.05}, velocity: [-1.5, 0]}
)");
  Simulation sim(c.scenes[0].scene, c.solver);
  const Vec3 p0 = sim.momentum();
  const double scale = std::hypot(p0[0], p0[1]);
  double worst = 0, max_error = 0;
  for (int f = 0; f < 40; ++f) {
    REQUIRE(sim.advance(0.0025));
    const Vec3 p = sim.momentum();
    worst = std::max(worst, std::hypot(p[0] - p0[0], p[1] - p0[1]) / scale);
    max_error = std::max(max_error, sim.diagnostics().max_density_error);
  }
  CHECK(worst < 1e-10);
  CHECK(max_error > 1e-3);  // they did collide
}

TEST_CASE("same scene and seed give bit-identical trajectories for any thread count", "[sph]") {
  // Thousands of particles, enough for the solver to use threads.
  const GeneratorConfig c = test::config_from(R"(
dim: 2
frames: 8
solver: {spacing: 0.0125, sound_speed: 55}
random:
  splits: {train: 1}
  fluids: [3, 3]
  fluid_size: [0.5, 0.5]
  obstacles: [1, 1]
)");
  const Scene scene = sample_random_scene(c, scene_seed(7, "train", 0, 0));
  const auto run = [&](int threads) {
    omp_set_num_threads(threads);
    dmcf::data::Trajectory t;
    REQUIRE(run_scene(scene, c, 0, t).ok);
    return t;
  };
  const auto a = run(2), b = run(2), single = run(1);
  omp_set_num_threads(2);
  const ParticleSetup setup = sample_scene(scene, c.solver.dx, c.solver.wall_layers);
  REQUIRE((setup.fluid.size() + setup.wall.size()) / 2 >= 2048);
  REQUIRE(a.position.size() == b.position.size());
  CHECK(std::memcmp(a.position.data(), b.position.data(), a.position.size() * 4) == 0);
  CHECK(std::memcmp(a.velocity.data(), b.velocity.data(), a.velocity.size() * 4) == 0);
  CHECK(std::memcmp(a.position.data(), single.position.data(), a.position.size() * 4) == 0);
  // The scene moved: identical outputs are not those of a frozen state.
  CHECK(a.position[a.position.size() - 1] != a.position[std::size_t(a.particles) * 2 - 1]);
}

TEST_CASE("1D column on two boundary particles and a small 3D tank stay at rest", "[sph]") {
  const GeneratorConfig c1 = test::config_from(R"(
dim: 1
domain: [[0, 0.5]]
solver: {spacing: 0.01, sound_speed: 55, wall_layers: 2, gravity_ramp: 0.05}
scenes: [{gravity: [-9.81], fluids: [{box: {min: [0], max: [0.1]}}]}]
)");
  const GeneratorConfig c3 = test::config_from(R"(
dim: 3
domain: [[0, 0.2], [0, 0.2], [0, 0.2]]
solver: {spacing: 0.025, sound_speed: 30, gravity_ramp: 0.05}
scenes: [{gravity: [0, 0, -9.81], fluids: [{box: {min: [0, 0, 0], max: [0.2, 0.2, 0.1]}}]}]
)");
  for (const GeneratorConfig* c : {&c1, &c3}) {
    Simulation sim(c->scenes[0].scene, c->solver);
    const double top0 = max_coordinate(sim.positions(), c->dim, c->dim - 1);
    for (int f = 0; f < 80; ++f) REQUIRE(sim.advance(0.0025));
    const Diagnostics d = sim.diagnostics();
    INFO(c->dim << "D: max speed " << d.max_speed << ", density error " << d.max_density_error);
    CHECK(d.finite);
    CHECK(d.in_solid == 0);
    CHECK(d.max_speed < 0.01 * std::sqrt(9.81 * 0.1));
    CHECK(std::abs(max_coordinate(sim.positions(), c->dim, c->dim - 1) - top0) < 0.5 * c->solver.dx);
  }
}
