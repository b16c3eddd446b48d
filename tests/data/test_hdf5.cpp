// HDF5: the real LagrangeBench sample and our extras.
#include "data/dataset.h"
#include "data/formats.h"
#include "data_test_util.h"

using namespace dmcf::data;
using namespace dmcf::data::test;

TEST_CASE("the real LagrangeBench files read as they are", "[data]") {
  const DataSet ds = open_dataset(external("lagrangebench"));
  CHECK(ds.format == Format::hdf5);
  REQUIRE(ds.splits.size() == 3);
  CHECK(ds.splits[0].name == "train");
  CHECK(ds.splits[1].name == "valid");
  CHECK(ds.splits[2].name == "test");
  CHECK(ds.metadata.dim == 3);
  CHECK(ds.metadata.dt == 0.005);
  CHECK(ds.metadata.connectivity_radius == 3.0);
  CHECK(ds.metadata.bounds.size() == 3);
  CHECK(ds.metadata.roles.at(0) == Role::fluid);  // no role table: the LagrangeBench meaning
  CHECK(ds.metadata.extra["solver"] == "JAXMD");
  const std::int64_t frames[] = {1214, 405, 405};
  for (int s = 0; s < 3; ++s) {
    auto r = ds.open(ds.splits[std::size_t(s)]);
    Trajectory t;
    REQUIRE(r->next(t));
    CHECK(t.frames == frames[s]);
    CHECK(t.particles == 3);
    CHECK(t.dim == 3);
    CHECK(t.position.size() == std::size_t(frames[s]) * 9);
    CHECK(t.particle_type == std::vector<std::int64_t>{0, 0, 0});
    for (float x : t.position) REQUIRE((x >= 0.0f && x <= 5.0f));
    CHECK_FALSE(r->next(t));
  }
}

TEST_CASE("HDF5 write and read keep our extras", "[data]") {
  TempDir dir;
  Metadata md;
  md.dim = 2;
  md.roles = {{0, Role::fluid}, {1, Role::static_boundary}};
  Trajectory t = make_trajectory(42, 2, 7, 9, {0, 1});
  t.velocity.assign(t.position.size(), -1.25f);
  t.gravity = {0.0f, -9.81f};
  t.dt = 0.01;
  t.boundary_position = {0, 0, 1, 0};
  t.boundary_normal = {0, 1, 0, 1};
  t.mass.assign(9, 2.0f);
  t.viscosity.assign(9, 0.1f);
  t.scene_id = "scene-3";
  auto w = make_writer(Format::hdf5, dir.str(), md);
  w->begin_split("valid");
  w->write(t);
  w->end_split();
  w->finish();
  const DataSet ds = open_dataset(dir / "valid.h5");
  CHECK(ds.metadata.roles.at(1) == Role::static_boundary);
  auto r = ds.open(ds.splits.at(0));
  Trajectory b;
  REQUIRE(r->next(b));
  CHECK(b.key == 42);
  CHECK(b.position == t.position);
  CHECK(b.particle_type == t.particle_type);
  CHECK(b.velocity == t.velocity);
  CHECK(b.gravity == t.gravity);
  CHECK(b.dt == 0.01);
  CHECK(b.boundary_position == t.boundary_position);
  CHECK(b.boundary_normal == t.boundary_normal);
  CHECK(b.mass == t.mass);
  CHECK(b.viscosity == t.viscosity);
  CHECK(b.scene_id == "scene-3");
  // A header-only read skips the bulk arrays but keeps the shapes.
  auto h = ds.open(ds.splits.at(0), ReadOptions{false});
  Trajectory s;
  REQUIRE(h->next(s));
  CHECK(s.frames == 7);
  CHECK(s.particles == 9);
  CHECK(s.position.empty());
}
