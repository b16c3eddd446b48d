// The protobuf wire format of tf.train.SequenceExample, by hand: the few messages GNS records use, in packed
// and unpacked encodings, fields in any order, unknown fields skipped. Parsed values that are bytes point
// into the input (string_view), so a record's bulk data is not copied.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace dmcf::data::pb {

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
