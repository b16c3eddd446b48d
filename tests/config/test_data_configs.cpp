// Every generator config in configs/data works as shipped: each fixed scene passes the generator's checks over
// all of the config's frames (as `dmcf generate` runs it), and each random recipe generates a scene per split
// through the generator for a few frames. One test case per config with fixed scenes, so that ctest runs them
// side by side and names the config that fails.
#include <catch2/catch.hpp>

#include <filesystem>
#include <set>
#include <string>
#include <unistd.h>

#include "data/dataset.h"
#include "sph/generate.h"

using namespace dmcf::sph;
namespace fs = std::filesystem;

namespace {

const fs::path kDataConfigs = fs::path(DMCF_SOURCE_DIR) / "configs" / "data";
const std::string kCasePrefix = "configs/data/";

// Every fixed scene of `file`, or only scene `only` (for configs whose scenes take minutes each).
void fixed_scenes_pass(const std::string& file, int only = -1) {
  const GeneratorConfig c = load_config((kDataConfigs / file).string());
  REQUIRE(!c.scenes.empty());
  REQUIRE(only < int(c.scenes.size()));
  for (std::size_t k = 0; k < c.scenes.size(); ++k) {
    if (only >= 0 && int(k) != only) continue;
    const FixedScene& f = c.scenes[k];
    dmcf::data::Trajectory t;
    const SceneOutcome res = run_scene(f.scene, c, 0, t);
    INFO(file << ": scene '" << f.scene.name << "' failed at frame " << res.failed_frame << ": " << res.reason);
    CHECK(res.ok);
  }
}

}  // namespace

#define FIXED_SCENES_CASE(file)                                                                          \
  TEST_CASE("configs/data/" file ": every fixed scene passes the generator's checks over all frames", \
            "[configs]") {                                                                               \
    fixed_scenes_pass(file);                                                                             \
  }

// One test case per scene: ctest runs them side by side.
#define FIXED_SCENE_CASE(file, k, n)                                                                        \
  TEST_CASE("configs/data/" file ": fixed scene " #k " of " #n " passes the generator's checks over all frames", \
            "[configs]") {                                                                                  \
    fixed_scenes_pass(file, k);                                                                             \
  }

FIXED_SCENES_CASE("column_1d.yaml")
FIXED_SCENES_CASE("dam_break_2d.yaml")
FIXED_SCENES_CASE("demo.yaml")
FIXED_SCENES_CASE("drops.yaml")
FIXED_SCENES_CASE("hydrostatic_10cm.yaml")
FIXED_SCENES_CASE("hydrostatic_25cm.yaml")
FIXED_SCENE_CASE("wbc_sph_2d.yaml", 0, 4)
FIXED_SCENE_CASE("wbc_sph_2d.yaml", 1, 4)
FIXED_SCENE_CASE("wbc_sph_2d.yaml", 2, 4)
FIXED_SCENE_CASE("wbc_sph_2d.yaml", 3, 4)

TEST_CASE("configs/data/wbc_sph_2d.yaml: its 4 fixed scenes are the ones tested one by one", "[configs]") {
  CHECK(load_config((kDataConfigs / "wbc_sph_2d.yaml").string()).scenes.size() == 4);
}

TEST_CASE("configs/data: every config with fixed scenes has its test case here", "[configs]") {
  std::set<std::string> cases;  // the config file each "configs/data/FILE: ..." test case names
  for (const auto& tc : Catch::getRegistryHub().getTestCaseRegistry().getAllTests())
    if (tc.name.rfind(kCasePrefix, 0) == 0)
      cases.insert(tc.name.substr(kCasePrefix.size(), tc.name.find(':') - kCasePrefix.size()));
  int configs = 0;
  for (const auto& e : fs::directory_iterator(kDataConfigs)) {
    if (e.path().extension() != ".yaml") continue;
    ++configs;
    const std::string name = e.path().filename().string();
    INFO(name);
    CHECK(load_config(e.path().string()).scenes.empty() != bool(cases.count(name)));
  }
  CHECK(configs >= 8);
}

TEST_CASE("configs/data: every random recipe generates a scene per split (4 frames each)", "[configs]") {
  int recipes = 0;
  for (const auto& e : fs::directory_iterator(kDataConfigs)) {
    if (e.path().extension() != ".yaml") continue;
    GeneratorConfig c = load_config(e.path().string());
    if (!c.random) continue;
    ++recipes;
    INFO(e.path().filename().string());
    c.frames = 4;
    c.scenes.clear();
    for (auto& split : c.random->splits) split.second = 1;
    const fs::path out = fs::temp_directory_path() / ("dmcf_configs_" + c.name + "_" + std::to_string(::getpid()));
    fs::remove_all(out);
    const GenerateSummary s = generate_dataset(c, out.string(), {});
    CHECK(s.scenes == long(c.random->splits.size()));
    const dmcf::data::DataSet ds = dmcf::data::open_dataset(out.string());
    CHECK(ds.splits.size() == c.random->splits.size());
    fs::remove_all(out);
  }
  CHECK(recipes >= 2);
}
