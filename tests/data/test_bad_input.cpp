// Bad input: each is a clear error naming the file and the trajectory, and a failed conversion leaves nothing.
#include <hdf5.h>
#include <zstd.h>

#include <limits>

#include "data/dataset.h"
#include "data/formats.h"
#include "data_test_util.h"

using namespace dmcf::data;
using namespace dmcf::data::test;
using Catch::Contains;

namespace {

// A GNS directory with metadata for T frames of 2D data and the given raw records as its train split.
void gns_dir(const std::string& dir, std::int64_t frames, const std::vector<std::string>& records) {
  auto w = make_writer(Format::gns, dir, gns_metadata(2, frames));
  w->finish();
  TFRecordWriter r(dir + "/train.tfrecord");
  for (const auto& rec : records) r.write(rec.data(), rec.size());
  r.close();
}

// Reads every trajectory of every split.
void read_all(const std::string& path) {
  const DataSet ds = open_dataset(path);
  for (const auto& s : ds.splits) {
    auto r = ds.open(s);
    Trajectory t;
    while (r->next(t)) {
    }
  }
}

std::string good_record(std::int64_t n, std::size_t frames) {
  return proto::gns_record(std::vector<std::int64_t>(std::size_t(n), 5),
                           std::vector<float>(frames * std::size_t(n) * 2, 0.5f), frames);
}

// Three records of 2D data, 3 frames each; returns the byte offset of each record in the file.
std::vector<std::uint64_t> three_records(const std::string& dir) {
  std::vector<std::string> recs = {good_record(4, 3), good_record(5, 3), good_record(6, 3)};
  gns_dir(dir, 3, recs);
  return {0, recs[0].size() + 16, recs[0].size() + recs[1].size() + 32};
}

}  // namespace

TEST_CASE("a truncated TFRecord names the file, the record and its byte offset", "[data]") {
  TempDir dir;
  const auto offsets = three_records(dir.str());
  const std::string file = dir / "train.tfrecord";
  fs::resize_file(file, offsets[1] + 30);
  CHECK_THROWS_WITH(read_all(dir.str()), Contains(file + ": record 1 at byte offset " + std::to_string(offsets[1])) &&
                                             Contains("truncated"));
  fs::resize_file(file, offsets[1] + 5);  // inside the 12-byte header
  CHECK_THROWS_WITH(read_all(dir.str()), Contains("record 1") && Contains("record header ends after 5 bytes"));
}

TEST_CASE("a flipped byte is a CRC mismatch with file, record index and byte offsets", "[data]") {
  TempDir dir;
  const auto offsets = three_records(dir.str());
  const std::string file = dir / "train.tfrecord";
  std::string bytes = read_file(file);
  bytes[offsets[2] + 40] ^= 0x10;
  write_file(file, bytes);
  const std::uint64_t crc_at = bytes.size() - 4;
  CHECK_THROWS_WITH(read_all(dir.str()),
                    Contains(file + ": record 2 at byte offset " + std::to_string(offsets[2])) &&
                        Contains("payload CRC mismatch") && Contains("at byte offset " + std::to_string(crc_at)));
  bytes[offsets[2] + 40] ^= 0x10;
  bytes[offsets[1] + 1] ^= 0x01;  // the length field
  write_file(file, bytes);
  CHECK_THROWS_WITH(read_all(dir.str()), Contains("record 1 at byte offset") && Contains("length CRC mismatch"));
}

TEST_CASE("a tf.train.Example record is refused as not GNS", "[data]") {
  TempDir dir;
  gns_dir(dir.str(), 3, {});
  fs::copy_file(external("tfrecord/sketchy_example_data.tfrecords"), dir / "train.tfrecord",
                fs::copy_options::overwrite_existing);
  CHECK_THROWS_WITH(read_all(dir.str()), Contains(dir / "train.tfrecord") && Contains("record 0") &&
                                             Contains("not a GNS SequenceExample: missing feature_lists.position"));
}

TEST_CASE("GNS records with inconsistent fields are refused, naming the trajectory", "[data]") {
  TempDir dir;
  using proto::bytes_feature;
  using proto::entry;
  using proto::field;
  const auto record = [](const std::string& types, const std::vector<std::string>& frames) {
    std::string list;
    for (const auto& f : frames) list += field(1, bytes_feature({f}));
    return field(1, entry("particle_type", bytes_feature({types}))) + field(2, entry("position", list));
  };
  const std::string types3(24, '\0');
  const std::string frame3(3 * 2 * 4, '\0');
  SECTION("particle_type not a multiple of 8 bytes") {
    gns_dir(dir.str(), 3, {good_record(2, 3), record(std::string(12, '\0'), {frame3, frame3, frame3})});
    CHECK_THROWS_WITH(read_all(dir.str()), Contains("record 1") && Contains("(trajectory 1)") &&
                                               Contains("particle_type has 12 bytes, not a multiple of 8"));
  }
  SECTION("position bytes not divisible by T * dim") {
    gns_dir(dir.str(), 3, {record(types3, {frame3, frame3, frame3 + "abcd"})});
    CHECK_THROWS_WITH(read_all(dir.str()), Contains("record 0") && Contains("not divisible by 4 * T * dim = 24"));
  }
  SECTION("N disagreeing between particle_type and position") {
    gns_dir(dir.str(), 3, {record(std::string(32, '\0'), {frame3, frame3, frame3})});
    CHECK_THROWS_WITH(read_all(dir.str()),
                      Contains("position holds 3 particles per frame, context.particle_type 4"));
  }
  SECTION("missing particle_type") {
    gns_dir(dir.str(), 3, {field(2, entry("position", field(1, bytes_feature({frame3}))))});
    CHECK_THROWS_WITH(read_all(dir.str()), Contains("not a GNS SequenceExample: missing context.particle_type"));
  }
  SECTION("NaN and Inf positions") {
    std::vector<float> pos(3 * 3 * 2, 0.5f);
    pos[(1 * 3 + 2) * 2 + 0] = std::numeric_limits<float>::quiet_NaN();
    gns_dir(dir.str(), 3, {proto::gns_record({5, 5, 5}, pos, 3)});
    CHECK_THROWS_WITH(read_all(dir.str()), Contains("record 0") && Contains("position[1, 2, 0] is NaN"));
    pos[(1 * 3 + 2) * 2 + 0] = 0.5f;
    pos[1] = -std::numeric_limits<float>::infinity();
    gns_dir(dir.str(), 3, {proto::gns_record({5, 5, 5}, pos, 3)});
    CHECK_THROWS_WITH(read_all(dir.str()), Contains("position[0, 0, 1] is Inf"));
  }
}

TEST_CASE("missing or malformed metadata keys name the file and the key", "[data]") {
  TempDir dir;
  three_records(dir.str());
  const std::string meta = dir / "metadata.json";
  nlohmann::json j = read_json_file(meta);
  j.erase("dt");
  write_file(meta, j.dump());
  CHECK_THROWS_WITH(open_dataset(dir.str()), Contains(meta + ": key 'dt': expected a number, found nothing"));
  j["dt"] = "fast";
  j["bounds"] = {{0.1}, {0.2, 0.3}};
  write_file(meta, j.dump());
  CHECK_THROWS_WITH(open_dataset(dir.str()), Contains("key 'dt': expected a number, found \"fast\""));
  j["dt"] = 0.1;
  write_file(meta, j.dump());
  CHECK_THROWS_WITH(open_dataset(dir.str()), Contains("key 'bounds': expected 2 pairs [min, max]"));
  write_file(meta, "{\"dim\": 2,");
  CHECK_THROWS_WITH(open_dataset(dir.str()), Contains(meta + ": not valid JSON"));
}

TEST_CASE("an unknown msgpack array dtype or a truncated .msgpack.zst names the file", "[data]") {
  TempDir dir;
  std::string raw = encode_dmcf_frames(make_trajectory(0, 3, 2, 4, {0}));
  const auto at = raw.find("<f4");
  REQUIRE(at != std::string::npos);
  raw.replace(at, 3, "<c8");
  std::string packed(ZSTD_compressBound(raw.size()), '\0');
  packed.resize(ZSTD_compress(packed.data(), packed.size(), raw.data(), raw.size(), 1));
  const std::string file = dir / "bad.msgpack.zst";
  write_file(file, packed);
  CHECK_THROWS_WITH(read_dmcf_file(file), Contains(file + ": frame 0 (trajectory 0): key 'pos'") &&
                                              Contains("unknown msgpack array dtype '<c8'"));
  write_file(file, packed.substr(0, packed.size() / 2));
  CHECK_THROWS_WITH(read_dmcf_file(file), Contains(file) && Contains("truncated"));
  write_file(file, "not zstd at all");
  CHECK_THROWS_WITH(read_dmcf_file(file), Contains(file + ": not valid zstd data"));
}

TEST_CASE("an HDF5 group without position is refused, naming file and group", "[data]") {
  TempDir dir;
  Metadata md;
  md.dim = 2;
  auto w = make_writer(Format::hdf5, dir.str(), md);
  w->begin_split("train");
  w->write(make_trajectory(0, 2, 3, 4, {0}));
  w->write(make_trajectory(1, 2, 3, 4, {0}));
  w->end_split();
  w->finish();
  const std::string file = dir / "train.h5";
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  REQUIRE(f >= 0);
  REQUIRE(H5Ldelete(f, "00001/position", H5P_DEFAULT) >= 0);
  H5Fclose(f);
  CHECK_THROWS_WITH(read_all(dir.str()),
                    Contains(file + ": group '00001' (trajectory 1): no dataset 'position'"));
}

TEST_CASE("a failed conversion leaves no output, and a non-empty destination is refused", "[data]") {
  TempDir dir;
  const auto offsets = three_records(dir / "src");
  const std::string file = dir / "src/train.tfrecord";
  fs::resize_file(file, offsets[2] + 20);
  for (Format to : {Format::hdf5, Format::gns, Format::dmcf}) {
    CHECK_THROWS_WITH(convert_dataset(open_dataset(dir / "src"), dir / "out", to), Contains("truncated"));
    CHECK_FALSE(fs::exists(dir / "out"));
  }
  for (const auto& e : fs::directory_iterator(dir.str())) CHECK(e.path().filename() == "src");  // no leftovers
  // A trailing slash names the same directory; the temporary one is its sibling, not inside it.
  three_records(dir / "src2");
  convert_dataset(open_dataset(dir / "src2"), dir / "out2/", Format::hdf5);
  CHECK(fs::exists(dir / "out2/train.h5"));
  fs::create_directories(dir / "full");
  write_file(dir / "full/x", "x");
  CHECK_THROWS_WITH(convert_dataset(open_dataset(dir / "src"), dir / "full", Format::hdf5),
                    Contains("exists and is not an empty directory"));
}

TEST_CASE("an HDF5 group whose particle_type disagrees with position in N is refused", "[data]") {
  TempDir dir;
  Metadata md;
  md.dim = 2;
  auto w = make_writer(Format::hdf5, dir.str(), md);
  w->begin_split("test");
  w->write(make_trajectory(0, 2, 3, 4, {0}));
  w->end_split();
  w->finish();
  const std::string file = dir / "test.h5";
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  REQUIRE(f >= 0);
  REQUIRE(H5Ldelete(f, "00000/particle_type", H5P_DEFAULT) >= 0);
  const hsize_t n = 5;
  const std::int64_t types[5] = {0, 0, 0, 0, 0};
  const hid_t space = H5Screate_simple(1, &n, nullptr);
  const hid_t d = H5Dcreate2(f, "00000/particle_type", H5T_STD_I64LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  REQUIRE(H5Dwrite(d, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, types) >= 0);
  H5Dclose(d);
  H5Sclose(space);
  H5Fclose(f);
  CHECK_THROWS_WITH(read_all(dir.str()), Contains(file + ": group '00000' (trajectory 0): particle counts disagree: "
                                                         "position [3, 4, 2], particle_type [5]"));
}

TEST_CASE("every flipped byte of a .msgpack.zst that dmcf wrote is refused or changes nothing", "[data]") {
  TempDir dir;
  Trajectory t = make_trajectory(0, 3, 3, 5, {0});
  t.velocity.assign(t.position.size(), 0.5f);
  t.gravity = {0, -9.81f, 0};
  const std::string file = dir / "a.msgpack.zst";
  write_dmcf_file(file, t);
  const std::string bytes = read_file(file);
  const auto orig = read_dmcf_file(file);
  int refused = 0;
  for (std::size_t i = 0; i < bytes.size(); ++i)
    for (const char bit : {'\x01', '\x80'}) {
      std::string flipped = bytes;
      flipped[i] ^= bit;
      write_file(file, flipped);
      INFO("byte " << i << " of " << bytes.size() << " xor " << int(static_cast<unsigned char>(bit)));
      std::vector<Trajectory> got;
      try {
        got = read_dmcf_file(file);
      } catch (const std::runtime_error& e) {
        ++refused;
        CHECK_THAT(e.what(), Catch::StartsWith(file + ": "));
        continue;
      }
      REQUIRE(got.size() == orig.size());
      CHECK(same_bits(got[0].position, orig[0].position));
      CHECK(same_bits(got[0].velocity, orig[0].velocity));
      CHECK(same_bits(got[0].gravity, orig[0].gravity));
    }
  CHECK(refused > 0);
}

TEST_CASE("non-finite velocities are refused by the readers, naming the file, trajectory and frame", "[data]") {
  TempDir dir;
  Trajectory t = make_trajectory(0, 3, 3, 4, {0});
  t.velocity.assign(t.position.size(), 0.5f);
  t.velocity[(2 * 4 + 1) * 3 + 2] = std::numeric_limits<float>::infinity();  // frame 2, particle 1, z
  const std::string file = dir / "v.msgpack.zst";
  write_dmcf_file(file, t);
  CHECK_THROWS_WITH(read_dmcf_file(file), Contains(file + ": trajectory 0: frame 2, particle 1") &&
                                              Contains("velocity[2, 1, 2] is Inf"));
  // HDF5: a finite data set, then one velocity made NaN in the file.
  t.velocity[(2 * 4 + 1) * 3 + 2] = 0.5f;
  Metadata md;
  md.dim = 3;
  auto w = make_writer(Format::hdf5, dir / "h5", md);
  w->begin_split("train");
  w->write(make_trajectory(0, 3, 3, 4, {0}));
  w->write(t);
  w->end_split();
  w->finish();
  t.velocity[(1 * 4 + 3) * 3 + 0] = std::numeric_limits<float>::quiet_NaN();
  const std::string h5 = dir / "h5/train.h5";
  const hid_t f = H5Fopen(h5.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  REQUIRE(f >= 0);
  const hid_t d = H5Dopen2(f, "00001/velocity", H5P_DEFAULT);
  REQUIRE(d >= 0);
  REQUIRE(H5Dwrite(d, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, t.velocity.data()) >= 0);
  H5Dclose(d);
  H5Fclose(f);
  CHECK_THROWS_WITH(read_all(dir / "h5"), Contains(h5 + ": group '00001' (trajectory 1): frame 1, particle 3") &&
                                              Contains("velocity[1, 3, 0] is NaN"));
}

TEST_CASE("writers refuse non-finite values, so that what they write reads back", "[data]") {
  TempDir dir;
  Metadata md = gns_metadata(2, 3);
  md.roles = {{5, Role::fluid}};
  Trajectory t = make_trajectory(4, 2, 3, 4, {5});
  t.position[5] = std::numeric_limits<float>::quiet_NaN();  // frame 0, particle 2, y
  for (Format f : {Format::gns, Format::dmcf, Format::hdf5}) {
    INFO(format_name(f));
    const std::string out = dir / format_name(f);
    auto w = make_writer(f, out, md);
    w->begin_split("train");
    CHECK_THROWS_WITH(w->write(t), Contains("trajectory 4: frame 0, particle 2: position[0, 2, 1] is NaN"));
  }
}

TEST_CASE("every flipped byte of an .h5 that dmcf wrote is refused or changes nothing", "[data]") {
  TempDir dir;
  Metadata md;
  md.dim = 3;
  md.dt = 0.01;
  Trajectory t = make_trajectory(3, 3, 3, 5, {0, 1});
  t.velocity.assign(t.position.size(), 0.5f);
  t.mass.assign(5, 2.0f);
  t.boundary_position = {0.5f, 0.05f, 0.5f};
  t.boundary_normal = {0, 1, 0};
  t.gravity = {0, -9.81f, 0};
  auto w = make_writer(Format::hdf5, dir / "h5", md);
  w->begin_split("train");
  w->write(t);
  w->end_split();
  w->finish();
  const std::string file = dir / "h5/train.h5";
  const std::string bytes = read_file(file);
  const auto same = [&](const Trajectory& b) {
    return b.key == t.key && same_bits(b.position, t.position) && b.particle_type == t.particle_type &&
           same_bits(b.velocity, t.velocity) && same_bits(b.mass, t.mass) &&
           same_bits(b.boundary_position, t.boundary_position) && same_bits(b.boundary_normal, t.boundary_normal) &&
           same_bits(b.gravity, t.gravity) && b.dt == t.dt;
  };
  int refused = 0, silent = 0;
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    std::string flipped = bytes;
    flipped[i] ^= 0x01;
    write_file(file, flipped);
    try {
      const DataSet ds = open_dataset(dir / "h5");
      auto r = ds.open(ds.splits.at(0));
      Trajectory b;
      const bool one = r->next(b) && !r->next(b);
      if (!one || !same(b)) {
        ++silent;
        UNSCOPED_INFO("byte " << i << " of " << bytes.size() << " changed the data silently");
      }
    } catch (const std::runtime_error&) {
      ++refused;
    }
  }
  CHECK(silent == 0);
  CHECK(refused > 0);
}
