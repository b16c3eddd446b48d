#include "data/rollout_file.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "data/hdf5_handle.h"
#include "output/output.h"

namespace dmcf::data {

namespace {

using h5::Handle;
using h5::has_link;
using h5::shape_text;

H5T_class_t class_of(hid_t dset) {
  Handle type(H5Dget_type(dset), H5Tclose);
  return H5Tget_class(type.get());
}

std::string group_name(std::size_t i) {
  char s[32];
  std::snprintf(s, sizeof s, "%05zu", i);
  return s;
}

double numeric_attribute(hid_t loc, const char* name, const std::string& where) {
  const h5::Attribute a(loc, name);
  const H5T_class_t c = a.type_class();
  if ((c != H5T_FLOAT && c != H5T_INTEGER) || a.count() != 1)
    throw std::runtime_error(where + ": attribute '" + name + "' must be one number");
  return a.numbers<double>(where)[0];
}

}  // namespace

struct RolloutFile::Handles {
  Handle file, group, position, ground_truth;
};

RolloutFile::RolloutFile(const std::string& path, std::size_t trajectory) : h_(std::make_unique<Handles>()) {
  h5::quiet_errors();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw std::runtime_error("rollout '" + path + "': no such file");
  h_->file = Handle(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!h_->file.ok()) throw std::runtime_error("rollout '" + path + "': not an HDF5 file");
  const hid_t root = h_->file.get();

  if (!H5Aexists(root, "dt")) throw std::runtime_error(path + ": root attribute 'dt' (seconds per frame) missing");
  dt_ = numeric_attribute(root, "dt", path);
  if (!(dt_ > 0) || !std::isfinite(dt_))
    throw std::runtime_error(path + ": attribute 'dt' must be a positive number, found " + std::to_string(dt_));
  if (H5Aexists(root, "model") > 0) model_ = h5::Attribute(root, "model").text(path);

  const std::string name = group_name(trajectory);
  if (!has_link(root, name.c_str())) {
    std::size_t n = 0;
    while (has_link(root, group_name(n).c_str())) ++n;
    throw std::runtime_error(path + ": trajectory " + std::to_string(trajectory) + " not found (no group '" + name +
                             "'); the file has " + std::to_string(n) + " trajectories" +
                             (n ? " (0.." + std::to_string(n - 1) + ")" : std::string()));
  }
  where_ = path + ": trajectory " + name;
  h_->group = Handle(H5Gopen2(root, name.c_str(), H5P_DEFAULT), H5Gclose);
  if (!h_->group.ok()) throw std::runtime_error(where_ + ": '" + name + "' is not a group");
  const hid_t g = h_->group.get();

  auto open_float = [&](const char* ds, const char* expected) {
    Handle d(H5Dopen2(g, ds, H5P_DEFAULT), H5Dclose);
    if (!d.ok()) throw std::runtime_error(where_ + ": cannot open dataset '" + ds + "'");
    if (class_of(d.get()) != H5T_FLOAT)
      throw std::runtime_error(where_ + ": dataset '" + ds + "' must be floating point " + expected);
    return d;
  };

  if (!has_link(g, "position")) throw std::runtime_error(where_ + ": dataset 'position' (float32 [T, N, dim]) missing");
  h_->position = open_float("position", "[T, N, dim]");
  const auto pd = h5::dims(h_->position.get());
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

  if (has_link(g, "ground_truth")) {
    h_->ground_truth = open_float("ground_truth", "[T, N, dim]");
    const auto gd = h5::dims(h_->ground_truth.get());
    if (gd != pd)
      throw std::runtime_error(where_ + ": dataset 'ground_truth' must have the shape of 'position' " + shape_text(pd) +
                               ", found " + shape_text(gd));
    has_ground_truth_ = true;
  }

  fluid_.assign(particles_, 1);
  if (has_link(g, "fluid")) {
    Handle d(H5Dopen2(g, "fluid", H5P_DEFAULT), H5Dclose);
    const auto fd = h5::dims(d.get());
    if (class_of(d.get()) != H5T_INTEGER || fd != std::vector<hsize_t>{hsize_t(particles_)})
      throw std::runtime_error(where_ + ": dataset 'fluid' must be integer [N = " + std::to_string(particles_) +
                               "], found " + shape_text(fd));
    if (particles_ && H5Dread(d.get(), H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, fluid_.data()) < 0)
      throw std::runtime_error(where_ + ": cannot read dataset 'fluid'");
  }

  if (has_link(g, "boundary")) {
    Handle d = open_float("boundary", "[Nb, dim]");
    const auto bd = h5::dims(d.get());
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
  Handle file_space(H5Dget_space(d), H5Sclose);
  H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start, nullptr, count, nullptr);
  Handle mem_space(H5Screate_simple(3, count, nullptr), H5Sclose);
  if (H5Dread(d, H5T_NATIVE_FLOAT, mem_space.get(), file_space.get(), H5P_DEFAULT, out.data()) < 0)
    throw std::runtime_error(where_ + ": cannot read frame " + std::to_string(t) + " of '" + name + "'");
}

void write_rollout_file(const std::string& path, const std::vector<RolloutRecord>& rollouts, double dt, int dim,
                        const std::string& model) {
  h5::quiet_errors();
  output::write_file(path, [&](const std::filesystem::path& tmp) {
    const Handle file(H5Fcreate(tmp.string().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose,
                      path + ": cannot create the file");
    h5::write_attribute(file.get(), "dt", H5T_NATIVE_DOUBLE, &dt, {}, path);
    h5::write_attribute(file.get(), "dim", H5T_NATIVE_INT, &dim, {}, path);
    const Handle str = h5::string_type(H5T_VARIABLE);
    const char* name = model.c_str();
    h5::write_attribute(file.get(), "model", str.get(), &name, {}, path);
    const hsize_t d = hsize_t(dim);
    for (const auto& r : rollouts) {
      const std::string where = path + ": group " + r.group;
      const Handle g(H5Gcreate2(file.get(), r.group.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
                     where + ": cannot create the group");
      const std::vector<hsize_t> frames{r.frames, r.particles, d}, particles{r.particles};
      h5::write_dataset(g.get(), "position", H5T_NATIVE_FLOAT, H5T_NATIVE_FLOAT, r.position, frames, where);
      if (r.ground_truth)
        h5::write_dataset(g.get(), "ground_truth", H5T_NATIVE_FLOAT, H5T_NATIVE_FLOAT, r.ground_truth, frames, where);
      h5::write_dataset(g.get(), "particle_type", H5T_NATIVE_INT64, H5T_NATIVE_INT64, r.particle_type, particles, where);
      h5::write_dataset(g.get(), "fluid", H5T_NATIVE_UINT8, H5T_NATIVE_UINT8, r.fluid, particles, where);
      h5::write_dataset(g.get(), "boundary", H5T_NATIVE_FLOAT, H5T_NATIVE_FLOAT, r.boundary, {r.boundary_points, d},
                        where);
    }
  });
}

}  // namespace dmcf::data
