// libFuzzer target: TFRecord framing and the GNS SequenceExample decoder on arbitrary bytes. Errors must be
// std::runtime_error; anything else (a crash, a leak, another exception, a hang) is a bug.
#include <cstdint>
#include <stdexcept>

#include "data/formats.h"
#include "data/protobuf.h"

using namespace dmcf::data;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  try {
    pb::parse_sequence_example(bytes);
  } catch (const std::runtime_error&) {
  }
  Metadata md;
  md.dim = 2;
  md.frames = 2;
  try {
    TFRecordReader reader(memory_byte_source(data, size), "fuzz");
    RecordBuffer rec;
    Trajectory t;
    while (reader.next(rec)) {
      try {
        decode_gns_record(rec, md, t);
      } catch (const std::runtime_error&) {
      }
    }
  } catch (const std::runtime_error&) {
  }
  return 0;
}
