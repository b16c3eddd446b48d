// The protobuf wire format of tf.train.SequenceExample, by hand: the few messages GNS records use, in packed
// and unpacked encodings, fields in any order, unknown fields skipped. Parsed values that are bytes point
// into the input (string_view), so a record's bulk data is not copied.
#pragma once

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace dmcf::data::pb {

enum WireType { varint = 0, fixed64 = 1, len = 2, fixed32 = 5 };

// Reading: a view of one message's bytes; `base` is the offset of its first byte in the whole record for messages.
class Reader {
 public:
  Reader(std::string_view s, std::size_t base) : s_(s), base_(base) {}
  bool done() const { return pos_ >= s_.size(); }

  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error("malformed protobuf at byte " + std::to_string(base_ + pos_) + ": " + what);
  }

  std::uint64_t read_varint() {
    std::uint64_t v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      if (pos_ >= s_.size()) fail("truncated varint");
      const auto b = static_cast<unsigned char>(s_[pos_++]);
      v |= std::uint64_t(b & 0x7f) << shift;
      if (!(b & 0x80)) return v;
    }
    fail("varint longer than 10 bytes");
  }

  // Reads a tag; returns the field number and sets `wire`.
  std::uint64_t read_tag(int& wire) {
    const std::uint64_t tag = read_varint();
    wire = int(tag & 7);
    if ((tag >> 3) == 0) fail("field number 0");
    return tag >> 3;
  }

  // The payload of a length-delimited field, as a reader positioned at its start.
  Reader read_len() {
    const std::uint64_t n = read_varint();
    if (n > s_.size() - pos_)
      fail("length " + std::to_string(n) + " runs past the end of its message (" + std::to_string(s_.size() - pos_) +
           " bytes left)");
    Reader sub(s_.substr(pos_, std::size_t(n)), base_ + pos_);
    pos_ += std::size_t(n);
    return sub;
  }

  std::uint32_t read_fixed32() {
    if (s_.size() - pos_ < 4) fail("truncated fixed32");
    std::uint32_t v;
    std::memcpy(&v, s_.data() + pos_, 4);  // little-endian on every target we build for
    pos_ += 4;
    return v;
  }

  void skip(int wire) {
    switch (wire) {
      case varint: read_varint(); return;
      case fixed64:
        if (s_.size() - pos_ < 8) fail("truncated fixed64");
        pos_ += 8;
        return;
      case len: read_len(); return;
      case fixed32: read_fixed32(); return;
      default: fail("unsupported wire type " + std::to_string(wire));
    }
  }

  void expect(int wire, int want, std::uint64_t field, const char* message) {
    if (wire != want)
      fail(std::string(message) + " field " + std::to_string(field) + " has wire type " + std::to_string(wire) +
           ", expected " + std::to_string(want));
  }

  std::string_view rest() const { return s_.substr(pos_); }

 private:
  std::string_view s_;
  std::size_t base_;
  std::size_t pos_ = 0;
};


// tf.train.Feature: oneof {1 BytesList, 2 FloatList, 3 Int64List}.
struct Feature {
  enum class Kind { none, bytes, floats, int64s };
  Kind kind = Kind::none;
  std::vector<std::string_view> bytes;
  std::vector<float> floats;
  std::vector<std::int64_t> int64s;
};

// tf.train.SequenceExample {1 context: Features, 2 feature_lists: FeatureLists}.
struct SequenceExample {
  std::vector<std::pair<std::string_view, Feature>> context;
  std::vector<std::pair<std::string_view, std::vector<Feature>>> feature_lists;

  // The entry for key, or nullptr; with repeated keys the last wins, as for protobuf maps.
  const Feature* context_feature(std::string_view key) const;
  const std::vector<Feature>* feature_list(std::string_view key) const;
};

// Throws std::runtime_error "malformed protobuf at byte B: ..." (B counted from the start of `bytes`).
SequenceExample parse_sequence_example(std::string_view bytes);

// Writing.
std::size_t varint_size(std::uint64_t v);
void put_varint(std::string& out, std::uint64_t v);
// Tag and length of a length-delimited field whose payload (of `length` bytes) the caller appends.
void put_len_header(std::string& out, int field, std::uint64_t length);
// The size of a length-delimited field with a payload of `length` bytes.
inline std::uint64_t len_field_size(std::uint64_t length) { return 1 + varint_size(length) + length; }

}  // namespace dmcf::data::pb
