// GNS data sets: metadata.json + {split}.tfrecord of tf.train.SequenceExample records (formats.md 1.2-1.3).
#include <algorithm>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include "data/formats.h"
#include "output/text.h"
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
  read_shared_keys(j, md, file);
  for (const auto& [k, v] : j.items())
    if (std::find(std::begin(kTypedKeys), std::end(kTypedKeys), k) == std::end(kTypedKeys) && !is_shared_key(k))
      md.extra[k] = v;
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
  write_shared_keys(md, j);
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
  check_finite(out);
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
      complete_from_metadata(out, md_);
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

// Whether every trajectory has the same value of something GNS keeps once for the whole data set.
class SameForAll {
 public:
  // Returns false (from then on) once two trajectories disagreed.
  bool observe(const std::string& value) {
    if (!seen_) seen_ = true, value_ = value;
    agree_ = agree_ && value == value_;
    return agree_;
  }
  bool agree() const { return seen_ && agree_; }
  bool all(const std::string& value) const { return agree() && value_ == value; }

 private:
  bool seen_ = false, agree_ = true;
  std::string value_;
};

std::string bytes_of(const std::vector<float>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(float));
}

class GnsWriter final : public DataSetWriter {
 public:
  GnsWriter(std::string dir, const Metadata& source, const WriteOptions& options)
      : dir_(std::move(dir)), acc_(source, true), source_(source), options_(options) {
    if (!(source.connectivity_radius > 0))
      throw std::runtime_error("GNS metadata.json needs default_connectivity_radius, which the source does not state");
    if (source.sampled_walls && source.bounds.size() == std::size_t(source.dim))
      sample_walls(source.bounds, *source.sampled_walls, walls_, wall_normals_);
  }
  void begin_split(const std::string& name) override {
    writer_ = std::make_unique<TFRecordWriter>(dir_ + "/" + name + ".tfrecord");
  }
  void write(const Trajectory& t) override {
    if (t.position.empty() && t.frames * t.particles > 0)
      throw std::logic_error("GNS writer: trajectory without positions (read with bulk = false?)");
    const std::string which = "trajectory " + std::to_string(t.key);
    try {
      check_finite(t);
    } catch (const std::runtime_error& e) {
      throw std::runtime_error(which + ": " + e.what());
    }
    if (frames_ && t.frames != frames_)
      throw std::runtime_error("GNS needs one frame count for the whole data set: " + which + " has " +
                               std::to_string(t.frames) + " frames, earlier ones " + std::to_string(frames_));
    if (t.frames < 2)
      throw std::runtime_error("GNS needs at least 2 frames (sequence_length >= 1): " + which + " has " +
                               std::to_string(t.frames));
    if (dim_ && t.dim != dim_)
      throw std::runtime_error("GNS needs one dim for the whole data set: " + which + " has dim " +
                               std::to_string(t.dim) + ", earlier ones " + std::to_string(dim_));
    const double dt = t.dt > 0 ? t.dt : source_.dt;
    if (!(dt > 0))
      throw std::runtime_error("GNS metadata.json needs dt, which neither the source nor " + which + " states");
    if (dt_ > 0 && dt != dt_)
      throw std::runtime_error("GNS holds one dt for the whole data set: " + which + " has " + std::to_string(dt) +
                               ", earlier ones " + std::to_string(dt_));
    frames_ = t.frames;
    dim_ = t.dim;
    dt_ = dt;
    refuse_losses(t, Format::gns, losses(t, dt), options_);
    acc_.observe(t);
    write_gns_record(*writer_, t);
  }
  void end_split() override {
    writer_->close();
    writer_.reset();
  }
  void finish() override {
    Metadata md = acc_.result();
    md.dt = dt_ > 0 ? dt_ : md.dt;
    if (!(md.dt > 0)) throw std::runtime_error("GNS metadata.json needs dt, which the source does not state");
    if (md.bounds.size() != std::size_t(md.dim))
      throw std::runtime_error("GNS metadata.json needs bounds for dim " + std::to_string(md.dim) +
                               ", the source has " + std::to_string(md.bounds.size()) + " pairs");
    for (std::size_t d = 0; d < md.bounds.size(); ++d)
      if (!(md.bounds[d][0] < md.bounds[d][1]))
        throw std::runtime_error("GNS metadata.json needs bounds with min < max; the positions span [" +
                                 std::to_string(md.bounds[d][0]) + ", " + std::to_string(md.bounds[d][1]) +
                                 "] on axis " + std::to_string(d) + " and the source states no bounds");
    if (md.vel_mean.size() != std::size_t(md.dim) || md.acc_mean.size() != std::size_t(md.dim))
      throw std::runtime_error("GNS metadata.json needs vel/acc statistics, which the source does not state and " +
                               std::to_string(md.frames) + " frames per trajectory do not give");
    if (md.roles.empty()) md.roles = gns_roles();
    // What every trajectory shares, and only that. The gravity is the source's where the trajectories have that
    // one (in float32): it keeps its float64 digits.
    md.gravity.clear();
    if (gravity_.agree()) {
      const std::vector<float> stated(source_.gravity.begin(), source_.gravity.end());
      md.gravity = stated == first_gravity_ ? source_.gravity
                                            : std::vector<double>(first_gravity_.begin(), first_gravity_.end());
    }
    if (!boundary_.all("walls")) md.sampled_walls.reset();
    md.forward_difference_velocity = velocity_.all("forward");
    output::write_text(dir_ + "/metadata.json", gns_metadata_json(md).dump(2) + "\n");
  }

 private:
  // What GNS cannot hold of `t`: velocities other than forward differences, gravity other than one for the data
  // set, boundary samples other than the walls sampled from the bounds, mass, viscosity and scene ids.
  std::vector<std::pair<Field, std::string>> losses(const Trajectory& t, double dt) {
    std::vector<std::pair<Field, std::string>> out;
    const std::size_t row = std::size_t(t.particles) * std::size_t(t.dim);
    const bool forward =
        !t.velocity.empty() &&
        bytes_of(t.velocity) == bytes_of(forward_difference_velocity(t.position, std::size_t(t.frames), row, dt));
    if (!t.velocity.empty() && !forward) {
      out.push_back({Field::velocity, "velocities that are not forward differences of the positions"});
      velocity_.observe("other");
    } else if (!velocity_.observe(forward ? "forward" : "")) {
      out.push_back({Field::velocity, "velocities in some trajectories only"});
    }
    if (!written_) first_gravity_ = t.gravity;
    if (!gravity_.observe(bytes_of(t.gravity)))
      out.push_back({Field::gravity, "a gravity that differs between trajectories"});
    const bool walls = !t.boundary_position.empty() && bytes_of(t.boundary_position) == bytes_of(walls_) &&
                       bytes_of(t.boundary_normal) == bytes_of(wall_normals_);
    if (!t.boundary_position.empty() && !walls) {
      out.push_back({Field::boundary, std::to_string(t.boundary_points()) +
                                          " boundary samples that are not walls sampled from the bounds"});
      boundary_.observe("other");
    } else if (!boundary_.observe(walls ? "walls" : "")) {
      out.push_back({Field::boundary, "boundary samples in some trajectories only"});
    }
    if (!t.mass.empty()) out.push_back({Field::mass, "mass"});
    if (!t.viscosity.empty()) out.push_back({Field::viscosity, "viscosity"});
    if (!t.scene_id.empty()) out.push_back({Field::scene_id, "the scene id"});
    written_ = true;
    return out;
  }

  std::string dir_;
  MetadataAccumulator acc_;
  Metadata source_;
  WriteOptions options_;
  std::unique_ptr<TFRecordWriter> writer_;
  std::int64_t frames_ = 0;
  int dim_ = 0;
  double dt_ = 0;
  bool written_ = false;
  std::vector<float> walls_, wall_normals_, first_gravity_;
  SameForAll velocity_, gravity_, boundary_;
};

}  // namespace

std::unique_ptr<TrajectoryReader> gns_reader(const std::string& file, const Metadata& md) {
  return std::make_unique<GnsReader>(file, md);
}

std::unique_ptr<DataSetWriter> gns_writer(const std::string& dir, const Metadata& source,
                                          const WriteOptions& options) {
  return std::make_unique<GnsWriter>(dir, source, options);
}

}  // namespace dmcf::data
