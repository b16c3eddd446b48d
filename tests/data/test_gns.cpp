// GNS: the SequenceExample wire format, metadata.json, and GNS -> HDF5 -> GNS round trips.
#include <zlib.h>

#include "data/dataset.h"
#include "data/formats.h"
#include "data_test_util.h"

using namespace dmcf::data;
using namespace dmcf::data::test;

namespace {

void write_gns(const std::string& dir, const Metadata& md, const std::vector<Trajectory>& train,
               const std::vector<Trajectory>& test) {
  auto w = make_writer(Format::gns, dir, md);
  w->begin_split("train");
  for (const auto& t : train) w->write(t);
  w->end_split();
  w->begin_split("test");
  for (const auto& t : test) w->write(t);
  w->end_split();
  w->finish();
}

std::vector<Trajectory> read_split(const DataSet& ds, const std::string& name) {
  for (const auto& s : ds.splits)
    if (s.name == name) {
      std::vector<Trajectory> out;
      auto r = ds.open(s);
      Trajectory t;
      while (r->next(t)) out.push_back(t);
      return out;
    }
  FAIL("no split " << name);
  return {};
}

void require_same(const Trajectory& a, const Trajectory& b) {
  REQUIRE(a.frames == b.frames);
  REQUIRE(a.particles == b.particles);
  REQUIRE(a.dim == b.dim);
  CHECK(a.key == b.key);
  CHECK(a.particle_type == b.particle_type);
  CHECK(same_bits(a.position, b.position));
  CHECK(same_bits(a.step_context, b.step_context));
}

}  // namespace

TEST_CASE("SequenceExample parsing accepts unpacked lists, any field order and unknown fields", "[data]") {
  using namespace proto;
  // Int64List with unpacked varints (wire type 0), FloatList unpacked (wire type 5) and packed.
  std::string ints;
  for (std::int64_t v : {3, -1}) {
    pb::put_varint(ints, 1 << 3 | 0);
    pb::put_varint(ints, std::uint64_t(v));
  }
  std::string floats;
  const float f1 = 1.5f, f2[2] = {2.5f, -3.0f};
  pb::put_varint(floats, 1 << 3 | 5);
  floats += raw(&f1, 4);
  floats += field(1, raw(f2, 8));
  // Unknown fields of every wire type inside messages, and a map entry with its value before its key.
  std::string unknown;
  pb::put_varint(unknown, 9 << 3 | 0);
  pb::put_varint(unknown, 300);
  pb::put_varint(unknown, 10 << 3 | 1);
  unknown += std::string(8, 'x');
  pb::put_varint(unknown, 11 << 3 | 5);
  unknown += std::string(4, 'y');
  unknown += field(12, "zzz");
  const std::string int_feature = unknown + field(3, ints + unknown);
  const std::string float_feature = field(2, floats);
  const std::string ctx = field(1, field(2, int_feature) + field(1, "a")) + entry("b", float_feature) + unknown;
  const std::string lists = entry("position", field(1, bytes_feature({"abcd", "efgh"})) + unknown);
  const std::string msg = unknown + field(2, lists) + field(1, ctx);

  const pb::SequenceExample ex = pb::parse_sequence_example(msg);
  const pb::Feature* a = ex.context_feature("a");
  REQUIRE(a);
  CHECK(a->kind == pb::Feature::Kind::int64s);
  CHECK(a->int64s == std::vector<std::int64_t>{3, -1});
  const pb::Feature* b = ex.context_feature("b");
  REQUIRE(b);
  CHECK(b->floats == std::vector<float>{1.5f, 2.5f, -3.0f});
  const auto* pos = ex.feature_list("position");
  REQUIRE(pos);
  REQUIRE(pos->size() == 1);
  CHECK((*pos)[0].bytes == std::vector<std::string_view>{"abcd", "efgh"});
  CHECK_FALSE(ex.feature_list("step_context"));
}

TEST_CASE("malformed protobuf is reported with its byte offset", "[data]") {
  std::string msg = proto::field(1, proto::entry("k", proto::bytes_feature({"abc"})));
  msg.resize(msg.size() - 2);  // the nested lengths now run past the end
  CHECK_THROWS_WITH(pb::parse_sequence_example(msg), Catch::Contains("malformed protobuf at byte") &&
                                                         Catch::Contains("runs past the end"));
  CHECK_THROWS_WITH(pb::parse_sequence_example(std::string(11, '\xff')), Catch::Contains("varint"));
  std::string group;
  pb::put_varint(group, 1 << 3 | 3);
  CHECK_THROWS_WITH(pb::parse_sequence_example(group), Catch::Contains("wire type 3"));
}

TEST_CASE("GNS records decode what a hand-built SequenceExample holds", "[data]") {
  const std::vector<std::int64_t> types = {5, 3, 5};
  std::vector<float> pos(3 * 3 * 2);
  for (std::size_t i = 0; i < pos.size(); ++i) pos[i] = 0.01f * float(i);
  const std::string rec = proto::gns_record(types, pos, 3);
  RecordBuffer buf;
  buf.storage.resize((rec.size() + 3) / 4);
  std::memcpy(buf.data(), rec.data(), rec.size());
  buf.size = rec.size();
  Trajectory t;
  decode_gns_record(buf, gns_metadata(2, 3), t);
  CHECK(t.key == 7);
  CHECK(t.frames == 3);
  CHECK(t.particles == 3);
  CHECK(t.particle_type == types);
  CHECK(t.position == pos);
}

TEST_CASE("GNS write then read preserves every position bit, type, key and step_context", "[data]") {
  TempDir dir;
  Metadata md = gns_metadata(2, 11);
  md.context_mean = {0.5};
  md.context_std = {0.1};
  std::vector<Trajectory> train, test;
  for (int k = 0; k < 3; ++k) train.push_back(make_trajectory(k, 2, 11, 50 + 17 * k, {5, 3, 6}));
  for (auto& t : train) t.step_context.assign(11, 0.25f * float(t.key));
  test.push_back(make_trajectory(9, 2, 11, 1, {5}));
  test[0].step_context.assign(11, 1.0f);
  write_gns(dir.str(), md, train, test);

  const DataSet ds = open_dataset(dir.str());
  CHECK(ds.format == Format::gns);
  REQUIRE(ds.splits.size() == 2);
  CHECK(ds.splits[0].name == "train");
  CHECK(ds.metadata.frames == 11);
  CHECK(ds.metadata.dt == 0.0025);
  CHECK(ds.metadata.connectivity_radius == 0.015);
  CHECK(ds.metadata.context_mean == std::vector<double>{0.5});
  CHECK(ds.metadata.roles.at(3) == Role::kinematic);
  const nlohmann::json j = read_json_file(dir / "metadata.json");
  CHECK(j["sequence_length"] == 10);  // GNS: one frame fewer than stored
  const auto back = read_split(ds, "train");
  REQUIRE(back.size() == 3);
  for (std::size_t i = 0; i < 3; ++i) require_same(train[i], back[i]);
  const auto back_test = read_split(ds, "test");
  REQUIRE(back_test.size() == 1);
  require_same(test[0], back_test[0]);
}

TEST_CASE("GNS -> HDF5 -> GNS preserves positions, types and metadata", "[data]") {
  TempDir dir;
  const Metadata md = gns_metadata(3, 6);
  std::vector<Trajectory> train, test;
  for (int k = 0; k < 4; ++k) train.push_back(make_trajectory(k, 3, 6, 20 + k, {5, 3}));
  test.push_back(make_trajectory(4, 3, 6, 33, {6}));
  write_gns(dir / "gns", md, train, test);

  convert_dataset(open_dataset(dir / "gns"), dir / "h5", Format::hdf5);
  const DataSet h5 = open_dataset(dir / "h5");
  CHECK(h5.format == Format::hdf5);
  CHECK(h5.metadata.frames == 6);  // LagrangeBench convention: frames
  CHECK(h5.metadata.roles.at(5) == Role::fluid);  // the GNS roles, not the LagrangeBench defaults
  convert_dataset(h5, dir / "gns2", Format::gns);

  const DataSet ds = open_dataset(dir / "gns2");
  CHECK(ds.metadata.frames == 6);
  CHECK(ds.metadata.bounds == md.bounds);
  CHECK(ds.metadata.vel_std == md.vel_std);
  CHECK(ds.metadata.acc_std == md.acc_std);
  CHECK(ds.metadata.connectivity_radius == md.connectivity_radius);
  const auto back = read_split(ds, "train");
  REQUIRE(back.size() == train.size());
  for (std::size_t i = 0; i < train.size(); ++i) require_same(train[i], back[i]);
  const auto back_test = read_split(ds, "test");
  REQUIRE(back_test.size() == 1);
  require_same(test[0], back_test[0]);
}

TEST_CASE("statistics missing from the source are computed from the data when writing GNS", "[data]") {
  TempDir dir;
  Metadata md;
  md.dim = 2;
  md.dt = 0.5;
  md.connectivity_radius = 0.1;
  md.roles = gns_roles();
  // One particle moving with constant velocity (1, -2) per step: vel mean exact, std 0, acceleration 0.
  Trajectory t = make_trajectory(0, 2, 5, 1);
  for (int f = 0; f < 5; ++f) t.position[std::size_t(2 * f)] = float(f), t.position[std::size_t(2 * f + 1)] = -2.0f * float(f);
  auto w = make_writer(Format::gns, dir.str(), md);
  w->begin_split("train");
  w->write(t);
  w->end_split();
  w->finish();
  const Metadata out = read_gns_metadata(dir / "metadata.json");
  CHECK(out.vel_mean == std::vector<double>{1.0, -2.0});
  CHECK(out.vel_std == std::vector<double>{0.0, 0.0});
  CHECK(out.acc_mean == std::vector<double>{0.0, 0.0});
  CHECK(out.bounds == std::vector<std::array<double, 2>>{{0.0, 4.0}, {-8.0, 0.0}});
}

TEST_CASE("a GNS data set whose .tfrecord is GZIP-wrapped reads the same", "[data]") {
  TempDir dir;
  const std::vector<Trajectory> train = {make_trajectory(0, 2, 5, 30), make_trajectory(1, 2, 5, 31)};
  write_gns(dir.str(), gns_metadata(2, 5), train, {});
  const std::string bytes = read_file(dir / "train.tfrecord");
  gzFile g = gzopen((dir / "train.tfrecord").c_str(), "wb");
  REQUIRE(g);
  REQUIRE(gzwrite(g, bytes.data(), unsigned(bytes.size())) == int(bytes.size()));
  gzclose(g);
  REQUIRE(read_file(dir / "train.tfrecord").substr(0, 2) == "\x1f\x8b");
  const auto back = read_split(open_dataset(dir.str()), "train");
  REQUIRE(back.size() == 2);
  for (std::size_t i = 0; i < 2; ++i) require_same(train[i], back[i]);
}
