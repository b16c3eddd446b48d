// libFuzzer target: the DMCF .msgpack.zst reader on arbitrary bytes, both as a whole file (zstd frames with or
// without content checksums, then the frame list) and as an already decompressed frame list. Errors must be
// std::runtime_error; anything else (a crash, a leak, another exception, a hang) is a bug.
#include <cstdint>
#include <stdexcept>

#include "data/formats.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  try {
    dmcf::data::decode_dmcf_file(bytes);
  } catch (const std::runtime_error&) {
  }
  try {
    dmcf::data::decode_dmcf_frames(bytes);
  } catch (const std::runtime_error&) {
  }
  return 0;
}
