// Training scenes from a data set: a fraction of a split, the frame cache's eviction, and clips read on demand
// against the scenes in memory, for every format.
#include <ATen/ATen.h>
#include <catch2/catch.hpp>

#include <algorithm>
#include <filesystem>
#include <memory>

#include "data/dataset.h"
#include "scene/source.h"
#include "train/train_test_util.h"

namespace fs = std::filesystem;
using namespace dmcf::train::test;

TEST_CASE("load_split and open_source with a fraction read only the trajectories kept", "[train][data]") {
  // The fourth trajectory has one frame: a scene cannot be made of it, and a fraction of 1/2 never reads it.
  const fs::path dir = write_random("fraction", 5, 10, false, {5, 1});
  const auto ds = dmcf::data::open_dataset(dir.string());
  CHECK(dmcf::scene::load_split(ds, "train", {}, 0.5).size() == 2);
  CHECK(dmcf::scene::load_split(ds, "train", {}, 0.75).size() == 3);
  CHECK_THROWS_WITH(dmcf::scene::load_split(ds, "train", {}, 1.0), Catch::Contains("expected at least 2 frames"));
  const auto cache = std::make_shared<dmcf::scene::FrameCache>(1 << 20);
  CHECK(dmcf::scene::open_source(ds, "train", {}, 0.75, cache)->trajectories().size() == 3);
  CHECK_THROWS_WITH(dmcf::scene::open_source(ds, "train", {}, 1.0, cache),
                    Catch::Contains("expected at least 2 frames"));
  fs::remove_all(dir);
}

TEST_CASE("FrameCache: holds frames up to its budget, evicting the least recently used", "[train][data]") {
  const auto frame = [](std::size_t floats) {
    auto f = std::make_shared<dmcf::scene::FrameCache::Frame>();
    f->position.assign(floats, 1.f);
    return f;
  };
  dmcf::scene::FrameCache cache(3 * 400);  // three frames of 100 floats
  const auto a = cache.new_source(), b = cache.new_source();
  REQUIRE(a != b);
  for (int64_t f = 0; f < 3; ++f) cache.insert(a, 0, f, frame(100));
  CHECK(cache.stats().bytes == 1200);
  REQUIRE(cache.find(a, 0, 0));       // frame 0 becomes the most recently used
  CHECK_FALSE(cache.find(b, 0, 0));   // another source's frame 0 is another frame
  cache.insert(b, 0, 0, frame(100));  // evicts frame 1, the least recently used
  CHECK_FALSE(cache.find(a, 0, 1));
  CHECK(cache.find(a, 0, 0));
  CHECK(cache.find(a, 0, 2));
  CHECK(cache.find(b, 0, 0));
  cache.insert(a, 0, 9, frame(301));  // larger than the whole budget: not held, nothing evicted
  CHECK_FALSE(cache.find(a, 0, 9));
  cache.insert(a, 0, 5, frame(200));  // needs two frames' room: the two least recently used go
  const auto s = cache.stats();
  CHECK(s.bytes == 1200);
  CHECK(s.evictions == 3);
  CHECK(s.hits == 4);
  CHECK(s.misses == 3);
  CHECK(cache.find(b, 0, 0));
  CHECK(cache.find(a, 0, 5));
  CHECK_FALSE(cache.find(a, 0, 0));
  dmcf::scene::FrameCache none(0);
  none.insert(a, 0, 0, frame(1));
  CHECK_FALSE(none.find(a, 0, 0));
}

namespace {

// Clips of `disk` against the trajectories of `memory`: the index, and for several frame ranges the positions
// of every frame and the velocities from the first frame asked for, the boundary and gravity, bit for bit.
void check_clips(const dmcf::scene::SceneSource& memory, const dmcf::scene::SceneSource& disk) {
  REQUIRE(disk.trajectories().size() == memory.trajectories().size());
  for (std::size_t k = 0; k < memory.trajectories().size(); ++k) {
    const auto& m = memory.trajectories()[k];
    const auto& d = disk.trajectories()[k];
    INFO(m.name);
    CHECK(d.name == m.name);
    CHECK(d.frames == m.frames);
    CHECK(d.first_frame == m.first_frame);
    CHECK(d.particles == m.particles);
    CHECK(d.dim == m.dim);
    CHECK(d.dt == m.dt);
    const auto whole = memory.clip(k, 0, m.frames);
    REQUIRE(whole.offset == 0);
    const dmcf::scene::Scene& s = *whole.scene;
    for (const auto& [first, end] : std::vector<std::pair<int64_t, int64_t>>{
             {0, 2}, {1, 3}, {m.frames / 2, m.frames / 2 + 3}, {m.frames - 4, m.frames}, {0, m.frames}}) {
      INFO("frames " << first << " to " << end);
      const auto c = disk.clip(k, first, end);
      const dmcf::scene::Scene& p = *c.scene;
      REQUIRE(c.offset <= first);
      REQUIRE(c.offset + p.frames() >= end);
      CHECK(p.name == s.name);
      CHECK(at::equal(p.positions, s.positions.slice(0, c.offset, c.offset + p.frames())));
      const int64_t v = std::max(first, m.first_frame);
      CHECK(at::equal(p.velocities.slice(0, v - c.offset, end - c.offset), s.velocities.slice(0, v, end)));
      CHECK(at::equal(p.boundary, s.boundary));
      CHECK(at::equal(p.boundary_normals, s.boundary_normals));
      CHECK(at::equal(p.gravity, s.gravity));
      CHECK(at::equal(p.fluid_index, s.fluid_index));
    }
  }
}

}  // namespace

TEST_CASE("open_source: clips read on demand equal the scenes in memory, for HDF5, LagrangeBench, GNS and DMCF "
          "data", "[train][data]") {
  const fs::path cache_root = temp("hdf5-cache");
  const RemoveAtExit cleanup{cache_root};
  const fs::path gns = temp("gns");
  const RemoveAtExit gns_cleanup{gns};
  fs::remove_all(gns);
  const auto tiny = dmcf::data::open_dataset(tiny_data());
  dmcf::data::convert_dataset(tiny, gns.string(), dmcf::data::Format::gns, {}, gns_losses());
  struct Case {
    std::string path, split;
    int dim;
    double dt;  // for data that states none
  };
  const std::string external = DMCF_EXTERNAL_DIR;
  for (const Case& c : {Case{tiny_data(), "train", 2, 0}, Case{tiny_data(), "valid", 2, 0},
                        Case{external + "/lagrangebench", "train", 3, 0}, Case{gns.string(), "train", 2, 0},
                        Case{external + "/dmcf/canyon.msgpack.zst", "canyon", 3, 0.02}}) {
    INFO(c.path << " split " << c.split);
    const auto ds = dmcf::data::open_dataset(c.path);
    const dmcf::scene::SceneOptions options{{}, c.dim, c.dt};
    const auto memory = dmcf::scene::open_source(ds, c.split, options, 1.0, nullptr);
    const auto copy = dmcf::data::hdf5_copy(ds, cache_root.string());
    CHECK(copy.format == dmcf::data::Format::hdf5);
    // A cache of a few frames (clips read from the file, in part from the cache), and one that holds whole
    // chunks of frames (reads widened to the chunks they decode).
    for (const uint64_t budget : {uint64_t(64) << 10, uint64_t(64) << 20}) {
      INFO("cache " << budget << " bytes");
      const auto cache = std::make_shared<dmcf::scene::FrameCache>(budget);
      const auto disk = dmcf::scene::open_source(copy, c.split, options, 1.0, cache);
      check_clips(*memory, *disk);
      CHECK(cache->stats().hits > 0);
    }
  }
  // Only HDF5 is read on demand.
  CHECK_THROWS_AS(dmcf::scene::open_source(dmcf::data::open_dataset(gns.string()), "train", {}, 1.0,
                                           std::make_shared<dmcf::scene::FrameCache>(0)),
                  std::logic_error);
}
