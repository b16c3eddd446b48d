// GNS data sets: metadata.json + {split}.tfrecord of tf.train.SequenceExample records (formats.md 1.2-1.3).
#include <algorithm>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include "data/formats.h"
#include "data/protobuf.h"

namespace dmcf::data {

namespace {

const char* const kStatKeys[] = {"vel_mean", "vel_std", "acc_mean", "acc_std"};
const char* const kTypedKeys[] = {"bounds", "sequence_length", "dim", "dt", "default_connectivity_radius",
                                  "vel_mean", "vel_std", "acc_mean", "acc_std", "context_mean", "context_std",
                                  "particle_roles"};

std::vector<double>* stat_field(Metadata& md, int i) {
  std::vector<double>* f[] = {&md.vel_mean, &md.vel_std, &md.acc_mean, &md.acc_std};
  return f[i];
}

[[noreturn]] void not_gns(const char* what) {
  throw std::runtime_error(std::string("not a GNS SequenceExample: missing ") + what);
}

}  // namespace

Metadata read_gns_metadata(const std::string& file) {
  const nlohmann::json j = read_json_file(file);
  Metadata md;
  md.dim = int(json_field::integer(j, "dim", file));
  if (md.dim != 2 && md.dim != 3)
    throw std::runtime_error(file + ": key 'dim': expected 2 or 3, found " + std::to_string(md.dim));
  const std::int64_t seq = json_field::integer(j, "sequence_length", file);
  if (seq < 1) throw std::runtime_error(file + ": key 'sequence_length': expected >= 1, found " + std::to_string(seq));
  md.frames = seq + 1;  // GNS stores one frame more than sequence_length
  md.dt = json_field::number(j, "dt", file);
  md.connectivity_radius = json_field::number(j, "default_connectivity_radius", file);
  md.bounds = json_field::bounds(j, "bounds", std::size_t(md.dim), file);
  for (int i = 0; i < 4; ++i) *stat_field(md, i) = json_field::numbers(j, kStatKeys[i], std::size_t(md.dim), file);
  if (json_field::has(j, "context_mean")) {
    const auto& c = j["context_mean"];
    const std::size_t n = c.is_array() ? c.size() : 0;
    md.context_mean = json_field::numbers(j, "context_mean", n, file);
    md.context_std = json_field::numbers(j, "context_std", n, file);
  }
  md.roles = json_field::has(j, "particle_roles") ? roles_from_json(j["particle_roles"], file) : gns_roles();
  for (const auto& [k, v] : j.items())
    if (std::find(std::begin(kTypedKeys), std::end(kTypedKeys), k) == std::end(kTypedKeys)) md.extra[k] = v;
  return md;
}

nlohmann::json gns_metadata_json(const Metadata& md) {
  nlohmann::json j = md.extra;
  j["bounds"] = md.bounds;
  j["sequence_length"] = md.frames - 1;
  j["dim"] = md.dim;
  j["dt"] = md.dt;
  j["default_connectivity_radius"] = md.connectivity_radius;
  j["vel_mean"] = md.vel_mean;
  j["vel_std"] = md.vel_std;
  j["acc_mean"] = md.acc_mean;
  j["acc_std"] = md.acc_std;
  if (!md.context_mean.empty()) {
    j["context_mean"] = md.context_mean;
    j["context_std"] = md.context_std;
  }
  j["particle_roles"] = roles_to_json(md.roles);
  return j;
}

void decode_gns_record(RecordBuffer& rec, const Metadata& md, Trajectory& out) {
  const pb::SequenceExample ex = pb::parse_sequence_example(std::string_view(rec.data(), rec.size));
  const std::vector<pb::Feature>* pos = ex.feature_list("position");
  if (!pos) not_gns("feature_lists.position");
  const pb::Feature* pt = ex.context_feature("particle_type");
  if (!pt) not_gns("context.particle_type");
  if (pt->kind != pb::Feature::Kind::bytes || pt->bytes.size() != 1)
    throw std::runtime_error("context.particle_type: expected a BytesList with one value, found " +
                             std::to_string(pt->bytes.size()) + " bytes values");
  const std::string_view types = pt->bytes[0];
  if (types.size() % 8)
    throw std::runtime_error("context.particle_type has " + std::to_string(types.size()) +
                             " bytes, not a multiple of 8 (one int64 per particle)");
  const std::int64_t n = std::int64_t(types.size() / 8);

  std::uint64_t bytes = 0;
  for (const auto& f : *pos) {
    if (f.kind != pb::Feature::Kind::bytes)
      throw std::runtime_error("feature_lists.position: expected BytesList features");
    for (auto v : f.bytes) bytes += v.size();
  }
  const std::uint64_t t_dim = std::uint64_t(md.frames) * std::uint64_t(md.dim);
  if (bytes % (4 * t_dim))
    throw std::runtime_error("feature_lists.position has " + std::to_string(bytes) +
                             " bytes, not divisible by 4 * T * dim = " + std::to_string(4 * t_dim) + " (T = " +
                             std::to_string(md.frames) + " frames = sequence_length + 1, dim " +
                             std::to_string(md.dim) + ")");
  const auto n_pos = std::int64_t(bytes / (4 * t_dim));
  if (n_pos != n)
    throw std::runtime_error("particle counts disagree: feature_lists.position holds " + std::to_string(n_pos) +
                             " particles per frame, context.particle_type " + std::to_string(n));

  out.velocity.clear();
  out.gravity.clear();
  out.boundary_position.clear();
  out.boundary_normal.clear();
  out.mass.clear();
  out.viscosity.clear();
  out.scene_id.clear();
  out.dim = md.dim;
  out.frames = md.frames;
  out.particles = n;
  out.dt = md.dt;
  const pb::Feature* key = ex.context_feature("key");
  out.key = key && key->kind == pb::Feature::Kind::int64s && !key->int64s.empty() ? key->int64s[0] : 0;
  out.particle_type.resize(std::size_t(n));
  if (n) std::memcpy(out.particle_type.data(), types.data(), types.size());  // little-endian int64, as the host

  out.step_context.clear();
  if (const auto* ctx = ex.feature_list("step_context")) {
    for (const auto& f : *ctx) {
      if (f.kind != pb::Feature::Kind::bytes)
        throw std::runtime_error("feature_lists.step_context: expected BytesList features");
      for (auto v : f.bytes) {
        if (v.size() % 4)
          throw std::runtime_error("feature_lists.step_context value of " + std::to_string(v.size()) +
                                   " bytes, not a multiple of 4");
        const std::size_t old = out.step_context.size();
        out.step_context.resize(old + v.size() / 4);
        if (!v.empty()) std::memcpy(out.step_context.data() + old, v.data(), v.size());
      }
    }
    if (out.step_context.size() % std::size_t(md.frames))
      throw std::runtime_error("feature_lists.step_context has " + std::to_string(out.step_context.size()) +
                               " floats, not divisible by T = " + std::to_string(md.frames));
  }

  // Move the position bytes to the front of the record buffer, in order. Every value lies at or after its
  // destination, so memmove never overwrites bytes still to be moved; the context above was copied out first.
  char* dst = rec.data();
  for (const auto& f : *pos)
    for (auto v : f.bytes) {
      if (v.empty()) continue;  // memmove needs valid pointers even for 0 bytes
      std::memmove(dst, v.data(), v.size());
      dst += v.size();
    }
  rec.storage.resize(std::size_t(bytes / 4));
  out.position.swap(rec.storage);
  check_finite_positions(out);
}

void write_gns_record(TFRecordWriter& w, const Trajectory& t) {
  using pb::len_field_size;
  // context: key (Int64List) and particle_type (BytesList with the raw int64 array).
  std::string key_feature, type_feature, context;
  {
    std::string ints;
    pb::put_varint(ints, std::uint64_t(t.key));
    std::string list;
    pb::put_len_header(list, 1, ints.size());
    list += ints;
    pb::put_len_header(key_feature, 3, list.size());
    key_feature += list;
  }
  {
    const std::size_t nb = t.particle_type.size() * 8;
    std::string list;
    pb::put_len_header(list, 1, nb);
    list.append(reinterpret_cast<const char*>(t.particle_type.data()), nb);
    pb::put_len_header(type_feature, 1, list.size());
    type_feature += list;
  }
  const auto add_entry = [](std::string& out, std::string_view key, const std::string& value) {
    std::string entry;
    pb::put_len_header(entry, 1, key.size());
    entry += key;
    pb::put_len_header(entry, 2, value.size());
    entry += value;
    pb::put_len_header(out, 1, entry.size());
    out += entry;
  };
  add_entry(context, "key", key_feature);
  add_entry(context, "particle_type", type_feature);

  // feature_lists: position, one Feature{BytesList{frame}} per frame, streamed; step_context built whole.
  const std::uint64_t frame_bytes = std::uint64_t(t.particles) * std::uint64_t(t.dim) * 4;
  const std::uint64_t bytes_list = len_field_size(frame_bytes);
  const std::uint64_t feature = len_field_size(bytes_list);
  const std::uint64_t feature_list = std::uint64_t(t.frames) * len_field_size(feature);
  const std::string_view pos_key = "position";
  const std::uint64_t pos_entry = len_field_size(pos_key.size()) + len_field_size(feature_list);
  std::string ctx_entries;
  if (!t.step_context.empty()) {
    const std::size_t per = t.step_context.size() / std::size_t(t.frames) * 4;
    std::string list;
    for (std::int64_t f = 0; f < t.frames; ++f) {
      std::string bl, ft;
      pb::put_len_header(bl, 1, per);
      bl.append(reinterpret_cast<const char*>(t.step_context.data()) + f * per, per);
      pb::put_len_header(ft, 1, bl.size());
      ft += bl;
      pb::put_len_header(list, 1, ft.size());
      list += ft;
    }
    add_entry(ctx_entries, "step_context", list);
  }
  const std::uint64_t lists = len_field_size(pos_entry) + ctx_entries.size();
  const std::uint64_t total = len_field_size(context.size()) + len_field_size(lists);

  std::string head;
  pb::put_len_header(head, 1, context.size());
  head += context;
  pb::put_len_header(head, 2, lists);
  pb::put_len_header(head, 1, pos_entry);
  pb::put_len_header(head, 1, pos_key.size());
  head += pos_key;
  pb::put_len_header(head, 2, feature_list);
  w.begin(total);
  w.append(head.data(), head.size());
  std::string frame_head;
  for (std::int64_t f = 0; f < t.frames; ++f) {
    frame_head.clear();
    pb::put_len_header(frame_head, 1, feature);
    pb::put_len_header(frame_head, 1, bytes_list);
    pb::put_len_header(frame_head, 1, frame_bytes);
    w.append(frame_head.data(), frame_head.size());
    w.append(t.position.data() + std::size_t(f) * std::size_t(frame_bytes / 4), std::size_t(frame_bytes));
  }
  w.append(ctx_entries.data(), ctx_entries.size());
  w.end();
}

namespace {

class GnsReader final : public TrajectoryReader {
 public:
  GnsReader(const std::string& file, const Metadata& md) : reader_(file), md_(md) {}
  bool next(Trajectory& out) override {
    // Reuse the previous trajectory's positions as the record buffer: one large buffer alive, not two.
    rec_.storage.swap(out.position);
    if (!reader_.next(rec_)) return false;
    try {
      decode_gns_record(rec_, md_, out);
    } catch (const std::exception& e) {
      throw std::runtime_error(reader_.where() + " (trajectory " + std::to_string(reader_.record_index()) +
                               "): " + e.what());
    }
    return true;
  }
  std::uint64_t bytes_done() const override { return reader_.source().progress_done(); }
  std::uint64_t bytes_total() const override { return reader_.source().progress_total(); }

 private:
  TFRecordReader reader_;
  Metadata md_;
  RecordBuffer rec_;
};

class GnsWriter final : public DataSetWriter {
 public:
  GnsWriter(std::string dir, const Metadata& source) : dir_(std::move(dir)), acc_(source, true) {}
  void begin_split(const std::string& name) override {
    writer_ = std::make_unique<TFRecordWriter>(dir_ + "/" + name + ".tfrecord");
  }
  void write(const Trajectory& t) override {
    if (t.position.empty() && t.frames * t.particles > 0)
      throw std::logic_error("GNS writer: trajectory without positions (read with bulk = false?)");
    if (frames_ && t.frames != frames_)
      throw std::runtime_error("GNS needs one frame count for the whole data set: trajectory " +
                               std::to_string(t.key) + " has " + std::to_string(t.frames) + " frames, earlier ones " +
                               std::to_string(frames_));
    if (dim_ && t.dim != dim_)
      throw std::runtime_error("GNS needs one dim for the whole data set: trajectory " + std::to_string(t.key) +
                               " has dim " + std::to_string(t.dim) + ", earlier ones " + std::to_string(dim_));
    frames_ = t.frames;
    dim_ = t.dim;
    acc_.observe(t);
    write_gns_record(*writer_, t);
  }
  void end_split() override {
    writer_->close();
    writer_.reset();
  }
  void finish() override {
    Metadata md = acc_.result();
    if (!(md.connectivity_radius > 0))
      throw std::runtime_error("GNS metadata needs default_connectivity_radius, which the source does not have");
    if (!(md.dt > 0)) throw std::runtime_error("GNS metadata needs dt, which the source does not have");
    if (md.roles.empty()) md.roles = gns_roles();
    write_whole_file(dir_ + "/metadata.json", gns_metadata_json(md).dump(2) + "\n");
  }

 private:
  std::string dir_;
  MetadataAccumulator acc_;
  std::unique_ptr<TFRecordWriter> writer_;
  std::int64_t frames_ = 0;
  int dim_ = 0;
};

}  // namespace

std::unique_ptr<TrajectoryReader> gns_reader(const std::string& file, const Metadata& md) {
  return std::make_unique<GnsReader>(file, md);
}

std::unique_ptr<DataSetWriter> gns_writer(const std::string& dir, const Metadata& source) {
  return std::make_unique<GnsWriter>(dir, source);
}

}  // namespace dmcf::data
