#include "data/dataset.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include <unistd.h>

#include "data/formats.h"
#include "output/text.h"
#include "output/output.h"

namespace fs = std::filesystem;

namespace dmcf::data {

const char* format_name(Format f) {
  switch (f) {
    case Format::gns: return "gns";
    case Format::dmcf: return "dmcf";
    case Format::hdf5: return "hdf5";
  }
  return "?";
}

Format format_from_name(const std::string& name) {
  for (Format f : {Format::gns, Format::dmcf, Format::hdf5})
    if (name == format_name(f)) return f;
  throw std::invalid_argument("unknown format '" + name + "' (expected gns, dmcf or hdf5)");
}

const char* field_name(Field f) {
  switch (f) {
    case Field::velocity: return "velocity";
    case Field::gravity: return "gravity";
    case Field::boundary: return "boundary";
    case Field::mass: return "mass";
    case Field::viscosity: return "viscosity";
    case Field::scene_id: return "scene_id";
    case Field::step_context: return "step_context";
    case Field::particle_type: return "particle_type";
  }
  return "?";
}

Field field_from_name(const std::string& name) {
  const Field all[] = {Field::velocity, Field::gravity,  Field::boundary,     Field::mass,
                       Field::viscosity, Field::scene_id, Field::step_context, Field::particle_type};
  for (Field f : all)
    if (name == field_name(f)) return f;
  throw std::invalid_argument("unknown field '" + name +
                              "' (expected velocity, gravity, boundary, mass, viscosity, scene_id, step_context or "
                              "particle_type)");
}

void refuse_losses(const Trajectory& t, Format format, const std::vector<std::pair<Field, std::string>>& losses,
                   const WriteOptions& options) {
  std::vector<std::string> what;
  std::set<std::string> fields;
  for (const auto& [field, text] : losses)
    if (!options.allow_loss.count(field)) what.push_back(text), fields.insert(field_name(field));
  if (what.empty()) return;
  std::string list, names;
  for (std::size_t i = 0; i < what.size(); ++i)
    list += (i == 0 ? "" : i + 1 == what.size() ? " and " : ", ") + what[i];
  for (const auto& f : fields) names += (names.empty() ? "" : ",") + f;
  std::string name = format_name(format);
  for (auto& c : name) c = char(std::toupper(static_cast<unsigned char>(c)));
  throw std::runtime_error("trajectory " + std::to_string(t.key) + ": " + name + " cannot hold " + list +
                           " (--allow-loss " + names + " leaves them out)");
}

nlohmann::json read_json_file(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file + ": cannot open");
  std::stringstream ss;
  ss << in.rdbuf();
  nlohmann::json j = nlohmann::json::parse(ss.str(), nullptr, false);
  if (j.is_discarded()) throw std::runtime_error(file + ": not valid JSON");
  if (!j.is_object()) throw std::runtime_error(file + ": expected a JSON object, found " + j.type_name());
  return j;
}

const char* const kSharedKeys[] = {"gravity", "sampled_walls", "velocity_from_positions"};

bool is_shared_key(const std::string& key) {
  return std::find(std::begin(kSharedKeys), std::end(kSharedKeys), key) != std::end(kSharedKeys);
}

void read_shared_keys(const nlohmann::json& j, Metadata& md, const std::string& file) {
  const auto has = [&](const char* k) { return json_field::has(j, k); };
  if (has("gravity")) {
    if (!md.dim) throw std::runtime_error(file + ": key 'gravity' needs key 'dim' beside it");
    md.gravity = json_field::numbers(j, "gravity", std::size_t(md.dim), file);
  }
  if (has("sampled_walls")) {
    const nlohmann::json& w = j["sampled_walls"];
    const std::string where = file + ": key 'sampled_walls'";
    WallSampling s;
    s.layers = int(json_field::integer(w, "layers", where));
    s.spacing = json_field::number(w, "spacing", where);
    if (s.layers < 1 || !(s.spacing > 0))
      throw std::runtime_error(file + ": key 'sampled_walls': expected layers >= 1 and spacing > 0, found " + w.dump());
    md.sampled_walls = s;
  }
  if (has("velocity_from_positions")) {
    const nlohmann::json& v = j["velocity_from_positions"];
    if (v != "forward_difference")
      throw std::runtime_error(file + ": key 'velocity_from_positions': expected \"forward_difference\", found " +
                               v.dump());
    md.forward_difference_velocity = true;
  }
}

void write_shared_keys(const Metadata& md, nlohmann::json& j) {
  if (!md.gravity.empty()) j["gravity"] = md.gravity;
  if (md.sampled_walls)
    j["sampled_walls"] = {{"layers", md.sampled_walls->layers}, {"spacing", md.sampled_walls->spacing}};
  if (md.forward_difference_velocity) j["velocity_from_positions"] = "forward_difference";
}

namespace {

const char* const kNativeKeys[] = {"dim", "dt", "bounds", "default_connectivity_radius", "sequence_length",
                                   "vel_mean", "vel_std", "acc_mean", "acc_std", "context_mean", "context_std",
                                   "particle_roles"};

}  // namespace

Metadata read_metadata_json(const std::string& file) {
  const nlohmann::json j = read_json_file(file);
  Metadata md;
  const auto has = [&](const char* k) { return json_field::has(j, k); };
  if (has("dim")) md.dim = int(json_field::integer(j, "dim", file));
  if (md.dim < 0 || md.dim > 3)
    throw std::runtime_error(file + ": key 'dim': expected 1, 2 or 3, found " + std::to_string(md.dim));
  if (has("dt")) md.dt = json_field::number(j, "dt", file);
  if (has("default_connectivity_radius"))
    md.connectivity_radius = json_field::number(j, "default_connectivity_radius", file);
  if (has("sequence_length")) md.frames = json_field::integer(j, "sequence_length", file);
  const auto need_dim = [&](const char* k) {
    if (!md.dim) throw std::runtime_error(file + ": key '" + k + "' needs key 'dim' beside it");
    return std::size_t(md.dim);
  };
  if (has("bounds")) md.bounds = json_field::bounds(j, "bounds", need_dim("bounds"), file);
  const char* stats[] = {"vel_mean", "vel_std", "acc_mean", "acc_std"};
  std::vector<double>* fields[] = {&md.vel_mean, &md.vel_std, &md.acc_mean, &md.acc_std};
  for (int i = 0; i < 4; ++i)
    if (has(stats[i])) *fields[i] = json_field::numbers(j, stats[i], need_dim(stats[i]), file);
  if (has("context_mean")) {
    const std::size_t n = j["context_mean"].is_array() ? j["context_mean"].size() : 0;
    md.context_mean = json_field::numbers(j, "context_mean", n, file);
    md.context_std = json_field::numbers(j, "context_std", n, file);
  }
  md.roles = has("particle_roles") ? roles_from_json(j["particle_roles"], file) : lagrangebench_roles();
  read_shared_keys(j, md, file);
  for (const auto& [k, v] : j.items())
    if (std::find(std::begin(kNativeKeys), std::end(kNativeKeys), k) == std::end(kNativeKeys) && !is_shared_key(k))
      md.extra[k] = v;
  return md;
}

nlohmann::json metadata_json(const Metadata& md) {
  nlohmann::json j = md.extra;
  j["dim"] = md.dim;
  if (md.dt > 0) j["dt"] = md.dt;
  if (!md.bounds.empty()) j["bounds"] = md.bounds;
  if (md.connectivity_radius > 0) j["default_connectivity_radius"] = md.connectivity_radius;
  if (md.frames > 0) j["sequence_length"] = md.frames;
  const char* stats[] = {"vel_mean", "vel_std", "acc_mean", "acc_std", "context_mean", "context_std"};
  const std::vector<double>* fields[] = {&md.vel_mean, &md.vel_std,      &md.acc_mean,
                                         &md.acc_std,  &md.context_mean, &md.context_std};
  for (int i = 0; i < 6; ++i)
    if (!fields[i]->empty()) j[stats[i]] = *fields[i];
  j["particle_roles"] = roles_to_json(md.roles);
  write_shared_keys(md, j);
  return j;
}

void MetadataAccumulator::observe(const Trajectory& t) {
  frames_ = frames_ == -1 || frames_ == t.frames ? t.frames : 0;
  if (!md_.dim) md_.dim = t.dim;
  if (!(dt_ > 0)) dt_ = t.dt;
  const std::size_t d = std::size_t(t.dim), n = std::size_t(t.particles), T = std::size_t(t.frames);
  const float* x = t.position.data();
  if (t.position.empty()) return;
  if (md_.bounds.empty() && derive_bounds_) {
    if (lo_.empty()) lo_.assign(d, INFINITY), hi_.assign(d, -INFINITY);
    for (std::size_t i = 0; i < t.position.size(); ++i) {
      lo_[i % d] = std::min(lo_[i % d], double(x[i]));
      hi_[i % d] = std::max(hi_[i % d], double(x[i]));
    }
  }
  if (md_.vel_mean.empty() || md_.acc_mean.empty()) {
    if (vs_.empty()) vs_.assign(d, 0), vss_.assign(d, 0), as_.assign(d, 0), ass_.assign(d, 0);
    const std::size_t fr = n * d;
    for (std::size_t f = 1; f < T; ++f)
      for (std::size_t i = 0; i < fr; ++i) {
        const double v = double(x[f * fr + i]) - x[(f - 1) * fr + i];
        vs_[i % d] += v;
        vss_[i % d] += v * v;
        if (f >= 2) {
          const double a = v - (double(x[(f - 1) * fr + i]) - x[(f - 2) * fr + i]);
          as_[i % d] += a;
          ass_[i % d] += a * a;
        }
      }
    vn_ += double(T > 1 ? (T - 1) * n : 0);
    an_ += double(T > 2 ? (T - 2) * n : 0);
  }
}

Metadata MetadataAccumulator::result() const {
  Metadata md = md_;
  if (frames_ > 0) md.frames = frames_;
  if (frames_ == 0) md.frames = 0;
  if (!(md.dt > 0)) md.dt = dt_;
  if (md.bounds.empty() && !lo_.empty())
    for (std::size_t i = 0; i < lo_.size(); ++i) md.bounds.push_back({lo_[i], hi_[i]});
  const auto moments = [](const std::vector<double>& s, const std::vector<double>& ss, double count,
                          std::vector<double>& mean, std::vector<double>& stdev) {
    if (!mean.empty() || count <= 0) return;
    for (std::size_t i = 0; i < s.size(); ++i) {
      const double m = s[i] / count;
      mean.push_back(m);
      stdev.push_back(std::sqrt(std::max(0.0, ss[i] / count - m * m)));
    }
  };
  moments(vs_, vss_, vn_, md.vel_mean, md.vel_std);
  moments(as_, ass_, an_, md.acc_mean, md.acc_std);
  return md;
}

namespace {

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::vector<std::string> files_with_suffix(const fs::path& dir, const std::string& suffix) {
  std::vector<std::string> out;
  if (!fs::is_directory(dir)) return out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && ends_with(e.path().filename().string(), suffix)) out.push_back(e.path().string());
  std::sort(out.begin(), out.end());
  return out;
}

// train, valid, test first (in that order), then any other split by name.
void order_splits(std::vector<Split>& splits) {
  const auto rank = [](const std::string& n) {
    return n == "train" ? 0 : n == "valid" ? 1 : n == "test" ? 2 : 3;
  };
  std::sort(splits.begin(), splits.end(), [&](const Split& a, const Split& b) {
    return rank(a.name) != rank(b.name) ? rank(a.name) < rank(b.name) : a.name < b.name;
  });
}

std::string strip(const std::string& name, const std::string& suffix) {
  return name.substr(0, name.size() - suffix.size());
}

DataSet open_gns(const fs::path& dir, const std::vector<std::string>& records) {
  DataSet ds;
  ds.format = Format::gns;
  ds.path = dir.string();
  const fs::path meta = dir / "metadata.json";
  if (!fs::exists(meta))
    throw std::runtime_error(ds.path + ": GNS data needs metadata.json beside the .tfrecord files");
  ds.metadata = read_gns_metadata(meta.string());
  for (const auto& r : records) {
    const std::string name = fs::path(r).filename().string();
    ds.splits.push_back({strip(name, ends_with(name, ".tfrecords") ? ".tfrecords" : ".tfrecord"), {r}});
  }
  order_splits(ds.splits);
  return ds;
}

DataSet open_hdf5(const fs::path& dir, const std::vector<std::string>& files) {
  DataSet ds;
  ds.format = Format::hdf5;
  ds.path = dir.string();
  const fs::path meta = dir / "metadata.json";
  if (fs::exists(meta)) {
    ds.metadata = read_metadata_json(meta.string());
  } else {
    ds.metadata.roles = lagrangebench_roles();
  }
  for (const auto& f : files) {
    const std::string name = fs::path(f).filename().string();
    ds.splits.push_back({strip(name, ends_with(name, ".hdf5") ? ".hdf5" : ".h5"), {f}});
  }
  order_splits(ds.splits);
  if (!ds.metadata.dim && !files.empty()) ds.metadata.dim = hdf5_probe_dim(files.front());
  return ds;
}

DataSet open_dmcf(const fs::path& root, std::vector<Split> splits) {
  DataSet ds;
  ds.format = Format::dmcf;
  ds.path = root.string();
  const fs::path dir = fs::is_directory(root) ? root : root.parent_path();
  const fs::path meta = dir / "metadata.json";
  if (fs::is_directory(root) && fs::exists(meta)) {
    ds.metadata = read_metadata_json(meta.string());
    try {
      dmcf_fluid_type(ds.metadata);
    } catch (const std::runtime_error& e) {
      throw std::runtime_error(meta.string() + ": " + e.what());
    }
  } else {
    ds.metadata.roles = {{0, Role::fluid}};  // DMCF frames hold fluid particles; the walls are "box" samples
  }
  if (!ds.metadata.dim) ds.metadata.dim = 3;
  if (ds.metadata.dim == 1)
    throw std::runtime_error(meta.string() + ": key 'dim': expected 2 (stored with z = 0) or 3 for DMCF data, found 1");
  ds.splits = std::move(splits);
  order_splits(ds.splits);
  return ds;
}

bool periodic(const Metadata& md) {
  const auto it = md.extra.find("periodic_boundary_conditions");
  if (it == md.extra.end() || !it->is_array()) return false;
  return std::any_of(it->begin(), it->end(), [](const nlohmann::json& v) { return v.is_boolean() && v.get<bool>(); });
}

}  // namespace

DataSet open_dataset(const std::string& path) {
  const fs::path p(path);
  if (!fs::exists(p)) throw std::runtime_error(path + ": no such file or directory");
  const std::string name = p.filename().string();
  if (fs::is_regular_file(p)) {
    if (ends_with(name, ".msgpack.zst")) return open_dmcf(p, {{strip(name, ".msgpack.zst"), {path}}});
    if (ends_with(name, ".h5") || ends_with(name, ".hdf5")) {
      DataSet ds = open_hdf5(p.parent_path().empty() ? "." : p.parent_path(), {path});
      ds.path = path;
      return ds;
    }
    if (ends_with(name, ".tfrecord") || ends_with(name, ".tfrecords")) {
      DataSet ds = open_gns(p.parent_path().empty() ? "." : p.parent_path(), {path});
      ds.path = path;
      return ds;
    }
    throw std::runtime_error(path + ": not a data set file: expected a name ending in .msgpack.zst, .h5, .hdf5, "
                             ".tfrecord or .tfrecords");
  }
  auto records = files_with_suffix(p, ".tfrecord");
  for (auto& r : files_with_suffix(p, ".tfrecords")) records.push_back(r);
  if (!records.empty()) return open_gns(p, records);
  auto h5 = files_with_suffix(p, ".h5");
  for (auto& r : files_with_suffix(p, ".hdf5")) h5.push_back(r);
  if (!h5.empty()) return open_hdf5(p, h5);
  std::vector<Split> splits;
  for (const auto& e : fs::directory_iterator(p)) {
    if (!e.is_directory()) continue;
    auto files = files_with_suffix(e.path(), ".msgpack.zst");
    if (!files.empty()) splits.push_back({e.path().filename().string(), files});
  }
  auto direct = files_with_suffix(p, ".msgpack.zst");
  if (!direct.empty()) splits.push_back({name.empty() ? "data" : name, direct});
  if (!splits.empty()) return open_dmcf(p, std::move(splits));
  throw std::runtime_error(path +
                           ": no data set found: expected metadata.json with *.tfrecord (GNS), *.h5 (HDF5), or "
                           "{train,valid,test}/*.msgpack.zst (DMCF)");
}

std::unique_ptr<TrajectoryReader> DataSet::open(const Split& split, ReadOptions options) const {
  switch (format) {
    case Format::gns: return gns_reader(split.files.at(0), metadata);
    case Format::hdf5: return hdf5_reader(split.files.at(0), metadata, options);
    case Format::dmcf: return dmcf_reader(split.files, metadata);
  }
  throw std::logic_error("DataSet::open: bad format");
}

const Split& DataSet::split(const std::string& name) const {
  std::string names;
  for (const auto& sp : splits) {
    if (sp.name == name) return sp;
    names += (names.empty() ? "" : ", ") + sp.name;
  }
  throw std::runtime_error(path + ": no split '" + name + "' (it has: " + names + ")");
}

std::unique_ptr<DataSetWriter> make_writer(Format format, const std::string& dir, const Metadata& source,
                                           const WriteOptions& options) {
  fs::create_directories(dir);
  switch (format) {
    case Format::gns: return gns_writer(dir, source, options);
    case Format::hdf5: return hdf5_writer(dir, source);
    case Format::dmcf: return dmcf_writer(dir, source, options);
  }
  throw std::logic_error("make_writer: bad format");
}

bool may_be_planar(const DataSet& ds) {
  return ds.format == Format::dmcf && ds.metadata.dim == 3 && ds.metadata.bounds.empty();
}

bool is_planar(const DataSet& ds) {
  if (!may_be_planar(ds)) return false;
  for (const auto& split : ds.splits) {
    auto reader = ds.open(split);
    Trajectory t;
    while (reader->next(t))
      if (!first_nonzero_z(t).empty()) return false;
  }
  return true;
}

namespace {

// A planar DMCF data set's metadata as 2D: its reader then drops z, and the per-axis values lose theirs.
Metadata planar_metadata(Metadata md) {
  md.dim = 2;
  for (auto* v : {&md.vel_mean, &md.vel_std, &md.acc_mean, &md.acc_std, &md.gravity})
    if (v->size() == 3) v->pop_back();
  return md;
}

// Writes `src` converted to `to` into the new directory `dir`; what the writer refuses names the source.
void write_converted(const DataSet& src, const fs::path& dir, Format to, const ProgressFn& progress,
                     const WriteOptions& options) {
  DataSet source = src;
  if (is_planar(src)) source.metadata = planar_metadata(src.metadata);
  const auto refused = [&](const std::string& where, const std::runtime_error& e) {
    return std::runtime_error(source.path + where + ": " + e.what());
  };
  WriteOptions resolved = options;
  if (!resolved.walls && source.format == Format::gns && !periodic(source.metadata)) resolved.walls = WallSampling{};
  std::unique_ptr<DataSetWriter> writer;
  try {
    writer = make_writer(to, dir.string(), source.metadata, resolved);
  } catch (const std::runtime_error& e) {
    throw refused("", e);
  }
  for (const auto& split : source.splits) {
    auto reader = source.open(split);
    writer->begin_split(split.name);
    Trajectory t;
    while (reader->next(t)) {
      try {
        writer->write(t);
      } catch (const std::runtime_error& e) {
        throw refused(": split " + split.name, e);
      }
      if (progress) progress(split.name, reader->bytes_done(), reader->bytes_total());
    }
    writer->end_split();
  }
  try {
    writer->finish();
  } catch (const std::runtime_error& e) {
    throw refused("", e);
  }
}

}  // namespace

void convert_dataset(const DataSet& src, const std::string& dst, Format to, const ProgressFn& progress,
                     const WriteOptions& options, bool overwrite) {
  if (dst.empty()) throw std::runtime_error("convert: the destination path is empty");
  const fs::path out = fs::weakly_canonical(fs::absolute(dst)), from = fs::weakly_canonical(fs::absolute(src.path));
  if (out == from || std::mismatch(out.begin(), out.end(), from.begin(), from.end()).first == out.end())
    throw std::runtime_error(dst + ": is or holds the source itself");
  output::check_target(dst, overwrite);
  output::write_directory(dst, [&](const fs::path& tmp) { write_converted(src, tmp, to, progress, options); });
}

namespace {

// What hdf5_copy's stamp records of the source: every file's path, size and modification time.
nlohmann::json source_stamp(const DataSet& ds) {
  std::vector<std::string> files;
  for (const auto& split : ds.splits) files.insert(files.end(), split.files.begin(), split.files.end());
  const fs::path root = fs::is_directory(ds.path) ? fs::path(ds.path) : fs::path(ds.path).parent_path();
  if (fs::exists(root / "metadata.json")) files.push_back((root / "metadata.json").string());
  nlohmann::json list = nlohmann::json::array();
  for (const auto& f : files)
    list.push_back({{"path", fs::weakly_canonical(fs::absolute(f)).string()},
                    {"size", fs::file_size(f)},
                    {"modified", fs::last_write_time(f).time_since_epoch().count()}});
  return {{"source", fs::weakly_canonical(fs::absolute(ds.path)).string()}, {"files", list}};
}

bool stamp_matches(const fs::path& dir, const nlohmann::json& stamp) {
  if (!fs::exists(dir / "source.json")) return false;
  try {
    return read_json_file((dir / "source.json").string()) == stamp;
  } catch (const std::runtime_error&) {
    return false;
  }
}

}  // namespace

DataSet hdf5_copy(const DataSet& ds, const std::string& cache_root, const ProgressFn& progress) {
  if (ds.format == Format::hdf5) return ds;
  const nlohmann::json stamp = source_stamp(ds);
  const std::string source = stamp["source"];
  std::uint64_t hash = 1469598103934665603ull;  // FNV-1a of the absolute path
  for (unsigned char c : source) hash = (hash ^ c) * 1099511628211ull;
  char tag[20];
  std::snprintf(tag, sizeof tag, "%016llx", static_cast<unsigned long long>(hash));
  const fs::path dir = fs::path(cache_root) / (fs::path(source).filename().string() + "-" + tag);
  if (!stamp_matches(dir, stamp)) {
    // A process converting the same source at once may finish first: its copy is then kept.
    output::write_directory(
        dir,
        [&](const fs::path& tmp) {
          write_converted(ds, tmp, Format::hdf5, progress, {});
          output::write_text(tmp / "source.json", stamp.dump(2) + "\n");
        },
        [&](const fs::path& existing) { return stamp_matches(existing, stamp); });
  }
  return open_dataset(dir.string());
}

SplitSummary summarize(const DataSet& ds, const Split& split, const ProgressFn& progress) {
  SplitSummary s;
  s.name = split.name;
  auto reader = ds.open(split, ReadOptions{false});
  s.planar = may_be_planar(ds);
  Trajectory t;
  while (reader->next(t)) {
    ++s.trajectories;
    s.planar = s.planar && first_nonzero_z(t).empty();
    s.frames_min = std::min(s.frames_min, t.frames);
    s.frames_max = std::max(s.frames_max, t.frames);
    s.particles_min = std::min(s.particles_min, t.particles);
    s.particles_max = std::max(s.particles_max, t.particles);
    s.boundary_min = std::min(s.boundary_min, t.boundary_points());
    s.boundary_max = std::max(s.boundary_max, t.boundary_points());
    std::map<std::int64_t, std::int64_t> counts;
    for (auto type : t.particle_type) ++counts[type];
    for (const auto& [type, c] : counts) {
      auto& tc = s.types[type];
      tc.min = std::min(tc.min, c);
      tc.max = std::max(tc.max, c);
      tc.total += c;
      ++tc.trajectories;
    }
    if (progress) progress(split.name, reader->bytes_done(), reader->bytes_total());
  }
  // A type absent from some trajectory has a minimum of 0 there.
  for (auto& entry : s.types)
    if (entry.second.trajectories < s.trajectories) entry.second.min = 0;
  return s;
}

}  // namespace dmcf::data
