#include "render/rollout_file.h"

#include <hdf5.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

namespace dmcf::render {

namespace {

// Owns an HDF5 id and closes it with the matching function.
class Id {
 public:
  Id() = default;
  Id(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  Id(Id&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
  Id& operator=(Id&& o) noexcept {
    std::swap(id_, o.id_);
    std::swap(close_, o.close_);
    return *this;
  }
  Id(const Id&) = delete;
  ~Id() {
    if (id_ >= 0 && close_) close_(id_);
  }
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_ = -1;
  herr_t (*close_)(hid_t) = nullptr;
};

std::vector<hsize_t> dims_of(hid_t dset) {
  Id space(H5Dget_space(dset), H5Sclose);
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

bool exists(hid_t loc, const char* name) { return H5Lexists(loc, name, H5P_DEFAULT) > 0; }

H5T_class_t class_of(hid_t dset) {
  Id type(H5Dget_type(dset), H5Tclose);
  return H5Tget_class(type.get());
}

std::string group_name(std::size_t i) {
  char s[32];
  std::snprintf(s, sizeof s, "%05zu", i);
  return s;
}

double numeric_attribute(hid_t loc, const char* name, const std::string& where) {
  Id a(H5Aopen(loc, name, H5P_DEFAULT), H5Aclose);
  Id type(H5Aget_type(a.get()), H5Tclose);
  Id space(H5Aget_space(a.get()), H5Sclose);
  const H5T_class_t c = H5Tget_class(type.get());
  if ((c != H5T_FLOAT && c != H5T_INTEGER) || H5Sget_simple_extent_npoints(space.get()) != 1)
    throw std::runtime_error(where + ": attribute '" + name + "' must be one number");
  double v = 0;
  if (H5Aread(a.get(), H5T_NATIVE_DOUBLE, &v) < 0) throw std::runtime_error(where + ": cannot read attribute '" + name + "'");
  return v;
}

std::string string_attribute(hid_t loc, const char* name, const std::string& where) {
  Id a(H5Aopen(loc, name, H5P_DEFAULT), H5Aclose);
  Id type(H5Aget_type(a.get()), H5Tclose);
  if (H5Tget_class(type.get()) != H5T_STRING) throw std::runtime_error(where + ": attribute '" + name + "' must be a string");
  if (H5Tis_variable_str(type.get()) > 0) {
    char* s = nullptr;
    Id mem(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mem.get(), H5T_VARIABLE);
    if (H5Aread(a.get(), mem.get(), &s) < 0) throw std::runtime_error(where + ": cannot read attribute '" + name + "'");
    std::string out = s ? s : "";
    H5free_memory(s);
    return out;
  }
  std::string out(H5Tget_size(type.get()), '\0');
  if (H5Aread(a.get(), type.get(), out.data()) < 0) throw std::runtime_error(where + ": cannot read attribute '" + name + "'");
  return out.substr(0, out.find('\0'));
}

}  // namespace

struct RolloutFile::Handles {
  Id file, group, position, ground_truth;
};

RolloutFile::RolloutFile(const std::string& path, std::size_t trajectory) : h_(std::make_unique<Handles>()) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // our messages say what went wrong instead of HDF5's stack
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw std::runtime_error("rollout '" + path + "': no such file");
  h_->file = Id(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!h_->file.ok()) throw std::runtime_error("rollout '" + path + "': not an HDF5 file");
  const hid_t root = h_->file.get();

  if (!H5Aexists(root, "dt")) throw std::runtime_error(path + ": root attribute 'dt' (seconds per frame) missing");
  dt_ = numeric_attribute(root, "dt", path);
  if (!(dt_ > 0) || !std::isfinite(dt_))
    throw std::runtime_error(path + ": attribute 'dt' must be a positive number, found " + std::to_string(dt_));
  if (H5Aexists(root, "model") > 0) model_ = string_attribute(root, "model", path);

  const std::string name = group_name(trajectory);
  if (!exists(root, name.c_str())) {
    std::size_t n = 0;
    while (exists(root, group_name(n).c_str())) ++n;
    throw std::runtime_error(path + ": trajectory " + std::to_string(trajectory) + " not found (no group '" + name +
                             "'); the file has " + std::to_string(n) + " trajectories" +
                             (n ? " (0.." + std::to_string(n - 1) + ")" : std::string()));
  }
  where_ = path + ": trajectory " + name;
  h_->group = Id(H5Gopen2(root, name.c_str(), H5P_DEFAULT), H5Gclose);
  if (!h_->group.ok()) throw std::runtime_error(where_ + ": '" + name + "' is not a group");
  const hid_t g = h_->group.get();

  auto open_float = [&](const char* ds, const char* expected) {
    Id d(H5Dopen2(g, ds, H5P_DEFAULT), H5Dclose);
    if (!d.ok()) throw std::runtime_error(where_ + ": cannot open dataset '" + ds + "'");
    if (class_of(d.get()) != H5T_FLOAT)
      throw std::runtime_error(where_ + ": dataset '" + ds + "' must be floating point " + expected);
    return d;
  };

  if (!exists(g, "position")) throw std::runtime_error(where_ + ": dataset 'position' (float32 [T, N, dim]) missing");
  h_->position = open_float("position", "[T, N, dim]");
  const auto pd = dims_of(h_->position.get());
  if (pd.size() != 3 || pd[0] < 1 || (pd[2] != 2 && pd[2] != 3))
    throw std::runtime_error(where_ + ": dataset 'position' must be [T >= 1, N, dim = 2 or 3], found " + shape_text(pd));
  frames_ = pd[0];
  particles_ = pd[1];
  dim_ = int(pd[2]);
  if (H5Aexists(root, "dim") > 0) {
    const double d = numeric_attribute(root, "dim", path);
    if (d != dim_)
      throw std::runtime_error(where_ + ": attribute 'dim' is " + std::to_string(int(d)) + " but 'position' is " +
                               shape_text(pd));
  }

  if (exists(g, "ground_truth")) {
    h_->ground_truth = open_float("ground_truth", "[T, N, dim]");
    const auto gd = dims_of(h_->ground_truth.get());
    if (gd != pd)
      throw std::runtime_error(where_ + ": dataset 'ground_truth' must have the shape of 'position' " + shape_text(pd) +
                               ", found " + shape_text(gd));
    has_ground_truth_ = true;
  }

  fluid_.assign(particles_, 1);
  if (exists(g, "fluid")) {
    Id d(H5Dopen2(g, "fluid", H5P_DEFAULT), H5Dclose);
    const auto fd = dims_of(d.get());
    if (class_of(d.get()) != H5T_INTEGER || fd != std::vector<hsize_t>{hsize_t(particles_)})
      throw std::runtime_error(where_ + ": dataset 'fluid' must be integer [N = " + std::to_string(particles_) +
                               "], found " + shape_text(fd));
    if (particles_ && H5Dread(d.get(), H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, fluid_.data()) < 0)
      throw std::runtime_error(where_ + ": cannot read dataset 'fluid'");
  }

  if (exists(g, "boundary")) {
    Id d = open_float("boundary", "[Nb, dim]");
    const auto bd = dims_of(d.get());
    if (bd.size() != 2 || bd[1] != hsize_t(dim_))
      throw std::runtime_error(where_ + ": dataset 'boundary' must be [Nb, " + std::to_string(dim_) + "], found " +
                               shape_text(bd));
    boundary_.resize(bd[0] * bd[1]);
    if (!boundary_.empty() && H5Dread(d.get(), H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, boundary_.data()) < 0)
      throw std::runtime_error(where_ + ": cannot read dataset 'boundary'");
  }
}

RolloutFile::~RolloutFile() = default;

void RolloutFile::read_frame(Source source, std::size_t t, std::vector<float>& out) const {
  const bool gt = source == Source::ground_truth;
  const hid_t d = gt ? h_->ground_truth.get() : h_->position.get();
  const char* name = gt ? "ground_truth" : "position";
  if (t >= frames_ || (gt && !has_ground_truth_))
    throw std::logic_error(where_ + ": frame " + std::to_string(t) + " of '" + name + "' does not exist");
  out.resize(particles_ * std::size_t(dim_));
  if (out.empty()) return;
  const hsize_t start[3] = {t, 0, 0}, count[3] = {1, particles_, hsize_t(dim_)};
  Id file_space(H5Dget_space(d), H5Sclose);
  H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start, nullptr, count, nullptr);
  Id mem_space(H5Screate_simple(3, count, nullptr), H5Sclose);
  if (H5Dread(d, H5T_NATIVE_FLOAT, mem_space.get(), file_space.get(), H5P_DEFAULT, out.data()) < 0)
    throw std::runtime_error(where_ + ": cannot read frame " + std::to_string(t) + " of '" + name + "'");
}

}  // namespace dmcf::render
