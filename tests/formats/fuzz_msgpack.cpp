// libFuzzer target: the DMCF msgpack frame-list decoder on arbitrary bytes. Errors must be std::runtime_error;
// anything else (a crash, a leak, another exception, a hang) is a bug.
#include <cstdint>
#include <stdexcept>

#include "data/formats.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    dmcf::data::decode_dmcf_frames(std::string_view(reinterpret_cast<const char*>(data), size));
  } catch (const std::runtime_error&) {
  }
  return 0;
}
