// Boundary samples for DMCF output: walls from the bounds, normals of static particles, the DMCF view of a
// GNS trajectory.
#include "data/boundary.h"
#include "data/dataset.h"
#include "data/formats.h"
#include "data_test_util.h"

using namespace dmcf::data;
using namespace dmcf::data::test;

TEST_CASE("walls around WaterRamps' bounds: 13 layers at 1/130 fill [0, 0.1] and [0.9, 1], 6084 points", "[data]") {
  std::vector<float> p, n;
  sample_walls({{0.1, 0.9}, {0.1, 0.9}}, WallSampling{}, p, n);
  REQUIRE(p.size() == 2 * 6084u);
  REQUIRE(n.size() == p.size());
  for (std::size_t i = 0; i < p.size(); i += 2) {
    const float x = p[i], y = p[i + 1];
    REQUIRE((x > 0 && x < 1 && y > 0 && y < 1));
    REQUIRE_FALSE((x > 0.1f && x < 0.9f && y > 0.1f && y < 0.9f));
    REQUIRE(std::abs(n[i]) + std::abs(n[i + 1]) == 1.0f);  // an axis unit vector
    // Into the box: a point left of the box (and not deeper below or above it) points +x.
    if (x < 0.1f && y > 0.1f && y < 0.9f) REQUIRE(n[i] == 1.0f);
    if (y > 0.9f && x > 0.1f && x < 0.9f) REQUIRE(n[i + 1] == -1.0f);
  }
  std::vector<float> p3, n3;
  sample_walls({{0, 1}, {0, 1}, {0, 1}}, WallSampling{2, 0.25}, p3, n3);
  CHECK(p3.size() == 3 * (8 * 8 * 8 - 4 * 4 * 4u));
  std::vector<float> none, none_n;
  sample_walls({{0, 1}, {0, 1}}, WallSampling{0, 0.1}, none, none_n);
  CHECK(none.empty());
  CHECK_THROWS_WITH(sample_walls({{0, 5}, {0, 5}, {0, 5}}, WallSampling{}, none, none_n),
                    Catch::Contains("wall sampling would create 34290776 points"));
}

TEST_CASE("estimated normals point out of a solid slab and vanish inside it", "[data]") {
  // A slab of 5 rows (y = 0..4 h) of 41 points at spacing h.
  const double h = 0.01;
  std::vector<float> pts;
  for (int row = 0; row < 5; ++row)
    for (int col = 0; col < 41; ++col) pts.push_back(float(col * h)), pts.push_back(float(row * h));
  const auto n = estimate_normals(pts, 2, h);
  const auto at = [&](int row, int col) { return std::size_t(2 * (row * 41 + col)); };
  CHECK(n[at(4, 20) + 1] == Approx(1.0).margin(1e-6));   // top row: up
  CHECK(n[at(0, 20) + 1] == Approx(-1.0).margin(1e-6));  // bottom row: down
  CHECK(n[at(2, 20)] == 0.0f);                           // middle: no preferred direction
  CHECK(n[at(2, 20) + 1] == 0.0f);
  CHECK(n[at(2, 0)] == Approx(-1.0).margin(1e-6));       // left edge: left
}

TEST_CASE("a GNS trajectory as DMCF: fluid particles, static ones as boundary, walls, forward velocities", "[data]") {
  Metadata md = gns_metadata(2, 3);
  Trajectory t = make_trajectory(0, 2, 3, 4, {5, 3});  // particles 1 and 3 are type 3 (kinematic)
  for (int f = 1; f < 3; ++f)
    for (int i : {1, 3})
      for (int d = 0; d < 2; ++d) t.position[std::size_t((f * 4 + i) * 2 + d)] = t.position[std::size_t(i * 2 + d)];
  WriteOptions walls;
  walls.walls = WallSampling{};
  const Trajectory d = fluid_and_boundary(t, md, walls);
  CHECK(d.particles == 2);
  CHECK(d.position[2] == t.position[4]);  // fluid particle 2 is DMCF particle 1
  CHECK(d.boundary_points() == 2 + 6084);
  CHECK(d.boundary_position[0] == t.position[2]);
  REQUIRE(d.velocity.size() == d.position.size());
  CHECK(d.velocity[0] == float((double(t.position[8]) - t.position[0]) / t.dt));  // frame 0 from frames 1 - 0
  CHECK(d.velocity[8] == d.velocity[4]);                                      // the last repeats the one before
  t.position[(2 * 4 + 3) * 2] += 0.01f;
  CHECK_THROWS_WITH(fluid_and_boundary(t, md, walls),
                    Catch::Contains("particle 3 (type 3, kinematic) moves in frame 2"));
}

TEST_CASE("GNS -> DMCF -> inspect: walls and ramps become boundary samples", "[data]") {
  TempDir dir;
  Trajectory t = make_trajectory(0, 2, 4, 6, {5});
  auto w = make_writer(Format::gns, dir / "gns", gns_metadata(2, 4));
  w->begin_split("train");
  w->write(t);
  w->end_split();
  w->finish();
  WriteOptions options;
  options.walls = WallSampling{1, 0.2};  // 0.8 / 0.2 = 4 inner cells, one layer: 6 x 6 - 4 x 4 = 20 points
  convert_dataset(open_dataset(dir / "gns"), dir / "dmcf", Format::dmcf, {}, options);
  const DataSet ds = open_dataset(dir / "dmcf");
  CHECK(ds.format == Format::dmcf);
  const SplitSummary s = summarize(ds, ds.splits.at(0));
  CHECK(s.boundary_max == 20);
  CHECK(s.types.at(5).total == 6);  // the fluid's type id stays (metadata.json's particle_roles)
  auto r = ds.open(ds.splits.at(0));
  Trajectory back;
  REQUIRE(r->next(back));
  CHECK(back.dim == 2);  // metadata.json says dim 2: the reader drops the files' z = 0
  CHECK(same_bits(back.position, t.position));
  const auto stored = read_dmcf_file(dir / "dmcf/train/sim_00000.msgpack.zst");
  CHECK(stored.at(0).dim == 3);
  CHECK(stored.at(0).position[2] == 0.0f);
}

TEST_CASE("default walls: for GNS sources only, and not for a periodic box", "[data]") {
  TempDir dir;
  Metadata md = gns_metadata(2, 3);
  auto w = make_writer(Format::gns, dir / "gns", md);
  w->begin_split("train");
  w->write(make_trajectory(0, 2, 3, 4, {5}));
  w->end_split();
  w->finish();
  convert_dataset(open_dataset(dir / "gns"), dir / "a", Format::dmcf);
  CHECK(summarize(open_dataset(dir / "a"), {"train", {dir / "a/train/sim_00000.msgpack.zst"}}).boundary_max == 6084);
  // The same data as HDF5 (no walls added), then to DMCF: still none.
  convert_dataset(open_dataset(dir / "gns"), dir / "h5", Format::hdf5);
  convert_dataset(open_dataset(dir / "h5"), dir / "b", Format::dmcf);
  CHECK(summarize(open_dataset(dir / "b"), {"train", {dir / "b/train/sim_00000.msgpack.zst"}}).boundary_max == 0);
  md.extra["periodic_boundary_conditions"] = {true, true};
  auto p = make_writer(Format::gns, dir / "periodic", md);
  p->begin_split("train");
  p->write(make_trajectory(0, 2, 3, 4, {5}));
  p->end_split();
  p->finish();
  convert_dataset(open_dataset(dir / "periodic"), dir / "c", Format::dmcf);
  CHECK(summarize(open_dataset(dir / "c"), {"train", {dir / "c/train/sim_00000.msgpack.zst"}}).boundary_max == 0);
}
