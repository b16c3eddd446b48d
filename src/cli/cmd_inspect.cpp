// `dmcf inspect PATH [--json]`: what a data set holds, per split.
#include <algorithm>
#include <cstdio>
#include <string>

#include "cli/arguments.h"
#include "cli/commands.h"
#include "data/dataset.h"
#include "output/progress.h"

namespace dmcf::cli {

namespace {

const char* const kUsage =
    "usage: dmcf inspect PATH [--json]\n"
    "  PATH: a GNS directory (metadata.json + *.tfrecord), a DMCF directory or .msgpack.zst file,\n"
    "        or an HDF5 directory or .h5 file. Prints format, splits, trajectories, frames, particles\n"
    "        per type, dim (and whether 3D DMCF data without bounds has z = 0 throughout: `dmcf convert`\n"
    "        writes it as 2D), dt and bounds; --json prints the same as one JSON object.\n";

std::string range(std::int64_t lo, std::int64_t hi) {
  return lo == hi ? std::to_string(lo) : std::to_string(lo) + ".." + std::to_string(hi);
}

std::string number_or_unknown(double v) {
  if (!(v > 0)) return "unknown";
  char s[32];
  std::snprintf(s, sizeof s, "%g", v);
  return s;
}

nlohmann::json min_max(std::int64_t lo, std::int64_t hi) { return {{"min", lo}, {"max", hi}}; }

const char* role_of(const data::Metadata& md, std::int64_t type) {
  const auto it = md.roles.find(type);
  return it == md.roles.end() ? "unknown role" : data::role_name(it->second);
}

}  // namespace

int cmd_inspect(const Args& args) {
  std::string path;
  bool json = false;
  ArgParser p("dmcf inspect", kUsage);
  p.flag("--json", &json).positional("PATH", &path);
  if (const auto code = p.parse(args)) return *code;

  const data::DataSet ds = data::open_dataset(path);
  const data::Metadata& md = ds.metadata;
  output::Progress progress(output::Progress::stderr_is_terminal());
  std::vector<data::SplitSummary> splits;
  for (const auto& s : ds.splits)
    splits.push_back(data::summarize(ds, s, [&](const std::string& n, std::uint64_t d, std::uint64_t t) {
      progress.update(n, d, t);
    }));
  progress.finish();
  // A DMCF data set stored in 3D with z = 0 throughout, which `dmcf convert` writes as 2D.
  const bool planar = data::may_be_planar(ds) &&
                      std::all_of(splits.begin(), splits.end(), [](const auto& s) { return s.planar; });

  if (json) {
    nlohmann::json j;
    j["path"] = ds.path;
    j["format"] = data::format_name(ds.format);
    j["dim"] = md.dim;
    j["planar"] = planar;
    j["dt"] = md.dt > 0 ? nlohmann::json(md.dt) : nlohmann::json();
    j["bounds"] = md.bounds.empty() ? nlohmann::json() : nlohmann::json(md.bounds);
    j["connectivity_radius"] = md.connectivity_radius > 0 ? nlohmann::json(md.connectivity_radius) : nlohmann::json();
    j["splits"] = nlohmann::json::array();
    for (const auto& s : splits) {
      nlohmann::json js{{"name", s.name}, {"trajectories", s.trajectories}};
      if (s.trajectories) {
        js["frames"] = min_max(s.frames_min, s.frames_max);
        js["particles"] = min_max(s.particles_min, s.particles_max);
        js["boundary_points"] = min_max(s.boundary_min, s.boundary_max);
      }
      js["types"] = nlohmann::json::object();
      for (const auto& [type, c] : s.types)
        js["types"][std::to_string(type)] = {
            {"role", role_of(md, type)}, {"min", c.min}, {"max", c.max}, {"total", c.total}};
      j["splits"].push_back(js);
    }
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }

  std::printf("%s: %s data set, dim %d%s\n", ds.path.c_str(), data::format_name(ds.format), md.dim,
              planar ? " with z = 0 throughout (converts as 2D)" : "");
  std::printf("  dt %s, connectivity radius %s\n", number_or_unknown(md.dt).c_str(),
              number_or_unknown(md.connectivity_radius).c_str());
  std::printf("  bounds ");
  if (md.bounds.empty()) std::printf("unknown");
  for (std::size_t d = 0; d < md.bounds.size(); ++d)
    std::printf("%s[%g, %g]", d ? " x " : "", md.bounds[d][0], md.bounds[d][1]);
  std::printf("\n");
  for (const auto& s : splits) {
    std::printf("  split %s: %lld trajectories", s.name.c_str(), static_cast<long long>(s.trajectories));
    if (s.trajectories)
      std::printf(", %s frames, %s particles", range(s.frames_min, s.frames_max).c_str(),
                  range(s.particles_min, s.particles_max).c_str());
    std::printf("\n");
    for (const auto& [type, c] : s.types)
      std::printf("    type %lld (%s): %s per trajectory, %lld in all\n", static_cast<long long>(type),
                  role_of(md, type), range(c.min, c.max).c_str(), static_cast<long long>(c.total));
    if (s.trajectories && s.boundary_max > 0)
      std::printf("    boundary samples: %s per trajectory\n", range(s.boundary_min, s.boundary_max).c_str());
  }
  return 0;
}

}  // namespace dmcf::cli
