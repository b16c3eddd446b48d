// HDF5 data sets: {split}.h5 with one group per trajectory ("00000", ...), datasets position [T, N, dim] and
// particle_type [N] as LagrangeBench writes them, plus our extras in the same group (velocity, boundary
// samples, mass, viscosity, step_context; attributes key, dt, gravity, scene_id) and metadata.json beside.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <stdexcept>

#include "data/formats.h"
#include "output/text.h"
#include "data/hdf5_handle.h"

namespace dmcf::data {

namespace {

using h5::Handle;
using h5::has_link;
using h5::shape_text;

// Collects the names of a file's groups; an object HDF5 cannot read stops the listing with an error.
herr_t collect_group(hid_t g, const char* name, const H5L_info_t*, void* data) {
  H5O_info_t info;
  if (H5Oget_info_by_name(g, name, &info, H5P_DEFAULT) < 0) return -1;
  if (info.type == H5O_TYPE_GROUP) static_cast<std::vector<std::string>*>(data)->push_back(name);
  return 0;
}

// The file opened read-only and the names of its trajectories' groups.
Handle open_groups(const std::string& file, std::vector<std::string>& groups) {
  h5::quiet_errors();
  Handle f(H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!f.ok()) throw std::runtime_error(file + ": cannot open as HDF5");
  if (H5Literate(f.get(), H5_INDEX_NAME, H5_ITER_INC, nullptr, &collect_group, &groups) < 0)
    throw std::runtime_error(file + ": cannot list the trajectories' groups (a corrupt file?)");
  return f;
}

// Opens dataset `name` of group `g` and checks its rank; `dims` gets its extent.
Handle open_dataset_of_rank(hid_t g, const char* name, std::size_t rank, std::vector<hsize_t>& dims) {
  Handle d(H5Dopen2(g, name, H5P_DEFAULT), H5Dclose);
  if (!d.ok()) throw std::runtime_error(std::string("cannot open dataset '") + name + "'");
  dims = h5::dims(d.get());
  if (dims.size() != rank)
    throw std::runtime_error(std::string("dataset '") + name + "' has shape " + shape_text(dims) + ", expected " +
                             std::to_string(rank) + " dimensions");
  return d;
}

// Reads dataset `name` of the expected rank into `out` (unless null) as `mem_type`; returns its dims.
template <class T>
std::vector<hsize_t> read(hid_t g, const char* name, std::size_t rank, hid_t mem_type, std::vector<T>* out) {
  std::vector<hsize_t> dims;
  const Handle d = open_dataset_of_rank(g, name, rank, dims);
  if (out) {
    std::size_t n = 1;
    for (auto x : dims) n *= std::size_t(x);
    out->resize(n);
    if (n && H5Dread(d.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out->data()) < 0)
      throw std::runtime_error(std::string("cannot read dataset '") + name + "' (unsupported type or corrupt)");
  }
  return dims;
}

// Frames [first, first + count) of the [T, N, dim] float dataset `name` into `out`.
void read_frames(hid_t g, const char* name, hsize_t first, hsize_t count, std::vector<float>& out) {
  std::vector<hsize_t> dims;
  const Handle d = open_dataset_of_rank(g, name, 3, dims);
  if (first + count > dims[0])
    throw std::runtime_error(std::string("dataset '") + name + "' has shape " + shape_text(dims) + ", no frames " +
                             std::to_string(first) + " to " + std::to_string(first + count - 1));
  const hsize_t start[3] = {first, 0, 0}, extent[3] = {count, dims[1], dims[2]};
  const Handle file_space(H5Dget_space(d.get()), H5Sclose), memory(H5Screate_simple(3, extent, nullptr), H5Sclose);
  out.resize(std::size_t(count * dims[1] * dims[2]));
  if (H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start, nullptr, extent, nullptr) < 0 ||
      (count && H5Dread(d.get(), H5T_NATIVE_FLOAT, memory.get(), file_space.get(), H5P_DEFAULT, out.data()) < 0))
    throw std::runtime_error(std::string("cannot read frames ") + std::to_string(first) + " to " +
                             std::to_string(first + count - 1) + " of dataset '" + name +
                             "' (a corrupt or changed file?)");
}

// A numeric attribute's values, none where the group has no such attribute.
template <class T>
std::vector<T> numbers(hid_t g, const char* name) {
  if (H5Aexists(g, name) <= 0) return {};
  return h5::Attribute(g, name).numbers<T>("");
}

// Trajectory `index` (group `name`) into `t`; with `bulk` false, position and velocity stay empty. Returns
// whether the group holds velocities.
bool read_group(hid_t file, const std::string& name, std::size_t index, const Metadata& md, bool bulk,
                Trajectory& t) {
  Handle g(H5Gopen2(file, name.c_str(), H5P_DEFAULT), H5Gclose);
  if (!g.ok()) throw std::runtime_error("cannot open the group");
  if (!has_link(g.get(), "position")) throw std::runtime_error("no dataset 'position'");
  if (!has_link(g.get(), "particle_type")) throw std::runtime_error("no dataset 'particle_type'");
  const auto pd = read(g.get(), "position", 3, H5T_NATIVE_FLOAT, bulk ? &t.position : nullptr);
  if (!bulk) t.position.clear();
  t.frames = std::int64_t(pd[0]);
  t.particles = std::int64_t(pd[1]);
  t.dim = int(pd[2]);
  if (md.dim && t.dim != md.dim)
    throw std::runtime_error("position has shape " + shape_text(pd) + " but metadata.json says dim " +
                             std::to_string(md.dim));
  const auto td = read(g.get(), "particle_type", 1, H5T_NATIVE_INT64, &t.particle_type);
  if (std::int64_t(td[0]) != t.particles)
    throw std::runtime_error("particle counts disagree: position " + shape_text(pd) + ", particle_type " +
                             shape_text(td));
  const auto optional = [&](const char* ds, std::size_t rank, std::vector<float>& out, bool read_it) {
    out.clear();
    if (!has_link(g.get(), ds)) return false;
    const auto dims = read(g.get(), ds, rank, H5T_NATIVE_FLOAT, read_it ? &out : nullptr);
    if (rank == 3 && !read_it && dims != pd)
      throw std::runtime_error(std::string("dataset '") + ds + "' has shape " + shape_text(dims) + ", position " +
                               shape_text(pd));
    return true;
  };
  const bool has_velocity = optional("velocity", 3, t.velocity, bulk);
  optional("boundary_position", 2, t.boundary_position, true);
  optional("boundary_normal", 2, t.boundary_normal, true);
  optional("mass", 1, t.mass, true);
  optional("viscosity", 1, t.viscosity, true);
  optional("step_context", 2, t.step_context, true);
  const auto key = numbers<std::int64_t>(g.get(), "key");
  t.key = key.empty() ? std::int64_t(index) : key[0];
  const auto dt = numbers<double>(g.get(), "dt");
  t.dt = dt.empty() ? md.dt : dt[0];
  t.gravity = numbers<float>(g.get(), "gravity");
  t.scene_id = H5Aexists(g.get(), "scene_id") > 0 ? h5::Attribute(g.get(), "scene_id").text("") : std::string();
  complete_from_metadata(t, md);
  check_shapes(t);
  check_finite(t);
  return has_velocity;
}

std::uint64_t file_size(const std::string& file) {
  std::error_code ec;
  const auto n = std::filesystem::file_size(file, ec);
  return ec ? 0 : std::uint64_t(n);
}

class Hdf5Reader final : public TrajectoryReader {
 public:
  Hdf5Reader(std::string file, const Metadata& md, ReadOptions options)
      : file_(std::move(file)), md_(md), options_(options), f_(open_groups(file_, groups_)), total_(file_size(file_)) {}

  bool next(Trajectory& out) override {
    if (index_ >= groups_.size()) return false;
    const std::string& name = groups_[index_++];
    try {
      read_group(f_.get(), name, index_ - 1, md_, options_.bulk, out);
    } catch (const std::exception& e) {
      throw std::runtime_error(file_ + ": group '" + name + "' (trajectory " + std::to_string(index_ - 1) +
                               "): " + e.what());
    }
    return true;
  }
  // HDF5 does not tell how far into the file a group lies: progress counts groups, scaled to the file size.
  std::uint64_t bytes_done() const override { return groups_.empty() ? total_ : total_ * index_ / groups_.size(); }
  std::uint64_t bytes_total() const override { return total_; }

 private:
  std::string file_;
  Metadata md_;
  ReadOptions options_;
  std::vector<std::string> groups_;
  Handle f_;
  std::size_t index_ = 0;
  std::uint64_t total_ = 0;
};

// Every dataset is chunked with a Fletcher-32 checksum, so that a flipped byte fails the read; those of two or
// more dimensions are compressed too.
void write_chunked(hid_t g, const char* name, hid_t file_type, hid_t mem_type, const void* data,
                   const std::vector<hsize_t>& dims) {
  const Handle plist(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  hsize_t elems = 1;
  for (auto d : dims) elems *= d;
  if (elems > 0) {
    // Chunks of whole frames, about 1 MiB each, shuffled and deflated: compact and cheap to read frame-wise.
    std::vector<hsize_t> chunk = dims;
    hsize_t per = 4;
    for (std::size_t i = 1; i < dims.size(); ++i) per *= dims[i];
    chunk[0] = std::max<hsize_t>(1, std::min<hsize_t>(dims[0], (hsize_t(1) << 20) / std::max<hsize_t>(per, 1)));
    H5Pset_chunk(plist.get(), int(chunk.size()), chunk.data());
    if (dims.size() >= 2) {
      H5Pset_shuffle(plist.get());
      H5Pset_deflate(plist.get(), 4);
    }
    H5Pset_fletcher32(plist.get());
  }
  h5::write_dataset(g, name, file_type, mem_type, data, dims, "", plist.get());
}

class Hdf5Writer final : public DataSetWriter {
 public:
  Hdf5Writer(std::string dir, const Metadata& source) : dir_(std::move(dir)), acc_(source, false) {
    h5::quiet_errors();
  }
  void begin_split(const std::string& name) override {
    path_ = dir_ + "/" + name + ".h5";
    // The HDF5 1.10 file format: its superblock, object headers, group heaps and chunk indexes carry checksums.
    const Handle access(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
    H5Pset_libver_bounds(access.get(), H5F_LIBVER_V110, H5F_LIBVER_V110);
    f_ = Handle(H5Fcreate(path_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, access.get()), H5Fclose);
    if (!f_.ok()) throw std::runtime_error(path_ + ": cannot create");
    index_ = 0;
  }
  void write(const Trajectory& t) override {
    if (t.position.empty() && t.frames * t.particles > 0)
      throw std::logic_error("HDF5 writer: trajectory without positions (read with bulk = false?)");
    try {
      check_finite(t);
    } catch (const std::runtime_error& e) {
      throw std::runtime_error("trajectory " + std::to_string(t.key) + ": " + e.what());
    }
    acc_.observe(t);
    char name[32];
    std::snprintf(name, sizeof name, "%05zu", index_++);
    try {
      Handle g(H5Gcreate2(f_.get(), name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
      if (!g.ok()) throw std::runtime_error("cannot create the group");
      const hsize_t T = hsize_t(t.frames), N = hsize_t(t.particles), D = hsize_t(t.dim);
      write_chunked(g.get(), "position", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, t.position.data(), {T, N, D});
      write_chunked(g.get(), "particle_type", H5T_STD_I64LE, H5T_NATIVE_INT64, t.particle_type.data(), {N});
      if (!t.velocity.empty())
        write_chunked(g.get(), "velocity", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, t.velocity.data(), {T, N, D});
      if (!t.boundary_position.empty()) {
        const hsize_t nb = hsize_t(t.boundary_points());
        write_chunked(g.get(), "boundary_position", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, t.boundary_position.data(),
                      {nb, D});
        write_chunked(g.get(), "boundary_normal", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, t.boundary_normal.data(),
                      {nb, D});
      }
      if (!t.mass.empty()) write_chunked(g.get(), "mass", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, t.mass.data(), {N});
      if (!t.viscosity.empty())
        write_chunked(g.get(), "viscosity", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, t.viscosity.data(), {N});
      if (!t.step_context.empty())
        write_chunked(g.get(), "step_context", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, t.step_context.data(),
                      {T, hsize_t(t.step_context.size()) / T});
      h5::write_attribute(g.get(), "key", H5T_NATIVE_INT64, &t.key, {1}, "");
      if (t.dt > 0) h5::write_attribute(g.get(), "dt", H5T_NATIVE_DOUBLE, &t.dt, {1}, "");
      if (!t.gravity.empty())
        h5::write_attribute(g.get(), "gravity", H5T_NATIVE_FLOAT, t.gravity.data(), {t.gravity.size()}, "");
      if (!t.scene_id.empty()) {
        const Handle type = h5::string_type(t.scene_id.size());
        h5::write_attribute(g.get(), "scene_id", type.get(), t.scene_id.data(), {}, "");
      }
    } catch (const std::exception& e) {
      throw std::runtime_error(path_ + ": group '" + name + "': " + e.what());
    }
  }
  void end_split() override {
    if (H5Fflush(f_.get(), H5F_SCOPE_GLOBAL) < 0) throw std::runtime_error(path_ + ": write failed");
    f_ = Handle();
  }
  void finish() override { output::write_text(dir_ + "/metadata.json", metadata_json(acc_.result()).dump(2) + "\n"); }

 private:
  std::string dir_, path_;
  MetadataAccumulator acc_;
  Handle f_;
  std::size_t index_ = 0;
};

}  // namespace

namespace {

// HDF5 (as Debian builds it) is not thread-safe: every random-access read in the process takes this lock.
std::mutex& hdf5_lock() {
  static std::mutex m;
  return m;
}

// Frames per chunk of a group's positions; 1 when they are not chunked.
std::int64_t position_chunk_frames(hid_t file, const std::string& group) {
  const Handle d(H5Dopen2(file, (group + "/position").c_str(), H5P_DEFAULT), H5Dclose);
  const Handle plist(d.ok() ? H5Dget_create_plist(d.get()) : -1, H5Pclose);
  hsize_t chunk[3] = {1, 1, 1};
  if (!plist.ok() || H5Pget_layout(plist.get()) != H5D_CHUNKED || H5Pget_chunk(plist.get(), 3, chunk) != 3) return 1;
  return std::int64_t(std::max<hsize_t>(1, chunk[0]));
}

}  // namespace

struct Hdf5Frames::Impl {
  std::string file;
  Metadata md;
  std::vector<std::string> groups;
  Handle f;
  std::vector<Trajectory> headers;
  std::vector<bool> has_velocity;
  std::vector<std::int64_t> chunk_frames;
  std::uint64_t size = 0;
  std::filesystem::file_time_type modified;
};

Hdf5Frames::Hdf5Frames(const std::string& file, const Metadata& md) : impl_(std::make_unique<Impl>()) {
  const std::lock_guard<std::mutex> lock(hdf5_lock());
  Impl& m = *impl_;
  m.file = file;
  m.md = md;
  m.f = open_groups(file, m.groups);
  m.size = file_size(file);
  std::error_code ec;
  m.modified = std::filesystem::last_write_time(file, ec);
  m.headers.resize(m.groups.size());
  for (std::size_t k = 0; k < m.groups.size(); ++k) {
    try {
      m.has_velocity.push_back(read_group(m.f.get(), m.groups[k], k, md, false, m.headers[k]));
      m.chunk_frames.push_back(position_chunk_frames(m.f.get(), m.groups[k]));
    } catch (const std::exception& e) {
      throw std::runtime_error(file + ": group '" + m.groups[k] + "' (trajectory " + std::to_string(k) + "): " +
                               e.what());
    }
  }
}

Hdf5Frames::~Hdf5Frames() {
  const std::lock_guard<std::mutex> lock(hdf5_lock());
  impl_.reset();
}

std::size_t Hdf5Frames::size() const { return impl_->headers.size(); }
const Trajectory& Hdf5Frames::header(std::size_t k) const { return impl_->headers.at(k); }
std::int64_t Hdf5Frames::chunk_frames(std::size_t k) const { return impl_->chunk_frames.at(k); }

void Hdf5Frames::read(std::size_t k, std::int64_t first, std::int64_t count, Trajectory& out) const {
  const Impl& m = *impl_;
  const Trajectory& h = m.headers.at(k);
  const std::string frames = "frames " + std::to_string(first) + " to " + std::to_string(first + count - 1);
  const std::string where = m.file + ": group '" + m.groups[k] + "' (trajectory " + std::to_string(k) + ")";
  if (first < 0 || count < 1 || first + count > h.frames)
    throw std::out_of_range(where + ": " + frames + " requested of " + std::to_string(h.frames));
  // Velocities computed from positions need the next frame (and, for the last frame alone, the one before).
  const bool forward = !m.has_velocity[k] && m.md.forward_difference_velocity && h.dt > 0;
  const std::int64_t after = forward && first + count < h.frames ? 1 : 0;
  const std::int64_t before = forward && count + after < 2 && first > 0 ? 1 : 0;
  out = h;
  {
    const std::lock_guard<std::mutex> lock(hdf5_lock());
    std::error_code ec;
    const std::uint64_t size = file_size(m.file);
    if (size != m.size || std::filesystem::last_write_time(m.file, ec) != m.modified)
      throw std::runtime_error(m.file + ": changed since it was opened (" + std::to_string(m.size) + " bytes then, " +
                               std::to_string(size) + " now, or modified) when reading " + frames + " of trajectory " +
                               std::to_string(k));
    try {
      Handle g(H5Gopen2(m.f.get(), m.groups[k].c_str(), H5P_DEFAULT), H5Gclose);
      if (!g.ok()) throw std::runtime_error("cannot open the group");
      read_frames(g.get(), "position", hsize_t(first - before), hsize_t(before + count + after), out.position);
      if (m.has_velocity[k]) read_frames(g.get(), "velocity", hsize_t(first), hsize_t(count), out.velocity);
    } catch (const std::runtime_error& e) {
      throw std::runtime_error(where + ": " + e.what());
    }
  }
  out.frames = before + count + after;
  complete_from_metadata(out, m.md);
  const std::size_t row = std::size_t(h.particles) * std::size_t(h.dim);
  const auto trim = [&](std::vector<float>& v) {
    if (v.empty() || (before == 0 && after == 0)) return;
    v.erase(v.end() - std::ptrdiff_t(std::size_t(after) * row), v.end());
    v.erase(v.begin(), v.begin() + std::ptrdiff_t(std::size_t(before) * row));
  };
  if (forward) trim(out.velocity);
  trim(out.position);
  out.frames = count;
  try {
    check_finite(out, first);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(where + ": " + e.what());
  }
}

std::unique_ptr<TrajectoryReader> hdf5_reader(const std::string& file, const Metadata& md, ReadOptions options) {
  return std::make_unique<Hdf5Reader>(file, md, options);
}

std::unique_ptr<DataSetWriter> hdf5_writer(const std::string& dir, const Metadata& source) {
  return std::make_unique<Hdf5Writer>(dir, source);
}

int hdf5_probe_dim(const std::string& file) {
  Metadata none;
  Hdf5Reader r(file, none, ReadOptions{false});
  Trajectory t;
  return r.next(t) ? t.dim : 0;
}

}  // namespace dmcf::data
