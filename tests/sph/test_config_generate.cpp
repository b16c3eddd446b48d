#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <map>
#include <unistd.h>

#include "data/dataset.h"
#include "sph/generate.h"
#include "sph_test_util.h"

using namespace dmcf::sph;
namespace fs = std::filesystem;

namespace {

fs::path fresh_dir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("dmcf_sph_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  return p;
}

const char* const kTiny = R"(
dim: 2
frames: 6
solver: {spacing: 0.05, sound_speed: 30}
random:
  splits: {train: 2, test: 1}
  fluids: [1, 2]
  fluid_size: [0.2, 0.4]
  min_particles: 10
scenes:
  - name: tank
    split: test
    gravity: [0, -9.81]
    fluids: [{box: {min: [0, 0], max: [1, 0.2]}}]
)";

}  // namespace

TEST_CASE("config errors name the file, the line, the key, what was expected and what was found", "[sph]") {
  CHECK_THROWS_WITH(test::config_from("dim: 2\nsolver:\n  sond_speed: 3\nscenes: []\n"),
                    "test.yaml:3: unknown key 'solver.sond_speed'; the nearest valid key is 'sound_speed'");
  CHECK_THROWS_WITH(test::config_from("dim: 2\nframez: 3\n"),
                    "test.yaml:2: unknown key 'framez'; the nearest valid key is 'frames'");
  CHECK_THROWS_WITH(test::config_from("dim: 2\nframes: many\n"),
                    "test.yaml:2: key 'frames': expected an integer >= 1, found 'many'");
  CHECK_THROWS_WITH(test::config_from("dim: 2\nsolver: {kernel: cubic}\n"),
                    Catch::Contains("key 'solver.kernel': expected 'quintic' or 'wendland', found 'cubic'"));
  CHECK_THROWS_WITH(test::config_from("dim: 2\nscenes: [{fluids: [{box: {min: [0, 0]}}]}]\n"),
                    Catch::Contains("key 'scenes[0].fluids[0].box': expected min and max"));
  CHECK_THROWS_WITH(test::config_from("dim: 2\n"), Catch::Contains("a list of scenes or a random recipe"));
  CHECK_THROWS_WITH(load_config("/nonexistent/x.yaml"), "/nonexistent/x.yaml: cannot open the config file");
}

TEST_CASE("every shipped config parses and the demo recipe stays small", "[sph]") {
  const fs::path dir = fs::path(DMCF_SOURCE_DIR) / "configs" / "data";
  int count = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() != ".yaml") continue;
    INFO(e.path());
    CHECK_NOTHROW(load_config(e.path().string()));
    ++count;
  }
  CHECK(count >= 8);
  // The demo's dam breaks: every split has a scene, each small enough for minutes of training.
  const GeneratorConfig demo = load_config((dir / "demo.yaml").string());
  CHECK(!demo.random);
  std::map<std::string, int> per_split;
  for (const FixedScene& f : demo.scenes) {
    INFO(f.scene.name);
    ++per_split[f.split];
    const auto n = sample_scene(f.scene, demo.solver.dx, demo.solver.wall_layers).fluid.size() / 2;
    CHECK(n >= 500);
    CHECK(n <= 1500);
    CHECK(std::hypot(f.scene.gravity[0], f.scene.gravity[1]) <= 1.5 * 9.81);
  }
  CHECK(per_split == std::map<std::string, int>{{"test", 1}, {"train", 6}, {"valid", 1}});
  CHECK_THROWS_WITH(sample_random_scene(demo, 1), Catch::Contains("no 'random' recipe"));
}

TEST_CASE("random scenes depend on the seed only", "[sph]") {
  const GeneratorConfig c = test::config_from(kTiny);
  const auto describe = [&](std::uint64_t seed) {
    const Scene s = sample_random_scene(c, seed);
    const auto p = sample_scene(s, c.solver.dx, c.solver.wall_layers);
    return std::make_pair(p.fluid, s.gravity);
  };
  CHECK(describe(3) == describe(3));
  CHECK(describe(3) != describe(4));
  CHECK(scene_seed(1, "train", 0, 0) != scene_seed(1, "valid", 0, 0));
  CHECK(scene_seed(1, "train", 0, 0) != scene_seed(1, "train", 0, 1));
  CHECK(split_names(c) == std::vector<std::string>{"train", "test"});
}

TEST_CASE("generate writes an HDF5 data set with boundary samples, gravity and statistics", "[sph]") {
  const GeneratorConfig c = test::config_from(kTiny);
  const fs::path out = fresh_dir("gen");
  GenerateOptions o;
  o.seed = 5;
  const GenerateSummary s = generate_dataset(c, out.string(), o);
  CHECK(s.scenes == 4);
  const dmcf::data::DataSet ds = dmcf::data::open_dataset(out.string());
  CHECK(ds.format == dmcf::data::Format::hdf5);
  CHECK(ds.metadata.dim == 2);
  CHECK(ds.metadata.dt == 0.0025);
  REQUIRE(ds.metadata.vel_std.size() == 2);
  CHECK(ds.metadata.acc_std[1] > 0);
  REQUIRE(ds.splits.size() == 2);
  std::vector<std::vector<float>> first;
  for (const auto& split : ds.splits) {
    auto reader = ds.open(split);
    dmcf::data::Trajectory t;
    while (reader->next(t)) {
      CHECK(t.frames == 6);
      CHECK(t.particles > 0);
      CHECK(t.gravity.size() == 2);
      REQUIRE(t.boundary_points() > 0);
      for (std::int64_t b = 0; b < t.boundary_points(); ++b)
        CHECK(std::hypot(t.boundary_normal[2 * b], t.boundary_normal[2 * b + 1]) == Approx(1).epsilon(1e-6));
      first.push_back(t.position);
    }
  }
  CHECK(first.size() == 4);

  // The same seed again: the same trajectories.
  const fs::path again = fresh_dir("gen_again");
  generate_dataset(c, again.string(), o);
  const dmcf::data::DataSet ds2 = dmcf::data::open_dataset(again.string());
  std::size_t k = 0;
  for (const auto& split : ds2.splits) {
    auto reader = ds2.open(split);
    dmcf::data::Trajectory t;
    while (reader->next(t)) CHECK(t.position == first.at(k++));
  }
  CHECK_THROWS_WITH(generate_dataset(c, out.string(), o), Catch::Contains("exists and is not an empty directory"));
  fs::remove_all(out);
  fs::remove_all(again);
}

TEST_CASE("failed scenes are discarded, logged and re-seeded, with no partial output when all fail", "[sph]") {
  GeneratorConfig c = test::config_from(kTiny);
  c.limits.max_density_error = 1e-12;  // every frame fails
  c.limits.max_attempts = 3;
  std::vector<std::string> log;
  GenerateOptions o;
  o.log = [&](const std::string& line) { log.push_back(line); };
  const fs::path out = fresh_dir("fail");
  CHECK_THROWS_WITH(generate_dataset(c, out.string(), o), Catch::Contains("all 3 attempts failed"));
  CHECK(log.size() == 3);
  CHECK_THAT(log.at(0), Catch::Contains("discarded train_0000 (attempt 1") && Catch::Contains("density error"));
  CHECK(!fs::exists(out));
  for (const auto& e : fs::directory_iterator(out.parent_path()))
    CHECK(e.path().filename().string().rfind(out.filename().string() + ".partial", 0) != 0);
}

TEST_CASE("each diagnostic limit fails a frame with its reason", "[sph]") {
  const GeneratorConfig c = test::config_from(kTiny);  // default limits, c0 = 30
  Diagnostics ok;
  ok.max_density_error = 0.01;
  ok.mean_density_error = 0.001;
  ok.max_speed = 1;
  ok.energy = 10;
  CHECK(check_frame(ok, c, 10, 100, true).empty());
  const auto fails = [&](auto change, const char* why) {
    Diagnostics d = ok;
    change(d);
    CHECK_THAT(check_frame(d, c, 10, 100, true), Catch::Contains(why));
  };
  fails([](Diagnostics& d) { d.finite = false; }, "NaN");
  fails([](Diagnostics& d) { d.step_limit = true; }, "CFL or force limit");
  fails([](Diagnostics& d) { d.max_density_error = 0.06; }, "density error 0.06 above the limit 0.05");
  fails([](Diagnostics& d) { d.mean_density_error = 0.03; }, "mean density error");
  fails([](Diagnostics& d) { d.max_speed = 10; }, "above max_mach");
  fails([](Diagnostics& d) { d.in_solid = 2; }, "2 fluid particles inside solids");
  fails([](Diagnostics& d) { d.outside = 1; }, "outside the box");
  fails([](Diagnostics& d) { d.energy = 16; }, "total energy rose");
  // During the gravity ramp the energy is not checked.
  Diagnostics ramp = ok;
  ramp.energy = 16;
  CHECK(check_frame(ramp, c, 10, 100, false).empty());
}
