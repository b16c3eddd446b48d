// HDF5 data sets: {split}.h5 with one group per trajectory ("00000", ...), datasets position [T, N, dim] and
// particle_type [N] as LagrangeBench writes them, plus our extras in the same group (velocity, boundary
// samples, mass, viscosity, step_context; attributes key, dt, gravity, scene_id) and metadata.json beside.
#include <hdf5.h>

#include <algorithm>
#include <cstdio>
#include <stdexcept>

#include "data/formats.h"

namespace dmcf::data {

namespace {

// Owns an HDF5 id and closes it with the matching function.
class H5 {
 public:
  H5() = default;
  H5(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  H5(H5&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
  H5& operator=(H5&& o) noexcept {
    std::swap(id_, o.id_);
    std::swap(close_, o.close_);
    return *this;
  }
  H5(const H5&) = delete;
  ~H5() {
    if (id_ >= 0 && close_) close_(id_);
  }
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_ = -1;
  herr_t (*close_)(hid_t) = nullptr;
};

// HDF5 prints its own error stack by default; our messages say what went wrong instead.
void quiet_hdf5() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

std::vector<hsize_t> dims_of(hid_t dset) {
  H5 space(H5Dget_space(dset), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  std::vector<hsize_t> d(std::size_t(std::max(rank, 0)));
  if (rank > 0) H5Sget_simple_extent_dims(space.get(), d.data(), nullptr);
  return d;
}

std::string shape_text(const std::vector<hsize_t>& d) {
  std::string s = "[";
  for (std::size_t i = 0; i < d.size(); ++i) s += (i ? ", " : "") + std::to_string(d[i]);
  return s + "]";
}

bool has_link(hid_t group, const char* name) { return H5Lexists(group, name, H5P_DEFAULT) > 0; }

class Hdf5Reader final : public TrajectoryReader {
 public:
  Hdf5Reader(std::string file, const Metadata& md, ReadOptions options)
      : file_(std::move(file)), md_(md), options_(options) {
    quiet_hdf5();
    f_ = H5(H5Fopen(file_.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
    if (!f_.ok()) throw std::runtime_error(file_ + ": cannot open as HDF5");
    H5Literate(f_.get(), H5_INDEX_NAME, H5_ITER_INC, nullptr, &Hdf5Reader::collect, &groups_);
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
  static herr_t collect(hid_t g, const char* name, const H5L_info_t*, void* data) {
    H5O_info_t info;
    if (H5Oget_info_by_name(g, name, &info, H5P_DEFAULT) >= 0 && info.type == H5O_TYPE_GROUP)
      static_cast<std::vector<std::string>*>(data)->push_back(name);
    return 0;
  }

  // Reads dataset `name` of the expected rank into `out` as `mem_type`; returns its dims.
  template <class T>
  std::vector<hsize_t> read(hid_t g, const char* name, std::size_t rank, hid_t mem_type, std::vector<T>* out) {
    H5 d(H5Dopen2(g, name, H5P_DEFAULT), H5Dclose);
    if (!d.ok()) throw std::runtime_error(std::string("cannot open dataset '") + name + "'");
    auto dims = dims_of(d.get());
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

  template <class T>
  void read_attr(hid_t g, const char* name, hid_t mem_type, std::vector<T>& out) {
    out.clear();
    if (H5Aexists(g, name) <= 0) return;
    H5 a(H5Aopen(g, name, H5P_DEFAULT), H5Aclose);
    H5 space(H5Aget_space(a.get()), H5Sclose);
    const hssize_t n = H5Sget_simple_extent_npoints(space.get());
    out.resize(std::size_t(std::max<hssize_t>(n, 0)));
    if (n > 0 && H5Aread(a.get(), mem_type, out.data()) < 0)
      throw std::runtime_error(std::string("cannot read attribute '") + name + "'");
  }

  void read_group(const std::string& name, Trajectory& t) {
    H5 g(H5Gopen2(f_.get(), name.c_str(), H5P_DEFAULT), H5Gclose);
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
    std::vector<std::int64_t> key;
    read_attr(g.get(), "key", H5T_NATIVE_INT64, key);
    t.key = key.empty() ? std::int64_t(index_ - 1) : key[0];
    std::vector<double> dt;
    read_attr(g.get(), "dt", H5T_NATIVE_DOUBLE, dt);
    t.dt = dt.empty() ? md_.dt : dt[0];
    read_attr(g.get(), "gravity", H5T_NATIVE_FLOAT, t.gravity);
    t.scene_id.clear();
    if (H5Aexists(g.get(), "scene_id") > 0) {
      H5 a(H5Aopen(g.get(), "scene_id", H5P_DEFAULT), H5Aclose);
      H5 type(H5Aget_type(a.get()), H5Tclose);
      const std::size_t n = H5Tget_size(type.get());
      std::string s(n, '\0');
      H5 mem(H5Tcopy(H5T_C_S1), H5Tclose);
      H5Tset_size(mem.get(), n);
      if (H5Aread(a.get(), mem.get(), s.data()) >= 0) t.scene_id = s.substr(0, s.find('\0'));
    }
    check_shapes(t);
    if (options_.bulk) check_finite_positions(t);
  }

  std::string file_;
  Metadata md_;
  ReadOptions options_;
  H5 f_;
  std::vector<std::string> groups_;
  std::size_t index_ = 0;
  std::uint64_t total_ = 0;
};

void write_dataset(hid_t g, const char* name, hid_t file_type, hid_t mem_type, const void* data,
                   std::vector<hsize_t> dims) {
  H5 space(H5Screate_simple(int(dims.size()), dims.data(), nullptr), H5Sclose);
  H5 plist(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  hsize_t elems = 1;
  for (auto d : dims) elems *= d;
  if (elems > 0 && dims.size() >= 2) {
    // Chunks of whole frames, about 1 MiB each, shuffled and deflated: compact and cheap to read frame-wise.
    std::vector<hsize_t> chunk = dims;
    hsize_t per = 4;
    for (std::size_t i = 1; i < dims.size(); ++i) per *= dims[i];
    chunk[0] = std::max<hsize_t>(1, std::min<hsize_t>(dims[0], (hsize_t(1) << 20) / std::max<hsize_t>(per, 1)));
    H5Pset_chunk(plist.get(), int(chunk.size()), chunk.data());
    H5Pset_shuffle(plist.get());
    H5Pset_deflate(plist.get(), 4);
  }
  H5 d(H5Dcreate2(g, name, file_type, space.get(), H5P_DEFAULT, plist.get(), H5P_DEFAULT), H5Dclose);
  if (!d.ok() || (elems > 0 && H5Dwrite(d.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0))
    throw std::runtime_error(std::string("cannot write dataset '") + name + "'");
}

void write_attr(hid_t g, const char* name, hid_t type, const void* data, hsize_t n) {
  H5 space(H5Screate_simple(1, &n, nullptr), H5Sclose);
  H5 a(H5Acreate2(g, name, type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!a.ok() || H5Awrite(a.get(), type, data) < 0)
    throw std::runtime_error(std::string("cannot write attribute '") + name + "'");
}

class Hdf5Writer final : public DataSetWriter {
 public:
  Hdf5Writer(std::string dir, const Metadata& source) : dir_(std::move(dir)), acc_(source, false) { quiet_hdf5(); }
  void begin_split(const std::string& name) override {
    path_ = dir_ + "/" + name + ".h5";
    f_ = H5(H5Fcreate(path_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
    if (!f_.ok()) throw std::runtime_error(path_ + ": cannot create");
    index_ = 0;
  }
  void write(const Trajectory& t) override {
    if (t.position.empty() && t.frames * t.particles > 0)
      throw std::logic_error("HDF5 writer: trajectory without positions (read with bulk = false?)");
    acc_.observe(t);
    char name[32];
    std::snprintf(name, sizeof name, "%05zu", index_++);
    try {
      H5 g(H5Gcreate2(f_.get(), name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
      if (!g.ok()) throw std::runtime_error("cannot create the group");
      const hsize_t T = hsize_t(t.frames), N = hsize_t(t.particles), D = hsize_t(t.dim);
      write_dataset(g.get(), "position", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, t.position.data(), {T, N, D});
      write_dataset(g.get(), "particle_type", H5T_STD_I64LE, H5T_NATIVE_INT64, t.particle_type.data(), {N});
      if (!t.velocity.empty())
        write_dataset(g.get(), "velocity", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, t.velocity.data(), {T, N, D});
      if (!t.boundary_position.empty()) {
        const hsize_t nb = hsize_t(t.boundary_points());
        write_dataset(g.get(), "boundary_position", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, t.boundary_position.data(),
                      {nb, D});
        write_dataset(g.get(), "boundary_normal", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, t.boundary_normal.data(),
                      {nb, D});
      }
      if (!t.mass.empty()) write_dataset(g.get(), "mass", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, t.mass.data(), {N});
      if (!t.viscosity.empty())
        write_dataset(g.get(), "viscosity", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, t.viscosity.data(), {N});
      if (!t.step_context.empty())
        write_dataset(g.get(), "step_context", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, t.step_context.data(),
                      {T, hsize_t(t.step_context.size()) / T});
      write_attr(g.get(), "key", H5T_NATIVE_INT64, &t.key, 1);
      if (t.dt > 0) write_attr(g.get(), "dt", H5T_NATIVE_DOUBLE, &t.dt, 1);
      if (!t.gravity.empty()) write_attr(g.get(), "gravity", H5T_NATIVE_FLOAT, t.gravity.data(), t.gravity.size());
      if (!t.scene_id.empty()) {
        H5 type(H5Tcopy(H5T_C_S1), H5Tclose);
        H5Tset_size(type.get(), t.scene_id.size());
        H5 space(H5Screate(H5S_SCALAR), H5Sclose);
        H5 a(H5Acreate2(g.get(), "scene_id", type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
        if (!a.ok() || H5Awrite(a.get(), type.get(), t.scene_id.data()) < 0)
          throw std::runtime_error("cannot write attribute 'scene_id'");
      }
    } catch (const std::exception& e) {
      throw std::runtime_error(path_ + ": group '" + name + "': " + e.what());
    }
  }
  void end_split() override {
    if (H5Fflush(f_.get(), H5F_SCOPE_GLOBAL) < 0) throw std::runtime_error(path_ + ": write failed");
    f_ = H5();
  }
  void finish() override { write_whole_file(dir_ + "/metadata.json", metadata_json(acc_.result()).dump(2) + "\n"); }

 private:
  std::string dir_, path_;
  MetadataAccumulator acc_;
  H5 f_;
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
