// HDF5 data sets: {split}.h5 with one group per trajectory ("00000", ...), datasets position [T, N, dim] and
// particle_type [N] as LagrangeBench writes them, plus our extras in the same group (velocity, boundary
// samples, mass, viscosity, step_context; attributes key, dt, gravity, scene_id) and metadata.json beside.
#include <algorithm>
#include <cstdio>
#include <stdexcept>

#include "data/formats.h"
#include "data/hdf5_handle.h"

namespace dmcf::data {

namespace {

using h5::Handle;
using h5::has_link;
using h5::shape_text;

class Hdf5Reader final : public TrajectoryReader {
 public:
  Hdf5Reader(std::string file, const Metadata& md, ReadOptions options)
      : file_(std::move(file)), md_(md), options_(options) {
    h5::quiet_errors();
    f_ = Handle(H5Fopen(file_.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
    if (!f_.ok()) throw std::runtime_error(file_ + ": cannot open as HDF5");
    if (H5Literate(f_.get(), H5_INDEX_NAME, H5_ITER_INC, nullptr, &Hdf5Reader::collect, &groups_) < 0)
      throw std::runtime_error(file_ + ": cannot list the trajectories' groups (a corrupt file?)");
    std::FILE* f = std::fopen(file_.c_str(), "rb");
    if (f) {
      std::fseek(f, 0, SEEK_END);
      total_ = std::uint64_t(ftello(f));
      std::fclose(f);
    }
  }

  bool next(Trajectory& out) override {
    if (index_ >= groups_.size()) return false;
    const std::string& name = groups_[index_++];
    try {
      read_group(name, out);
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
  // Collects the names of the file's groups; an object HDF5 cannot read stops the listing with an error.
  static herr_t collect(hid_t g, const char* name, const H5L_info_t*, void* data) {
    H5O_info_t info;
    if (H5Oget_info_by_name(g, name, &info, H5P_DEFAULT) < 0) return -1;
    if (info.type == H5O_TYPE_GROUP) static_cast<std::vector<std::string>*>(data)->push_back(name);
    return 0;
  }

  // Reads dataset `name` of the expected rank into `out` as `mem_type`; returns its dims.
  template <class T>
  std::vector<hsize_t> read(hid_t g, const char* name, std::size_t rank, hid_t mem_type, std::vector<T>* out) {
    Handle d(H5Dopen2(g, name, H5P_DEFAULT), H5Dclose);
    if (!d.ok()) throw std::runtime_error(std::string("cannot open dataset '") + name + "'");
    auto dims = h5::dims(d.get());
    if (dims.size() != rank)
      throw std::runtime_error(std::string("dataset '") + name + "' has shape " + shape_text(dims) + ", expected " +
                               std::to_string(rank) + " dimensions");
    if (out) {
      std::size_t n = 1;
      for (auto x : dims) n *= std::size_t(x);
      out->resize(n);
      if (n && H5Dread(d.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out->data()) < 0)
        throw std::runtime_error(std::string("cannot read dataset '") + name + "' (unsupported type or corrupt)");
    }
    return dims;
  }

  // A numeric attribute's values, none where the group has no such attribute.
  template <class T>
  static std::vector<T> numbers(hid_t g, const char* name) {
    if (H5Aexists(g, name) <= 0) return {};
    return h5::Attribute(g, name).numbers<T>("");
  }

  void read_group(const std::string& name, Trajectory& t) {
    Handle g(H5Gopen2(f_.get(), name.c_str(), H5P_DEFAULT), H5Gclose);
    if (!g.ok()) throw std::runtime_error("cannot open the group");
    if (!has_link(g.get(), "position")) throw std::runtime_error("no dataset 'position'");
    if (!has_link(g.get(), "particle_type")) throw std::runtime_error("no dataset 'particle_type'");
    const auto pd = read(g.get(), "position", 3, H5T_NATIVE_FLOAT, options_.bulk ? &t.position : nullptr);
    if (!options_.bulk) t.position.clear();
    t.frames = std::int64_t(pd[0]);
    t.particles = std::int64_t(pd[1]);
    t.dim = int(pd[2]);
    if (md_.dim && t.dim != md_.dim)
      throw std::runtime_error("position has shape " + shape_text(pd) + " but metadata.json says dim " +
                               std::to_string(md_.dim));
    const auto td = read(g.get(), "particle_type", 1, H5T_NATIVE_INT64, &t.particle_type);
    if (std::int64_t(td[0]) != t.particles)
      throw std::runtime_error("particle counts disagree: position " + shape_text(pd) + ", particle_type " +
                               shape_text(td));
    const auto optional = [&](const char* ds, std::size_t rank, std::vector<float>& out, bool bulk) {
      out.clear();
      if (has_link(g.get(), ds)) read(g.get(), ds, rank, H5T_NATIVE_FLOAT, bulk ? &out : nullptr);
    };
    optional("velocity", 3, t.velocity, options_.bulk);
    optional("boundary_position", 2, t.boundary_position, true);
    optional("boundary_normal", 2, t.boundary_normal, true);
    optional("mass", 1, t.mass, true);
    optional("viscosity", 1, t.viscosity, true);
    optional("step_context", 2, t.step_context, true);
    const auto key = numbers<std::int64_t>(g.get(), "key");
    t.key = key.empty() ? std::int64_t(index_ - 1) : key[0];
    const auto dt = numbers<double>(g.get(), "dt");
    t.dt = dt.empty() ? md_.dt : dt[0];
    t.gravity = numbers<float>(g.get(), "gravity");
    t.scene_id = H5Aexists(g.get(), "scene_id") > 0 ? h5::Attribute(g.get(), "scene_id").text("") : std::string();
    complete_from_metadata(t, md_);
    check_shapes(t);
    check_finite(t);
  }

  std::string file_;
  Metadata md_;
  ReadOptions options_;
  Handle f_;
  std::vector<std::string> groups_;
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
  void finish() override { write_whole_file(dir_ + "/metadata.json", metadata_json(acc_.result()).dump(2) + "\n"); }

 private:
  std::string dir_, path_;
  MetadataAccumulator acc_;
  Handle f_;
  std::size_t index_ = 0;
};

}  // namespace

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
