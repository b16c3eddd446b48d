// Conversions between the formats: what every writer writes reads back, 2D and 3D; what a format cannot hold is
// carried in metadata.json or refused; planar DMCF data converts back to 2D.
#include <cstring>

#include "data/dataset.h"
#include "data/formats.h"
#include "data_test_util.h"

using namespace dmcf::data;
using namespace dmcf::data::test;
using Catch::Contains;

namespace {

struct Read {
  Metadata md;
  std::map<std::string, std::vector<Trajectory>> splits;
};

Read read_all(const std::string& path) {
  const DataSet ds = open_dataset(path);
  Read out{ds.metadata, {}};
  for (const auto& s : ds.splits) {
    auto r = ds.open(s);
    Trajectory t;
    while (r->next(t)) out.splits[s.name].push_back(t);
  }
  return out;
}

void write_set(Format f, const std::string& dir, const Metadata& md,
               const std::map<std::string, std::vector<Trajectory>>& splits, const WriteOptions& options = {}) {
  auto w = make_writer(f, dir, md, options);
  for (const auto& [name, ts] : splits) {
    w->begin_split(name);
    for (const auto& t : ts) w->write(t);
    w->end_split();
  }
  w->finish();
}

// Trajectories of `frames` frames of type-5 particles in [0.1, 0.9]^dim, 2 in train and 1 in test.
std::map<std::string, std::vector<Trajectory>> fluid_splits(int dim, std::int64_t frames) {
  return {{"train", {make_trajectory(0, dim, frames, 6), make_trajectory(1, dim, frames, 5)}},
          {"test", {make_trajectory(0, dim, frames, 4, {5}, 7)}}};
}

void check_same_positions(const Read& a, const Read& b) {
  REQUIRE(a.splits.size() == b.splits.size());
  for (const auto& [name, ts] : a.splits) {
    INFO("split " << name);
    REQUIRE(b.splits.count(name));
    const auto& us = b.splits.at(name);
    REQUIRE(ts.size() == us.size());
    for (std::size_t k = 0; k < ts.size(); ++k) {
      CHECK(us[k].dim == ts[k].dim);
      CHECK(us[k].frames == ts[k].frames);
      CHECK(us[k].particle_type == ts[k].particle_type);
      CHECK(same_bits(us[k].position, ts[k].position));
    }
  }
}

}  // namespace

TEST_CASE("a 2D GNS data set converted to DMCF and back to GNS reads back as it was", "[data]") {
  TempDir dir;
  const Metadata md = gns_metadata(2, 5);
  write_set(Format::gns, dir / "gns", md, fluid_splits(2, 5));
  convert_dataset(open_dataset(dir / "gns"), dir / "dmcf", Format::dmcf);
  convert_dataset(open_dataset(dir / "dmcf"), dir / "back", Format::gns);
  const Read orig = read_all(dir / "gns"), back = read_all(dir / "back");
  CHECK(back.md.dim == 2);
  CHECK(back.md.bounds == md.bounds);
  CHECK(back.md.dt == md.dt);
  CHECK(back.md.connectivity_radius == md.connectivity_radius);
  CHECK(back.md.vel_mean == md.vel_mean);
  CHECK(back.md.vel_std == md.vel_std);
  CHECK(back.md.acc_mean == md.acc_mean);
  CHECK(back.md.acc_std == md.acc_std);
  check_same_positions(orig, back);
}

TEST_CASE("2D data converted to DMCF keeps its dim, bounds and statistics, and converts back to 2D", "[data]") {
  TempDir dir;
  Metadata md = gns_metadata(2, 4);
  md.roles = {{5, Role::fluid}};
  write_set(Format::hdf5, dir / "h5", md, fluid_splits(2, 4));
  convert_dataset(open_dataset(dir / "h5"), dir / "dmcf", Format::dmcf);
  const DataSet d = open_dataset(dir / "dmcf");
  CHECK(d.metadata.dim == 2);
  CHECK(d.metadata.bounds == md.bounds);
  CHECK(d.metadata.vel_mean == md.vel_mean);
  CHECK(d.metadata.acc_std == md.acc_std);
  // The files themselves are 3D with z = 0, as DMCF stores 2D data.
  const auto stored = read_dmcf_file(dir / "dmcf/train/sim_00000.msgpack.zst");
  REQUIRE(stored.size() == 1);
  CHECK(stored[0].dim == 3);
  CHECK(stored[0].position[2] == 0.0f);
  convert_dataset(d, dir / "back", Format::hdf5);
  const Read back = read_all(dir / "back");
  CHECK(back.md.dim == 2);
  CHECK(back.md.bounds == md.bounds);
  check_same_positions(read_all(dir / "h5"), back);
}

TEST_CASE("a planar DMCF data set without metadata.json (z = 0 throughout) converts to 2D", "[data]") {
  TempDir dir;
  fs::create_directories(dir / "dmcf/train");
  Trajectory t = make_trajectory(0, 3, 3, 4, {0});
  for (std::size_t i = 2; i < t.position.size(); i += 3) t.position[i] = 0;
  t.velocity.assign(t.position.size(), 0.25f);
  for (std::size_t i = 2; i < t.velocity.size(); i += 3) t.velocity[i] = 0;
  t.gravity = {0, -9.81f, 0};
  t.boundary_position = {0.5f, 0.05f, 0, 0.6f, 0.05f, 0};
  t.boundary_normal = {0, 1, 0, 0, 1, 0};
  write_dmcf_file(dir / "dmcf/train/a.msgpack.zst", t);
  convert_dataset(open_dataset(dir / "dmcf"), dir / "h5", Format::hdf5);
  const Read h5 = read_all(dir / "h5");
  CHECK(h5.md.dim == 2);
  const Trajectory& b = h5.splits.at("train").at(0);
  REQUIRE(b.dim == 2);
  CHECK(b.position.size() == 3 * 4 * 2u);
  CHECK(b.position[2] == t.position[3]);  // particle 1's x
  CHECK(b.velocity == std::vector<float>(3 * 4 * 2, 0.25f));
  CHECK(b.gravity == std::vector<float>{0, -9.81f});
  CHECK(b.boundary_position == std::vector<float>{0.5f, 0.05f, 0.6f, 0.05f});
  CHECK(b.boundary_normal == std::vector<float>{0, 1, 0, 1});
  // One z != 0 anywhere keeps the data set 3D.
  t.boundary_normal[5] = 0.5f;
  write_dmcf_file(dir / "dmcf/train/b.msgpack.zst", t);
  convert_dataset(open_dataset(dir / "dmcf"), dir / "h5b", Format::hdf5);
  CHECK(read_all(dir / "h5b").md.dim == 3);
}

namespace {

// A data set every format holds whole: particles of one fluid type, forward-difference velocities, one gravity,
// walls sampled from the bounds, one dt, statistics and an extra key in the metadata.
Metadata whole_metadata(int dim) {
  Metadata md = gns_metadata(dim, 4);
  md.roles = {{5, Role::fluid}};
  md.gravity.assign(std::size_t(dim), 0.0);
  md.gravity[1] = -9.81;
  md.sampled_walls = WallSampling{2, 0.1};
  md.forward_difference_velocity = true;
  md.extra["source"] = "round trip";
  return md;
}

std::map<std::string, std::vector<Trajectory>> whole_splits(const Metadata& md) {
  auto splits = fluid_splits(md.dim, md.frames);
  for (auto& [name, ts] : splits)
    for (auto& t : ts) complete_from_metadata(t, md);
  return splits;
}

void check_same(const Read& a, const Read& b) {
  CHECK(b.md.dim == a.md.dim);
  CHECK(b.md.dt == a.md.dt);
  CHECK(b.md.bounds == a.md.bounds);
  CHECK(b.md.connectivity_radius == a.md.connectivity_radius);
  CHECK(b.md.frames == a.md.frames);
  CHECK(b.md.vel_mean == a.md.vel_mean);
  CHECK(b.md.vel_std == a.md.vel_std);
  CHECK(b.md.acc_mean == a.md.acc_mean);
  CHECK(b.md.acc_std == a.md.acc_std);
  CHECK(b.md.gravity == a.md.gravity);
  REQUIRE(b.md.sampled_walls.has_value() == a.md.sampled_walls.has_value());
  if (a.md.sampled_walls) {
    CHECK(b.md.sampled_walls->layers == a.md.sampled_walls->layers);
    CHECK(b.md.sampled_walls->spacing == a.md.sampled_walls->spacing);
  }
  CHECK(b.md.forward_difference_velocity == a.md.forward_difference_velocity);
  CHECK(b.md.roles == a.md.roles);
  CHECK(b.md.extra["source"] == a.md.extra["source"]);
  check_same_positions(a, b);
  for (const auto& [name, ts] : a.splits)
    for (std::size_t k = 0; k < ts.size(); ++k) {
      INFO("split " << name << ", trajectory " << k);
      const Trajectory &t = ts[k], &u = b.splits.at(name).at(k);
      CHECK(u.key == t.key);
      CHECK(u.dt == t.dt);
      CHECK(same_bits(u.velocity, t.velocity));
      CHECK(same_bits(u.gravity, t.gravity));
      CHECK(same_bits(u.boundary_position, t.boundary_position));
      CHECK(same_bits(u.boundary_normal, t.boundary_normal));
    }
}

}  // namespace

TEST_CASE("every pair of formats round-trips a data set both hold, 2D and 3D", "[data]") {
  const Format formats[] = {Format::gns, Format::dmcf, Format::hdf5};
  for (int dim : {2, 3}) {
    const Metadata md = whole_metadata(dim);
    const auto splits = whole_splits(md);
    for (Format a : formats) {
      TempDir dir;
      write_set(a, dir / "a", md, splits);
      const Read orig = read_all(dir / "a");
      REQUIRE(orig.splits.at("train").at(0).boundary_points() > 0);
      for (Format b : formats) {
        INFO(dim << "D, " << format_name(a) << " -> " << format_name(b) << " -> " << format_name(a));
        const std::string there = dir / ("to_" + std::string(format_name(b)));
        const std::string back = there + "_back";
        convert_dataset(open_dataset(dir / "a"), there, b);
        check_same(orig, read_all(there));
        convert_dataset(open_dataset(there), back, a);
        check_same(orig, read_all(back));
      }
    }
  }
}

TEST_CASE("GNS -> DMCF -> GNS: the sampled walls and forward differences stay implicit", "[data]") {
  TempDir dir;
  const Metadata md = gns_metadata(3, 4);
  write_set(Format::gns, dir / "gns", md, fluid_splits(3, 4));
  WriteOptions walls;
  walls.walls = WallSampling{1, 0.2};
  convert_dataset(open_dataset(dir / "gns"), dir / "dmcf", Format::dmcf, {}, walls);
  const Read dmcf = read_all(dir / "dmcf");
  CHECK(dmcf.md.sampled_walls.has_value());
  CHECK(dmcf.md.forward_difference_velocity);
  convert_dataset(open_dataset(dir / "dmcf"), dir / "back", Format::gns);
  const Read back = read_all(dir / "back");
  check_same_positions(read_all(dir / "gns"), back);
  // The GNS reader makes the walls and velocities again from what metadata.json says.
  const Trajectory &d = dmcf.splits.at("train").at(1), &g = back.splits.at("train").at(1);
  CHECK(g.boundary_points() == 6 * 6 * 6 - 4 * 4 * 4);
  CHECK(same_bits(g.boundary_position, d.boundary_position));
  CHECK(same_bits(g.boundary_normal, d.boundary_normal));
  CHECK(same_bits(g.velocity, d.velocity));
}

TEST_CASE("what GNS cannot hold is refused, naming each field, and left out only when allowed", "[data]") {
  TempDir dir;
  Metadata md = gns_metadata(2, 3);
  md.roles = {{0, Role::fluid}};
  Trajectory t = make_trajectory(0, 2, 3, 4, {0});
  t.velocity.assign(t.position.size(), 0.5f);
  t.boundary_position = {0.5f, 0.05f};
  t.boundary_normal = {0, 1};
  t.mass.assign(4, 1.0f);
  t.scene_id = "tank";
  Trajectory u = make_trajectory(1, 2, 3, 4, {0});
  u.gravity = {0, -9.81f};
  write_set(Format::hdf5, dir / "h5", md, {{"train", {t, u}}});
  CHECK_THROWS_WITH(convert_dataset(open_dataset(dir / "h5"), dir / "gns", Format::gns),
                    Contains(dir / "h5") && Contains("split train: trajectory 0: GNS cannot hold velocities that are "
                                                     "not forward differences of the positions, 1 boundary samples "
                                                     "that are not walls sampled from the bounds, mass and the scene "
                                                     "id (--allow-loss boundary,mass,scene_id,velocity leaves them out)"));
  CHECK_FALSE(fs::exists(dir / "gns"));
  WriteOptions some;
  some.allow_loss = {Field::velocity, Field::boundary, Field::mass, Field::scene_id};
  CHECK_THROWS_WITH(convert_dataset(open_dataset(dir / "h5"), dir / "gns", Format::gns, {}, some),
                    Contains("trajectory 1: GNS cannot hold a gravity that differs between trajectories "
                             "(--allow-loss gravity leaves them out)"));
  CHECK_FALSE(fs::exists(dir / "gns"));
  some.allow_loss.insert(Field::gravity);
  convert_dataset(open_dataset(dir / "h5"), dir / "gns", Format::gns, {}, some);
  const Read g = read_all(dir / "gns");
  CHECK(g.md.gravity.empty());
  CHECK_FALSE(g.md.forward_difference_velocity);
  CHECK_FALSE(g.md.sampled_walls);
  const Trajectory& b = g.splits.at("train").at(0);
  CHECK(same_bits(b.position, t.position));
  CHECK(b.velocity.empty());
  CHECK(b.boundary_position.empty());
  CHECK(b.mass.empty());
  CHECK(b.scene_id.empty());
}

TEST_CASE("what DMCF cannot hold is refused: step_context and fluid particles of several types", "[data]") {
  TempDir dir;
  Metadata md = gns_metadata(2, 3);
  md.roles = {{5, Role::fluid}, {6, Role::fluid}};
  md.context_mean = {0.5};
  md.context_std = {0.1};
  Trajectory t = make_trajectory(0, 2, 3, 4, {5, 6});
  t.step_context = {0.1f, 0.2f, 0.3f};
  write_set(Format::gns, dir / "gns", md, {{"train", {t}}});
  CHECK_THROWS_WITH(convert_dataset(open_dataset(dir / "gns"), dir / "dmcf", Format::dmcf),
                    Contains("trajectory 0: DMCF cannot hold step_context and fluid particles of several types (DMCF "
                             "frames hold one) (--allow-loss particle_type,step_context leaves them out)"));
  CHECK_FALSE(fs::exists(dir / "dmcf"));
  WriteOptions lossy;
  lossy.allow_loss = {Field::step_context, Field::particle_type};
  convert_dataset(open_dataset(dir / "gns"), dir / "dmcf", Format::dmcf, {}, lossy);
  const Read d = read_all(dir / "dmcf");
  CHECK(d.md.context_mean.empty());
  CHECK(d.md.roles == std::map<std::int64_t, Role>{{5, Role::fluid}});
  CHECK(d.splits.at("train").at(0).particle_type == std::vector<std::int64_t>(4, 5));
  CHECK(same_bits(d.splits.at("train").at(0).position, t.position));
}

TEST_CASE("GNS output needs what its metadata.json requires: a missing radius is refused before anything is "
          "written, degenerate bounds are never written",
          "[data]") {
  TempDir dir;
  Metadata md;
  md.dim = 3;
  md.dt = 0.01;
  md.roles = {{0, Role::fluid}};
  Trajectory t = make_trajectory(0, 3, 3, 4, {0});
  for (std::size_t i = 2; i < t.position.size(); i += 3) t.position[i] = 0.5f;  // z = 0.5 throughout
  write_set(Format::hdf5, dir / "h5", md, {{"train", {t}}});
  CHECK_THROWS_WITH(convert_dataset(open_dataset(dir / "h5"), dir / "gns", Format::gns),
                    Contains("GNS metadata.json needs default_connectivity_radius, which the source does not state"));
  md.connectivity_radius = 0.1;
  write_set(Format::hdf5, dir / "h5b", md, {{"train", {t}}});
  CHECK_THROWS_WITH(convert_dataset(open_dataset(dir / "h5b"), dir / "gns", Format::gns),
                    Contains("GNS metadata.json needs bounds with min < max; the positions span [0.500000, 0.500000] "
                             "on axis 2 and the source states no bounds"));
  CHECK_FALSE(fs::exists(dir / "gns"));
  md.bounds = {{0, 1}, {0, 1}, {0, 1}};
  write_set(Format::hdf5, dir / "h5c", md, {{"train", {t}}});
  convert_dataset(open_dataset(dir / "h5c"), dir / "gns", Format::gns);
  CHECK(read_all(dir / "gns").md.bounds == md.bounds);
}

TEST_CASE("a DMCF data set that says dim 2 refuses a file with z != 0, naming file, trajectory and frame",
          "[data]") {
  TempDir dir;
  Metadata md = gns_metadata(2, 3);
  md.roles = {{0, Role::fluid}};
  write_set(Format::dmcf, dir / "dmcf", md, {{"train", {make_trajectory(0, 2, 3, 4, {0})}}});
  Trajectory t = make_trajectory(0, 3, 3, 4, {0});
  for (std::size_t i = 2; i < t.position.size(); i += 3) t.position[i] = 0;
  t.position[(2 * 4 + 3) * 3 + 2] = 0.25f;
  const std::string file = dir / "dmcf/train/sim_00001.msgpack.zst";
  write_dmcf_file(file, t);
  CHECK_THROWS_WITH(read_all(dir / "dmcf"), Contains(file + ": trajectory 0: metadata.json says dim 2 (z = 0), but "
                                                            "position z = 0.250000 at frame 2, particle 3"));
}

TEST_CASE("GNS and DMCF hold one dt: trajectories with different ones are refused, naming both", "[data]") {
  TempDir dir;
  Metadata md = gns_metadata(2, 3);
  md.dt = 0;
  md.roles = {{5, Role::fluid}};
  Trajectory t = make_trajectory(0, 2, 3, 4), u = make_trajectory(1, 2, 3, 4);
  t.dt = 0.01;
  u.dt = 0.02;
  write_set(Format::hdf5, dir / "h5", md, {{"train", {t, u}}});
  CHECK_THROWS_WITH(convert_dataset(open_dataset(dir / "h5"), dir / "gns", Format::gns),
                    Contains("split train: GNS holds one dt for the whole data set: trajectory 1 has 0.020000, "
                             "earlier ones 0.010000"));
  CHECK_THROWS_WITH(convert_dataset(open_dataset(dir / "h5"), dir / "dmcf", Format::dmcf),
                    Contains("split train: DMCF data holds one dt (metadata.json): trajectory 1 has 0.020000, "
                             "earlier ones 0.010000"));
  CHECK_FALSE(fs::exists(dir / "gns"));
  CHECK_FALSE(fs::exists(dir / "dmcf"));
}
