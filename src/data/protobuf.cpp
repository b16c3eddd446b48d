#include "data/protobuf.h"

#include <cstring>
#include <stdexcept>

namespace dmcf::data::pb {

namespace {

// Switching to another member of the oneof drops the previous one; the same member again merges (appends).
void set_kind(Feature& f, Feature::Kind k) {
  if (f.kind == k) return;
  f = Feature{};
  f.kind = k;
}

void parse_bytes_list(Reader r, Feature& f) {
  set_kind(f, Feature::Kind::bytes);
  while (!r.done()) {
    int wire;
    const auto field = r.read_tag(wire);
    if (field != 1) {
      r.skip(wire);
      continue;
    }
    r.expect(wire, len, field, "BytesList");
    f.bytes.push_back(r.read_len().rest());
  }
}

void parse_float_list(Reader r, Feature& f) {
  set_kind(f, Feature::Kind::floats);
  while (!r.done()) {
    int wire;
    const auto field = r.read_tag(wire);
    if (field != 1) {
      r.skip(wire);
    } else if (wire == fixed32) {
      const std::uint32_t bits = r.read_fixed32();
      float v;
      std::memcpy(&v, &bits, 4);
      f.floats.push_back(v);
    } else if (wire == len) {
      Reader packed = r.read_len();
      const std::string_view b = packed.rest();
      if (b.size() % 4) packed.fail("packed FloatList of " + std::to_string(b.size()) + " bytes, not a multiple of 4");
      const std::size_t old = f.floats.size();
      f.floats.resize(old + b.size() / 4);
      if (!b.empty()) std::memcpy(f.floats.data() + old, b.data(), b.size());
    } else {
      r.expect(wire, len, field, "FloatList");
    }
  }
}

void parse_int64_list(Reader r, Feature& f) {
  set_kind(f, Feature::Kind::int64s);
  while (!r.done()) {
    int wire;
    const auto field = r.read_tag(wire);
    if (field != 1) {
      r.skip(wire);
    } else if (wire == varint) {
      f.int64s.push_back(std::int64_t(r.read_varint()));
    } else if (wire == len) {
      Reader packed = r.read_len();
      while (!packed.done()) f.int64s.push_back(std::int64_t(packed.read_varint()));
    } else {
      r.expect(wire, len, field, "Int64List");
    }
  }
}

void parse_feature(Reader r, Feature& f) {
  while (!r.done()) {
    int wire;
    const auto field = r.read_tag(wire);
    if (field < 1 || field > 3) {
      r.skip(wire);
      continue;
    }
    r.expect(wire, len, field, "Feature");
    if (field == 1) parse_bytes_list(r.read_len(), f);
    if (field == 2) parse_float_list(r.read_len(), f);
    if (field == 3) parse_int64_list(r.read_len(), f);
  }
}

// A map entry {1: string key, 2: value}; the value is parsed by `value` from its reader (or from an empty one
// when absent, which protobuf reads as the default message).
template <class ParseValue>
void parse_map_entry(Reader r, std::string_view& key, ParseValue value) {
  bool seen_value = false;
  while (!r.done()) {
    int wire;
    const auto field = r.read_tag(wire);
    if (field == 1) {
      r.expect(wire, len, field, "map entry");
      key = r.read_len().rest();
    } else if (field == 2) {
      r.expect(wire, len, field, "map entry");
      value(r.read_len());
      seen_value = true;
    } else {
      r.skip(wire);
    }
  }
  if (!seen_value) value(Reader(std::string_view(), 0));
}

// Calls fn(entry) for every field-1 entry of a message, the repeated member of Features, FeatureList and
// FeatureLists; other fields are skipped.
template <class F>
void for_each_entry(Reader r, const char* message, F&& fn) {
  while (!r.done()) {
    int wire;
    const auto field = r.read_tag(wire);
    if (field != 1) {
      r.skip(wire);
      continue;
    }
    r.expect(wire, len, field, message);
    fn(r.read_len());
  }
}

void parse_features(Reader r, std::vector<std::pair<std::string_view, Feature>>& out) {
  for_each_entry(r, "Features", [&](Reader entry) {
    std::string_view key;
    Feature f;
    parse_map_entry(entry, key, [&](Reader v) { parse_feature(v, f); });
    out.emplace_back(key, std::move(f));
  });
}

void parse_feature_list(Reader r, std::vector<Feature>& out) {
  for_each_entry(r, "FeatureList", [&](Reader entry) {
    out.emplace_back();
    parse_feature(entry, out.back());
  });
}

void parse_feature_lists(Reader r, std::vector<std::pair<std::string_view, std::vector<Feature>>>& out) {
  for_each_entry(r, "FeatureLists", [&](Reader entry) {
    std::string_view key;
    std::vector<Feature> list;
    parse_map_entry(entry, key, [&](Reader v) { parse_feature_list(v, list); });
    out.emplace_back(key, std::move(list));
  });
}

}  // namespace

const Feature* SequenceExample::context_feature(std::string_view key) const {
  for (auto it = context.rbegin(); it != context.rend(); ++it)
    if (it->first == key) return &it->second;
  return nullptr;
}

const std::vector<Feature>* SequenceExample::feature_list(std::string_view key) const {
  for (auto it = feature_lists.rbegin(); it != feature_lists.rend(); ++it)
    if (it->first == key) return &it->second;
  return nullptr;
}

SequenceExample parse_sequence_example(std::string_view bytes) {
  SequenceExample ex;
  Reader r(bytes, 0);
  while (!r.done()) {
    int wire;
    const auto field = r.read_tag(wire);
    if (field == 1) {
      r.expect(wire, len, field, "SequenceExample");
      parse_features(r.read_len(), ex.context);
    } else if (field == 2) {
      r.expect(wire, len, field, "SequenceExample");
      parse_feature_lists(r.read_len(), ex.feature_lists);
    } else {
      r.skip(wire);
    }
  }
  return ex;
}

std::size_t varint_size(std::uint64_t v) {
  std::size_t n = 1;
  while (v >= 0x80) {
    v >>= 7;
    ++n;
  }
  return n;
}

void put_varint(std::string& out, std::uint64_t v) {
  while (v >= 0x80) {
    out.push_back(char(0x80 | (v & 0x7f)));
    v >>= 7;
  }
  out.push_back(char(v));
}

void put_len_header(std::string& out, int field, std::uint64_t length) {
  put_varint(out, std::uint64_t(field) << 3 | len);
  put_varint(out, length);
}

}  // namespace dmcf::data::pb
