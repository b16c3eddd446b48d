// CRC-32C and TFRecord framing, including the real TensorFlow-written samples.
#include <zlib.h>

#include "data/crc32c.h"
#include "data/formats.h"
#include "data/tfrecord.h"
#include "data_test_util.h"

using namespace dmcf::data;
using namespace dmcf::data::test;

TEST_CASE("crc32c matches the Castagnoli check value in both implementations", "[data]") {
  const char* s = "123456789";
  CHECK(crc32c(s, 9) == 0xE3069283u);
  CHECK(crc32c_extend_portable(0, s, 9) == 0xE3069283u);
  CHECK(crc32c(s, 0) == 0u);
  // Extending over pieces equals one pass.
  CHECK(crc32c_extend(crc32c(s, 4), s + 4, 5) == 0xE3069283u);
}

TEST_CASE("crc32c hardware and table versions agree on every length and alignment", "[data]") {
  std::mt19937 rng(3);
  std::vector<unsigned char> buf(1000);
  for (auto& b : buf) b = static_cast<unsigned char>(rng());
  for (std::size_t off = 0; off < 9; ++off)
    for (std::size_t n : {0, 1, 7, 8, 9, 15, 16, 17, 63, 64, 65, 500, 991})
      REQUIRE(crc32c(buf.data() + off, n) == crc32c_extend_portable(0, buf.data() + off, n));
}

TEST_CASE("TFRecord writer and reader round-trip records, streamed or whole", "[data]") {
  TempDir dir;
  const std::string path = dir / "r.tfrecord";
  std::vector<std::string> payloads = {"", "x", std::string(100000, 'a')};
  {
    TFRecordWriter w(path);
    for (const auto& p : payloads) w.write(p.data(), p.size());
    w.begin(6);
    w.append("abc", 3);
    w.append("def", 3);
    w.end();
    w.close();
  }
  payloads.push_back("abcdef");
  TFRecordReader r(path);
  RecordBuffer buf;
  for (std::size_t i = 0; i < payloads.size(); ++i) {
    REQUIRE(r.next(buf));
    CHECK(r.record_index() == i);
    CHECK(std::string(buf.data(), buf.size) == payloads[i]);
  }
  CHECK_FALSE(r.next(buf));
  // Sizes: 16 bytes of framing per record.
  CHECK(fs::file_size(path) == 16 * 4 + 1 + 100000 + 6);
}

TEST_CASE("a GZIP-wrapped TFRecord reads like the plain file", "[data]") {
  TempDir dir;
  const std::string plain = dir / "p.tfrecord", gz = dir / "p.tfrecord.gz";
  {
    TFRecordWriter w(plain);
    for (int i = 0; i < 5; ++i) {
      const std::string p(std::size_t(1000 * i), char('a' + i));
      w.write(p.data(), p.size());
    }
    w.close();
  }
  const std::string bytes = read_file(plain);
  gzFile g = gzopen(gz.c_str(), "wb");
  REQUIRE(g);
  REQUIRE(gzwrite(g, bytes.data(), unsigned(bytes.size())) == int(bytes.size()));
  gzclose(g);
  TFRecordReader r(gz);
  CHECK(r.source().compressed());
  RecordBuffer buf;
  int n = 0;
  while (r.next(buf)) {
    CHECK(buf.size == std::size_t(1000 * n));
    ++n;
  }
  CHECK(n == 5);
}

TEST_CASE("the real TensorFlow TFRecords: framing and CRCs verify, plain and GZIP", "[data]") {
  struct Sample {
    const char* file;
    int records;
    bool gzip;
  };
  for (const Sample& s : {Sample{"tfrecord/sketchy_example_data.tfrecords", 4, false},
                          Sample{"tfrecord/tetrominoes_mini.tfrecords", 10, true}}) {
    TFRecordReader r(external(s.file));
    CHECK(r.source().compressed() == s.gzip);
    RecordBuffer buf;
    int n = 0;
    while (r.next(buf)) {
      ++n;
      // tf.train.Example: the GNS decoder refuses it with the message users will search for.
      try {
        decode_gns_record(buf, test::gns_metadata(2, 2), *std::make_unique<Trajectory>());
        FAIL("an Example record decoded as GNS");
      } catch (const std::runtime_error& e) {
        CHECK(std::string(e.what()) == "not a GNS SequenceExample: missing feature_lists.position");
      }
    }
    CHECK(n == s.records);
  }
}

TEST_CASE("the fuzz seeds hold what fuzz_seeds/README.md says", "[data]") {
  const std::string seeds = std::string(DMCF_SOURCE_DIR) + "/tests/data/fuzz_seeds/";
  const Metadata md = gns_metadata(2, 2);
  TFRecordReader r(seeds + "tfrecord/gns_two_records.tfrecord");
  RecordBuffer buf;
  Trajectory t;
  REQUIRE(r.next(buf));
  decode_gns_record(buf, md, t);
  CHECK(t.key == 3);
  CHECK(t.particle_type == std::vector<std::int64_t>{5, 3});
  CHECK(t.step_context.size() == 2);
  REQUIRE(r.next(buf));
  decode_gns_record(buf, md, t);
  CHECK(t.key == 4);
  CHECK(t.step_context.empty());
  CHECK_FALSE(r.next(buf));
  TFRecordReader ex(seeds + "tfrecord/example_record.tfrecord");
  REQUIRE(ex.next(buf));
  CHECK_THROWS_WITH(decode_gns_record(buf, md, t), "not a GNS SequenceExample: missing feature_lists.position");
  const auto frames = decode_dmcf_frames(read_file(seeds + "msgpack/two_frames.msgpack"));
  REQUIRE(frames.size() == 1);
  CHECK(frames[0].frames == 2);
  CHECK(frames[0].particles == 2);
  CHECK(frames[0].boundary_points() == 1);
  CHECK(frames[0].mass.size() == 2);
  for (const char* name : {"two_frames.msgpack.zst", "two_frames_no_checksum.msgpack.zst"}) {
    INFO(name);
    const std::string packed = read_file(seeds + "msgpack/" + name);
    const bool checksum = std::string(name) == "two_frames.msgpack.zst";
    CHECK(bool(packed.at(4) & 0x04) == checksum);  // the frame header's Content_Checksum_flag
    const auto same = decode_dmcf_file(packed);
    REQUIRE(same.size() == 1);
    CHECK(same[0].position == frames[0].position);
    CHECK(same[0].boundary_position == frames[0].boundary_position);
  }
}
