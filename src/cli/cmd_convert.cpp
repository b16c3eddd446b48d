// `dmcf convert SRC DST [--to gns|dmcf|hdf5]`: a whole data set into another format.
#include <string>

#include "cli/arguments.h"
#include "cli/commands.h"
#include "data/dataset.h"
#include "output/progress.h"

namespace dmcf::cli {

namespace {

const char* const kUsage =
    "usage: dmcf convert SRC DST [--to gns|dmcf|hdf5] [--allow-loss FIELD,...] [--wall-layers N]\n"
    "                    [--wall-spacing S] [--normal-sigma S] [--overwrite]\n"
    "  SRC: any data set `dmcf inspect` reads. DST: a directory that does not exist yet or is empty (or any\n"
    "  existing one with --overwrite, which replaces it whole); it appears only once the whole conversion\n"
    "  succeeded. --to defaults to hdf5.\n"
    "  What the target format cannot hold is refused unless --allow-loss names it (velocity, gravity,\n"
    "  boundary, mass, viscosity, scene_id, step_context, particle_type). GNS holds velocities only as\n"
    "  forward differences, one gravity for the data set and boundary samples only as walls sampled from\n"
    "  the bounds; DMCF holds no step_context and one fluid particle type; HDF5 holds everything.\n"
    "  A DMCF source without bounds whose z is 0 throughout converts as 2D.\n"
    "  For --to dmcf: static non-fluid particles become boundary samples with normals estimated with a\n"
    "  Gaussian of width --normal-sigma (default: half a cell of a 65-cell grid over the domain), and\n"
    "  trajectories without boundary samples get --wall-layers lattice layers at --wall-spacing outside\n"
    "  the bounds: by default 13 at 1/130 (the reference WaterRamps conversion) for GNS sources that are\n"
    "  not periodic, none for other sources; --wall-layers 0 adds none.\n";

}  // namespace

int cmd_convert(const Args& args) {
  std::string src_path, dst_path, to = "hdf5";
  data::WriteOptions options;
  const auto walls = [&]() -> data::WallSampling& {
    if (!options.walls) options.walls = data::WallSampling{};
    return *options.walls;
  };
  ArgParser p("dmcf convert", kUsage);
  p.positional("SRC", &src_path).positional("DST", &dst_path).choice("--to", &to, {"gns", "dmcf", "hdf5"});
  p.custom("--wall-layers", [&](const std::string& v) { walls().layers = to_integer<int>(v, 0); });
  p.custom("--wall-spacing", [&](const std::string& v) { walls().spacing = to_real(v, 0, true); });
  p.real("--normal-sigma", &options.normal_sigma, 0);
  p.custom("--allow-loss", [&](const std::string& v) {
    for (const auto& name : split_list(v)) {
      try {
        options.allow_loss.insert(data::field_from_name(name));
      } catch (const std::invalid_argument&) {
        throw BadValue("a comma-separated list of velocity, gravity, boundary, mass, viscosity, scene_id, "
                       "step_context and particle_type");
      }
    }
  });
  bool overwrite = false;
  add_overwrite_flag(p, overwrite);
  if (const auto code = p.parse(args)) return *code;
  const data::Format format = data::format_from_name(to);
  const data::DataSet src = data::open_dataset(src_path);
  output::Progress progress(output::Progress::stderr_is_terminal());
  data::convert_dataset(src, dst_path, format, [&](const std::string& split, std::uint64_t d, std::uint64_t t) {
    progress.update(split, d, t);
  }, options, overwrite);
  progress.finish();
  return 0;
}

}  // namespace dmcf::cli
