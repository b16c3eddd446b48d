// DMCF msgpack.zst: the real canyon sample, frame_id restarts, box in the first frame, DMCF -> HDF5 -> DMCF.
#include <msgpack.hpp>

#include <cmath>

#include "data/dataset.h"
#include "data/formats.h"
#include "data_test_util.h"

using namespace dmcf::data;
using namespace dmcf::data::test;

namespace {

// A msgpack-numpy float32 array as DeepLagrangianFluids writes it (binary keys).
void pack_f4(msgpack::packer<msgpack::sbuffer>& p, const std::vector<float>& v, std::vector<std::uint64_t> shape,
             const std::string& dtype = "<f4") {
  p.pack_map(5);
  p.pack_bin(2), p.pack_bin_body("nd", 2), p.pack_true();
  p.pack_bin(4), p.pack_bin_body("type", 4), p.pack(dtype);
  p.pack_bin(4), p.pack_bin_body("kind", 4), p.pack_bin(0);
  p.pack_bin(5), p.pack_bin_body("shape", 5), p.pack(shape);
  p.pack_bin(4), p.pack_bin_body("data", 4);
  p.pack_bin(std::uint32_t(v.size() * 4)), p.pack_bin_body(reinterpret_cast<const char*>(v.data()), std::uint32_t(v.size() * 4));
}

// A msgpack-numpy array of any dtype from its raw bytes; no shape: a numpy scalar ("nd": false).
void pack_raw(msgpack::packer<msgpack::sbuffer>& p, const std::string& dtype, const std::string& bytes,
              const std::vector<std::uint64_t>& shape) {
  p.pack_map(shape.empty() ? 3 : 4);
  p.pack_bin(2), p.pack_bin_body("nd", 2), shape.empty() ? p.pack_false() : p.pack_true();
  p.pack_bin(4), p.pack_bin_body("type", 4), p.pack(dtype);
  if (!shape.empty()) p.pack_bin(5), p.pack_bin_body("shape", 5), p.pack(shape);
  p.pack_bin(4), p.pack_bin_body("data", 4);
  p.pack_bin(std::uint32_t(bytes.size())), p.pack_bin_body(bytes.data(), std::uint32_t(bytes.size()));
}

}  // namespace

TEST_CASE("the real canyon.msgpack.zst: 13 frames, 1280 fluid and 185,447 boundary particles", "[data]") {
  const auto trajs = read_dmcf_file(external("dmcf/canyon.msgpack.zst"));
  REQUIRE(trajs.size() == 1);
  const Trajectory& t = trajs[0];
  CHECK(t.dim == 3);
  CHECK(t.frames == 13);
  CHECK(t.particles == 1280);
  CHECK(t.boundary_points() == 185447);
  CHECK(t.position.size() == 13u * 1280 * 3);
  // Normals are unit vectors (DMCF stores them normalised in float32).
  for (std::int64_t i = 0; i < t.boundary_points(); i += 997) {
    const float* n = t.boundary_normal.data() + 3 * i;
    CHECK(std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]) == Approx(1.0).epsilon(1e-3));
  }
  const DataSet ds = open_dataset(external("dmcf/canyon.msgpack.zst"));
  CHECK(ds.format == Format::dmcf);
  const SplitSummary s = summarize(ds, ds.splits.at(0));
  CHECK(s.trajectories == 1);
  CHECK(s.types.at(0).total == 1280);
  CHECK(s.boundary_max == 185447);
}

TEST_CASE("DMCF frames split into trajectories where frame_id restarts", "[data]") {
  msgpack::sbuffer buf;
  msgpack::packer<msgpack::sbuffer> p(buf);
  const std::int64_t ids[] = {0, 1, 2, 0, 1};
  p.pack_array(5);
  for (int f = 0; f < 5; ++f) {
    const std::uint64_t n = f < 3 ? 2 : 4;
    p.pack_map(f == 0 ? 4 : 2);
    p.pack(std::string("pos"));
    pack_f4(p, std::vector<float>(n * 3, float(f)), {n, 3});
    p.pack(std::string("frame_id"));
    p.pack(ids[f]);
    if (f == 0) {
      p.pack(std::string("box"));
      pack_f4(p, std::vector<float>(6, 1.0f), {2, 3});
      p.pack(std::string("box_normals"));
      pack_f4(p, {0, 0, 1, 0, 0, 1}, {2, 3});
    }
  }
  const auto trajs = decode_dmcf_frames(std::string_view(buf.data(), buf.size()));
  REQUIRE(trajs.size() == 2);
  CHECK(trajs[0].frames == 3);
  CHECK(trajs[0].particles == 2);
  CHECK(trajs[0].boundary_points() == 2);
  CHECK(trajs[0].position[6] == 1.0f);
  CHECK(trajs[1].frames == 2);
  CHECK(trajs[1].particles == 4);
  CHECK(trajs[1].boundary_points() == 0);
}

TEST_CASE("DMCF writing puts box and box_normals in the first frame only", "[data]") {
  Trajectory t = make_trajectory(0, 3, 4, 5, {0});
  t.velocity.assign(t.position.size(), 0.5f);
  t.boundary_position.assign(9, 0.25f);
  t.boundary_normal.assign(9, 0.0f);
  t.gravity = {0, -9.81f, 0};
  const std::string raw = encode_dmcf_frames(t);
  const msgpack::object_handle oh = msgpack::unpack(raw.data(), raw.size());
  const msgpack::object& list = oh.get();
  REQUIRE(list.type == msgpack::type::ARRAY);
  REQUIRE(list.via.array.size == 4);
  const auto has_key = [](const msgpack::object& m, const std::string& k) {
    for (std::uint32_t i = 0; i < m.via.map.size; ++i)
      if (m.via.map.ptr[i].key.as<std::string>() == k) return true;
    return false;
  };
  CHECK(has_key(list.via.array.ptr[0], "box"));
  CHECK(has_key(list.via.array.ptr[0], "box_normals"));
  for (int f = 1; f < 4; ++f) {
    CHECK_FALSE(has_key(list.via.array.ptr[f], "box"));
    CHECK(has_key(list.via.array.ptr[f], "pos"));
    CHECK(has_key(list.via.array.ptr[f], "vel"));
  }
  const auto back = decode_dmcf_frames(raw);
  REQUIRE(back.size() == 1);
  CHECK(back[0].position == t.position);
  CHECK(back[0].velocity == t.velocity);
  CHECK(back[0].gravity == t.gravity);
  CHECK(back[0].boundary_position == t.boundary_position);
}

TEST_CASE("DMCF -> HDF5 -> DMCF preserves every bit of canyon", "[data]") {
  TempDir dir;
  fs::create_directories(dir / "dmcf/train");
  fs::copy_file(external("dmcf/canyon.msgpack.zst"), dir / "dmcf/train/canyon.msgpack.zst");
  convert_dataset(open_dataset(dir / "dmcf"), dir / "h5", Format::hdf5);
  const DataSet h5 = open_dataset(dir / "h5");
  CHECK(h5.metadata.roles.at(0) == Role::fluid);
  convert_dataset(h5, dir / "dmcf2", Format::dmcf);
  const DataSet back = open_dataset(dir / "dmcf2");
  REQUIRE(back.splits.size() == 1);
  CHECK(back.splits[0].name == "train");
  const auto orig = read_dmcf_file(external("dmcf/canyon.msgpack.zst"));
  auto r = back.open(back.splits[0]);
  Trajectory t;
  REQUIRE(r->next(t));
  const Trajectory& o = orig[0];
  CHECK(same_bits(t.position, o.position));
  CHECK(t.particle_type == o.particle_type);
  CHECK(t.velocity == o.velocity);
  CHECK(t.boundary_position == o.boundary_position);
  CHECK(t.boundary_normal == o.boundary_normal);
  CHECK(t.gravity == o.gravity);
  CHECK(t.mass == o.mass);
  CHECK(t.viscosity == o.viscosity);
  CHECK_FALSE(r->next(t));
}

TEST_CASE("DMCF arrays in <f8, <i4 and <i8, and numpy scalars, convert to the model's types", "[data]") {
  msgpack::sbuffer buf;
  msgpack::packer<msgpack::sbuffer> p(buf);
  const double pos[6] = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6};
  const std::int32_t m[2] = {2, 3};
  const std::int64_t id = 0;
  p.pack_array(1);
  p.pack_map(3);
  p.pack(std::string("pos"));
  pack_raw(p, "<f8", std::string(reinterpret_cast<const char*>(pos), sizeof pos), {2, 3});
  p.pack(std::string("m"));
  pack_raw(p, "<i4", std::string(reinterpret_cast<const char*>(m), sizeof m), {2});
  p.pack(std::string("frame_id"));
  pack_raw(p, "<i8", std::string(reinterpret_cast<const char*>(&id), 8), {});
  const auto trajs = decode_dmcf_frames(std::string_view(buf.data(), buf.size()));
  REQUIRE(trajs.size() == 1);
  CHECK(trajs[0].position == std::vector<float>{0.1f, 0.2f, 0.3f, 0.4f, 0.5f, 0.6f});
  CHECK(trajs[0].mass == std::vector<float>{2.0f, 3.0f});
}

TEST_CASE("DMCF frame_id that is not an integer in int64's range is refused", "[data]") {
  for (const double id : {-1.7e55, 1.5, double(NAN)}) {
    INFO(id);
    msgpack::sbuffer buf;
    msgpack::packer<msgpack::sbuffer> p(buf);
    const double pos[3] = {0.1, 0.2, 0.3};
    p.pack_array(1);
    p.pack_map(2);
    p.pack(std::string("pos"));
    pack_raw(p, "<f8", std::string(reinterpret_cast<const char*>(pos), sizeof pos), {1, 3});
    p.pack(std::string("frame_id"));
    pack_raw(p, "<f8", std::string(reinterpret_cast<const char*>(&id), 8), {});
    CHECK_THROWS_WITH(decode_dmcf_frames(std::string_view(buf.data(), buf.size())),
                      Catch::Contains("frame_id") && Catch::Contains("expected one integer"));
  }
}
