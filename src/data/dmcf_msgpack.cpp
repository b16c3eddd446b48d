// DMCF / DeepLagrangianFluids data: zstd-compressed msgpack lists of frame maps whose arrays are msgpack-numpy
// maps {nd, type, kind, shape, data} (formats.md 2).
#include <zstd.h>
#include <zstd_errors.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <msgpack.hpp>
#include <set>
#include <stdexcept>

#include "data/boundary.h"
#include "data/formats.h"
#include "output/text.h"

namespace dmcf::data {

namespace {

std::string_view as_text(const msgpack::object& o) {
  if (o.type == msgpack::type::STR) return {o.via.str.ptr, o.via.str.size};
  if (o.type == msgpack::type::BIN) return {o.via.bin.ptr, o.via.bin.size};
  return {};
}

bool is_text(const msgpack::object& o) { return o.type == msgpack::type::STR || o.type == msgpack::type::BIN; }

const msgpack::object* map_get(const msgpack::object& map, std::string_view key) {
  if (map.type != msgpack::type::MAP) return nullptr;
  for (std::uint32_t i = 0; i < map.via.map.size; ++i)
    if (is_text(map.via.map.ptr[i].key) && as_text(map.via.map.ptr[i].key) == key) return &map.via.map.ptr[i].val;
  return nullptr;
}

// A decoded array: values as double or float (positions stay float32 bit for bit) and the shape.
struct Array {
  std::vector<std::uint64_t> shape;
  std::vector<float> f32;  // filled for float data
  std::vector<double> f64; // filled for every dtype, for scalars and small arrays
};

template <class T>
void load(const char* p, std::size_t n, Array& a) {
  a.f64.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    T v;
    std::memcpy(&v, p + i * sizeof(T), sizeof(T));
    a.f64[i] = double(v);
  }
}

// Decodes a msgpack-numpy map or a plain msgpack number / list of numbers.
Array decode_array(const msgpack::object& o, std::string_view key, bool want_f32) {
  const auto fail = [&](const std::string& what) -> std::runtime_error {
    return std::runtime_error("key '" + std::string(key) + "': " + what);
  };
  Array a;
  if (o.type == msgpack::type::POSITIVE_INTEGER || o.type == msgpack::type::NEGATIVE_INTEGER ||
      o.type == msgpack::type::FLOAT32 || o.type == msgpack::type::FLOAT64) {
    a.f64 = {o.as<double>()};
    a.f32 = {float(a.f64[0])};
    return a;
  }
  if (o.type == msgpack::type::ARRAY) {
    for (std::uint32_t i = 0; i < o.via.array.size; ++i) {
      const auto& x = o.via.array.ptr[i];
      if (x.type != msgpack::type::POSITIVE_INTEGER && x.type != msgpack::type::NEGATIVE_INTEGER &&
          x.type != msgpack::type::FLOAT32 && x.type != msgpack::type::FLOAT64)
        throw fail("expected a list of numbers");
      a.f64.push_back(x.as<double>());
    }
    a.shape = {a.f64.size()};
    a.f32.assign(a.f64.begin(), a.f64.end());
    return a;
  }
  const msgpack::object* nd = map_get(o, "nd");
  const msgpack::object* type = map_get(o, "type");
  const msgpack::object* data = map_get(o, "data");
  if (!nd || !type || !data || !is_text(*type) || !is_text(*data))
    throw fail("expected a msgpack-numpy map {nd, type, data[, shape]} or a number");
  const std::string_view dtype = as_text(*type);
  if (nd->type == msgpack::type::BOOLEAN && nd->via.boolean) {
    const msgpack::object* shape = map_get(o, "shape");
    if (!shape || shape->type != msgpack::type::ARRAY) throw fail("msgpack-numpy array without a shape list");
    for (std::uint32_t i = 0; i < shape->via.array.size; ++i) {
      if (shape->via.array.ptr[i].type != msgpack::type::POSITIVE_INTEGER) throw fail("shape entries must be >= 0");
      a.shape.push_back(shape->via.array.ptr[i].via.u64);
    }
  }
  std::size_t item = 0;
  if (dtype == "<f4" || dtype == "<i4") item = 4;
  if (dtype == "<f8" || dtype == "<i8") item = 8;
  if (!item)
    throw fail("unknown msgpack array dtype '" + std::string(dtype.substr(0, 16)) + "' (expected <f4, <f8, <i4 or <i8)");
  std::uint64_t count = 1;
  for (auto d : a.shape) {
    if (d && count > (std::uint64_t(1) << 40) / d) throw fail("shape too large");
    count *= d;
  }
  const std::string_view bytes = as_text(*data);
  if (bytes.size() != count * item)
    throw fail("data has " + std::to_string(bytes.size()) + " bytes, shape and dtype " + std::string(dtype) +
               " need " + std::to_string(count * item));
  if (dtype == "<f4") {
    a.f32.resize(std::size_t(count));
    if (count) std::memcpy(a.f32.data(), bytes.data(), bytes.size());
    if (!want_f32) a.f64.assign(a.f32.begin(), a.f32.end());
    return a;
  }
  if (dtype == "<f8") load<double>(bytes.data(), std::size_t(count), a);
  if (dtype == "<i4") load<std::int32_t>(bytes.data(), std::size_t(count), a);
  if (dtype == "<i8") load<std::int64_t>(bytes.data(), std::size_t(count), a);
  if (want_f32) a.f32.assign(a.f64.begin(), a.f64.end());
  return a;
}

// An [n, 3] (or [n, 2]) float array; n is set from it, or checked against n when n >= 0.
std::vector<float> rows(const msgpack::object& frame, const char* key, std::int64_t& n, int& dim, bool required) {
  const msgpack::object* o = map_get(frame, key);
  if (!o) {
    if (required) throw std::runtime_error(std::string("no key '") + key + "'");
    return {};
  }
  Array a = decode_array(*o, key, true);
  if (a.shape.size() != 2 || a.shape[1] < 2 || a.shape[1] > 3)
    throw std::runtime_error(std::string("key '") + key + "': expected shape [N, 3]");
  if (dim && int(a.shape[1]) != dim)
    throw std::runtime_error(std::string("key '") + key + "': " + std::to_string(a.shape[1]) +
                             " components, the positions have " + std::to_string(dim));
  dim = int(a.shape[1]);
  if (n >= 0 && std::int64_t(a.shape[0]) != n)
    throw std::runtime_error(std::string("key '") + key + "' has " + std::to_string(a.shape[0]) +
                             " rows, expected " + std::to_string(n));
  n = std::int64_t(a.shape[0]);
  return std::move(a.f32);
}

std::vector<float> per_particle(const msgpack::object& frame, const char* key, std::int64_t n) {
  const msgpack::object* o = map_get(frame, key);
  if (!o) return {};
  Array a = decode_array(*o, key, true);
  if (std::int64_t(a.f32.size()) != n)
    throw std::runtime_error(std::string("key '") + key + "' has " + std::to_string(a.f32.size()) +
                             " values, expected one per particle (" + std::to_string(n) + ")");
  return std::move(a.f32);
}

void append_frame(Trajectory& t, const msgpack::object& frame, bool first) {
  std::int64_t n = first ? -1 : t.particles;
  int dim = first ? 0 : t.dim;
  const std::vector<float> pos = rows(frame, "pos", n, dim, true);
  const std::vector<float> vel = rows(frame, "vel", n, dim, false);
  if (first) {
    t.dim = dim;
    t.particles = n;
    t.particle_type.assign(std::size_t(n), 0);
    t.mass = per_particle(frame, "m", n);
    t.viscosity = per_particle(frame, "viscosity", n);
    if (const auto* g = map_get(frame, "grav")) {
      Array a = decode_array(*g, "grav", true);
      if (int(a.f32.size()) != dim)
        throw std::runtime_error("key 'grav' has " + std::to_string(a.f32.size()) + " values, expected " +
                                 std::to_string(dim));
      t.gravity = a.f32;
    }
    if (const auto* s = map_get(frame, "scene_id"); s && is_text(*s)) t.scene_id = std::string(as_text(*s));
  } else if (vel.empty() != t.velocity.empty()) {
    throw std::runtime_error("key 'vel' present in some frames only");
  }
  // Boundary samples are static: the first frame that has them defines them (DeepLagrangianFluids stores them
  // in frame 0 only, DMCF's conversions in every frame).
  if (t.boundary_position.empty() && map_get(frame, "box")) {
    std::int64_t nb = -1;
    int bd = dim;
    t.boundary_position = rows(frame, "box", nb, bd, true);
    t.boundary_normal = rows(frame, "box_normals", nb, bd, true);
  }
  t.position.insert(t.position.end(), pos.begin(), pos.end());
  t.velocity.insert(t.velocity.end(), vel.begin(), vel.end());
  ++t.frames;
}

std::int64_t frame_id(const msgpack::object& frame) {
  const msgpack::object* o = map_get(frame, "frame_id");
  if (!o) return -1;
  Array a = decode_array(*o, "frame_id", false);
  // A value out of int64's range (or not finite) would make the conversion undefined: refused (the fuzzer
  // found -1.7e55).
  const double v = a.f64.size() == 1 ? a.f64[0] : NAN;
  if (!(std::isfinite(v) && v == std::floor(v) && std::fabs(v) < 9.0e18))
    throw std::runtime_error("key 'frame_id': expected one integer, got " +
                             (a.f64.size() == 1 ? std::to_string(v) : std::to_string(a.f64.size()) + " values"));
  return std::int64_t(v);
}

}  // namespace

std::vector<Trajectory> decode_dmcf_frames(std::string_view bytes) {
  msgpack::object_handle oh;
  try {
    std::size_t off = 0;
    // No element count can exceed the input's size, and binary data is referenced in place, not copied.
    const msgpack::unpack_limit limit(bytes.size(), bytes.size(), bytes.size(), bytes.size(), bytes.size(), 16);
    oh = msgpack::unpack(
        bytes.data(), bytes.size(), off, [](msgpack::type::object_type, std::size_t, void*) { return true; },
        nullptr, limit);
    if (off != bytes.size())
      throw std::runtime_error(std::to_string(bytes.size() - off) + " trailing bytes after the frame list");
  } catch (const msgpack::unpack_error& e) {
    throw std::runtime_error(std::string("not a valid msgpack stream: ") + e.what());
  }
  const msgpack::object& list = oh.get();
  if (list.type != msgpack::type::ARRAY) throw std::runtime_error("expected a msgpack list of frame maps");
  std::vector<Trajectory> out;
  for (std::uint32_t f = 0; f < list.via.array.size; ++f) {
    const msgpack::object& frame = list.via.array.ptr[f];
    try {
      if (frame.type != msgpack::type::MAP) throw std::runtime_error("expected a map");
      const std::int64_t id = frame_id(frame);
      const bool first = out.empty() || id == 0;
      if (first) {
        out.emplace_back();
        out.back().key = std::int64_t(out.size() - 1);
      }
      append_frame(out.back(), frame, first);
    } catch (const msgpack::type_error&) {
      throw std::runtime_error("frame " + std::to_string(f) + ": a value has the wrong msgpack type");
    } catch (const std::exception& e) {
      throw std::runtime_error("frame " + std::to_string(f) + " (trajectory " +
                               std::to_string(out.empty() ? 0 : out.size() - 1) + "): " + e.what());
    }
  }
  for (std::size_t k = 0; k < out.size(); ++k) {
    try {
      check_shapes(out[k]);
      check_finite(out[k]);
    } catch (const std::runtime_error& e) {
      throw std::runtime_error("trajectory " + std::to_string(k) + ": " + e.what());
    }
  }
  return out;
}

std::string zstd_decompress(std::string_view packed) {
  std::unique_ptr<ZSTD_DCtx, size_t (*)(ZSTD_DCtx*)> ctx(ZSTD_createDCtx(), ZSTD_freeDCtx);
  const auto fail = [](std::size_t code, std::size_t at) {
    if (ZSTD_getErrorCode(code) == ZSTD_error_checksum_wrong)
      return std::runtime_error("corrupt: the zstd frame ending at compressed byte " + std::to_string(at) +
                                " does not match its content checksum");
    return std::runtime_error(std::string("not valid zstd data: ") + ZSTD_getErrorName(code) +
                              " (at compressed byte " + std::to_string(at) + ")");
  };
  std::string out;
  ZSTD_inBuffer ib{packed.data(), packed.size(), 0};
  std::size_t ret = 1;
  while (ib.pos < ib.size) {
    const std::size_t old = out.size();
    out.resize(old + ZSTD_DStreamOutSize());
    ZSTD_outBuffer ob{out.data() + old, out.size() - old, 0};
    ret = ZSTD_decompressStream(ctx.get(), &ob, &ib);
    if (ZSTD_isError(ret)) throw fail(ret, ib.pos);
    out.resize(old + ob.pos);
  }
  // Flush what the decoder still holds for a frame whose input is all consumed.
  while (ret != 0) {
    const std::size_t old = out.size();
    out.resize(old + ZSTD_DStreamOutSize());
    ZSTD_outBuffer ob{out.data() + old, out.size() - old, 0};
    ret = ZSTD_decompressStream(ctx.get(), &ob, &ib);
    if (ZSTD_isError(ret)) throw fail(ret, ib.pos);
    out.resize(old + ob.pos);
    if (ret != 0 && ob.pos == 0)
      throw std::runtime_error("truncated: the zstd frame ends early (after " + std::to_string(packed.size()) +
                               " bytes)");
  }
  return out;
}

std::vector<Trajectory> decode_dmcf_file(std::string_view packed) {
  return decode_dmcf_frames(zstd_decompress(packed));
}

std::vector<Trajectory> read_dmcf_file(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error(file + ": cannot open");
  const std::string packed((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  try {
    return decode_dmcf_file(packed);
  } catch (const std::exception& e) {
    throw std::runtime_error(file + ": " + e.what());
  }
}

namespace {

void pack_array(msgpack::packer<msgpack::sbuffer>& p, const float* data, std::vector<std::uint64_t> shape) {
  std::uint64_t n = 1;
  for (auto d : shape) n *= d;
  p.pack_map(5);
  p.pack_bin(2);
  p.pack_bin_body("nd", 2);
  p.pack_true();
  p.pack_bin(4);
  p.pack_bin_body("type", 4);
  p.pack(std::string("<f4"));
  p.pack_bin(4);
  p.pack_bin_body("kind", 4);
  p.pack_bin(0);
  p.pack_bin(5);
  p.pack_bin_body("shape", 5);
  p.pack_array(std::uint32_t(shape.size()));
  for (auto d : shape) p.pack(d);
  p.pack_bin(4);
  p.pack_bin_body("data", 4);
  p.pack_bin(std::uint32_t(n * 4));
  p.pack_bin_body(reinterpret_cast<const char*>(data), std::uint32_t(n * 4));
}

// DMCF data is 3D; 2D data is stored with z = 0.
std::vector<float> to_3d(const float* x, std::size_t rows, int dim) {
  std::vector<float> out(rows * 3, 0.0f);
  for (std::size_t i = 0; i < rows; ++i)
    for (int d = 0; d < dim; ++d) out[i * 3 + std::size_t(d)] = x[i * std::size_t(dim) + std::size_t(d)];
  return out;
}

}  // namespace

std::string encode_dmcf_frames(const Trajectory& t) {
  msgpack::sbuffer buf;
  msgpack::packer<msgpack::sbuffer> p(buf);
  const std::size_t n = std::size_t(t.particles), nd = n * std::size_t(t.dim);
  const std::uint64_t N = n;
  const auto key = [&](const char* k) { p.pack(std::string(k)); };
  const bool pad = t.dim != 3;
  const std::vector<float> box = pad ? to_3d(t.boundary_position.data(), std::size_t(t.boundary_points()), t.dim)
                                     : t.boundary_position;
  const std::vector<float> box_n = pad ? to_3d(t.boundary_normal.data(), std::size_t(t.boundary_points()), t.dim)
                                       : t.boundary_normal;
  p.pack_array(std::uint32_t(t.frames));
  for (std::int64_t f = 0; f < t.frames; ++f) {
    const bool first = f == 0;
    const int entries = 2 + !t.velocity.empty() + !t.mass.empty() + !t.viscosity.empty() + !t.scene_id.empty() +
                        (first && !t.gravity.empty()) + (first && !box.empty()) * 2;
    p.pack_map(std::uint32_t(entries));
    const float* x = t.position.data() + std::size_t(f) * nd;
    key("pos");
    if (pad) {
      pack_array(p, to_3d(x, n, t.dim).data(), {N, 3});
    } else {
      pack_array(p, x, {N, 3});
    }
    if (!t.velocity.empty()) {
      key("vel");
      const float* v = t.velocity.data() + std::size_t(f) * nd;
      pack_array(p, pad ? to_3d(v, n, t.dim).data() : v, {N, 3});
    }
    if (!t.mass.empty()) key("m"), pack_array(p, t.mass.data(), {N});
    if (!t.viscosity.empty()) key("viscosity"), pack_array(p, t.viscosity.data(), {N});
    key("frame_id");
    p.pack(f);
    if (!t.scene_id.empty()) key("scene_id"), p.pack(t.scene_id);
    if (first && !t.gravity.empty()) {
      const std::vector<float> g = pad ? to_3d(t.gravity.data(), 1, t.dim) : t.gravity;
      key("grav");
      pack_array(p, g.data(), {3});
    }
    if (first && !box.empty()) {
      const std::uint64_t nb = std::uint64_t(t.boundary_points());
      key("box");
      pack_array(p, box.data(), {nb, 3});
      key("box_normals");
      pack_array(p, box_n.data(), {nb, 3});
    }
  }
  return std::string(buf.data(), buf.size());
}

void write_dmcf_file(const std::string& file, const Trajectory& t) {
  const std::string raw = encode_dmcf_frames(t);
  std::unique_ptr<ZSTD_CCtx, size_t (*)(ZSTD_CCtx*)> ctx(ZSTD_createCCtx(), ZSTD_freeCCtx);
  ZSTD_CCtx_setParameter(ctx.get(), ZSTD_c_compressionLevel, 3);
  ZSTD_CCtx_setParameter(ctx.get(), ZSTD_c_checksumFlag, 1);  // a flipped byte fails the read
  std::string packed(ZSTD_compressBound(raw.size()), '\0');
  const std::size_t n = ZSTD_compress2(ctx.get(), packed.data(), packed.size(), raw.data(), raw.size());
  if (ZSTD_isError(n)) throw std::runtime_error(file + ": zstd compression failed: " + ZSTD_getErrorName(n));
  packed.resize(n);
  output::write_text(file, packed);
}

namespace {

// Reads file by file; a file can hold several trajectories (frame_id restarts), all decoded at once since one
// DMCF file holds one simulation's frames.
class DmcfReader final : public TrajectoryReader {
 public:
  DmcfReader(std::vector<std::string> files, const Metadata& md) : files_(std::move(files)), md_(md) {
    for (const auto& f : files_) total_ += std::filesystem::file_size(f);
    if (!files_.empty()) fluid_type_ = dmcf_fluid_type(md_);
  }
  bool next(Trajectory& out) override {
    while (pending_.empty()) {
      if (file_ >= files_.size()) return false;
      done_ += file_ ? std::filesystem::file_size(files_[file_ - 1]) : 0;
      pending_ = read_dmcf_file(files_[file_++]);
      std::reverse(pending_.begin(), pending_.end());
      in_file_ = 0;
    }
    out = std::move(pending_.back());
    pending_.pop_back();
    try {
      if (md_.dim == 2 && out.dim == 3) drop_z(out, "metadata.json says dim 2 (z = 0)");
      out.particle_type.assign(std::size_t(out.particles), fluid_type_);
      complete_from_metadata(out, md_);
    } catch (const std::runtime_error& e) {
      throw std::runtime_error(files_[file_ - 1] + ": trajectory " + std::to_string(in_file_) + ": " + e.what());
    }
    ++in_file_;
    out.key = key_++;
    return true;
  }
  std::uint64_t bytes_done() const override {
    return done_ + (file_ ? std::filesystem::file_size(files_[file_ - 1]) : 0);
  }
  std::uint64_t bytes_total() const override { return total_; }

 private:
  std::vector<std::string> files_;
  Metadata md_;
  std::int64_t fluid_type_ = 0;
  std::size_t file_ = 0, in_file_ = 0;
  std::vector<Trajectory> pending_;
  std::int64_t key_ = 0;
  std::uint64_t total_ = 0, done_ = 0;
};

class DmcfWriter final : public DataSetWriter {
 public:
  DmcfWriter(std::string dir, const Metadata& source, const WriteOptions& options)
      : dir_(std::move(dir)), acc_(source, false), source_(source), options_(options) {}
  void begin_split(const std::string& name) override {
    split_ = dir_ + "/" + name;
    std::filesystem::create_directories(split_);
    index_ = 0;
  }
  void write(const Trajectory& t) override {
    const std::string which = "trajectory " + std::to_string(t.key);
    const double dt = t.dt > 0 ? t.dt : source_.dt;
    if (written_ && dt != dt_)
      throw std::runtime_error("DMCF data holds one dt (metadata.json): " + which + " has " + std::to_string(dt) +
                               ", earlier ones " + std::to_string(dt_));
    std::vector<std::pair<Field, std::string>> losses;
    if (!t.step_context.empty()) losses.push_back({Field::step_context, "step_context"});
    std::set<std::int64_t> fluid_types;
    for (auto type : t.particle_type) {
      const auto it = source_.roles.find(type);
      if (it != source_.roles.end() && it->second == Role::fluid) fluid_types.insert(type);
    }
    if (!written_ && !fluid_types.empty()) fluid_type_ = *fluid_types.begin();
    if (fluid_types.size() > 1 || (fluid_types.size() == 1 && *fluid_types.begin() != fluid_type_))
      losses.push_back({Field::particle_type, "fluid particles of several types (DMCF frames hold one)"});
    refuse_losses(t, Format::dmcf, losses, options_);
    try {
      check_finite(t);
    } catch (const std::runtime_error& e) {
      throw std::runtime_error(which + ": " + e.what());
    }
    const Trajectory d = fluid_and_boundary(t, source_, options_);
    walls_added_ = walls_added_ || (t.boundary_position.empty() && !d.boundary_position.empty());
    velocity_filled_ = (written_ ? velocity_filled_ : true) && t.velocity.empty() && !d.velocity.empty();
    written_ = true;
    dt_ = dt;
    acc_.observe(d);
    char name[48];
    std::snprintf(name, sizeof name, "/sim_%05zu.msgpack.zst", index_++);
    write_dmcf_file(split_ + name, d);
  }
  void end_split() override {}
  void finish() override {
    Metadata md = acc_.result();
    // What the frames hold now: particles of one fluid type; boundary particles became "box" samples.
    md.roles = {{fluid_type_, Role::fluid}};
    if (walls_added_) md.sampled_walls = options_.walls;
    md.forward_difference_velocity = md.forward_difference_velocity || (written_ && velocity_filled_);
    if (options_.allow_loss.count(Field::step_context)) md.context_mean.clear(), md.context_std.clear();
    output::write_text(dir_ + "/metadata.json", metadata_json(md).dump(2) + "\n");
  }

 private:
  std::string dir_, split_;
  MetadataAccumulator acc_;
  Metadata source_;
  WriteOptions options_;
  std::size_t index_ = 0;
  bool written_ = false, walls_added_ = false, velocity_filled_ = false;
  double dt_ = 0;
  std::int64_t fluid_type_ = 0;
};

}  // namespace

std::unique_ptr<TrajectoryReader> dmcf_reader(const std::vector<std::string>& files, const Metadata& md) {
  return std::make_unique<DmcfReader>(files, md);
}

std::unique_ptr<DataSetWriter> dmcf_writer(const std::string& dir, const Metadata& source,
                                           const WriteOptions& options) {
  return std::make_unique<DmcfWriter>(dir, source, options);
}

std::int64_t dmcf_fluid_type(const Metadata& md) {
  std::vector<std::int64_t> fluid;
  for (const auto& [id, role] : md.roles)
    if (role == Role::fluid) fluid.push_back(id);
  if (fluid.size() != 1)
    throw std::runtime_error("key 'particle_roles': DMCF frames hold particles of one fluid type; expected one id "
                             "with the role fluid, found " + std::to_string(fluid.size()));
  return fluid[0];
}

}  // namespace dmcf::data
