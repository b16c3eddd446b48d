// `dmcf convert SRC DST [--to gns|dmcf|hdf5]`: a whole data set into another format.
#include <cstdio>
#include <string>

#include "cli/commands.h"
#include "data/dataset.h"
#include "data/progress.h"

namespace dmcf::cli {

namespace {

const char* const kUsage =
    "usage: dmcf convert SRC DST [--to gns|dmcf|hdf5] [--wall-layers N] [--wall-spacing S] [--normal-sigma S]\n"
    "  SRC: any data set `dmcf inspect` reads. DST: a directory that does not exist yet or is empty;\n"
    "  it appears only once the whole conversion succeeded. --to defaults to hdf5.\n"
    "  For --to dmcf: static non-fluid particles become boundary samples with normals estimated with a\n"
    "  Gaussian of width --normal-sigma (default: half a cell of a 65-cell grid over the domain), and\n"
    "  trajectories without boundary samples get --wall-layers lattice layers at --wall-spacing outside\n"
    "  the bounds: by default 13 at 1/130 (the reference WaterRamps conversion) for GNS sources that are\n"
    "  not periodic, none for other sources; --wall-layers 0 adds none.\n";

}  // namespace

int cmd_convert(const Args& args) {
  std::vector<std::string> paths;
  std::string to = "hdf5";
  data::WriteOptions options;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (a == "--to" || a.rfind("--to=", 0) == 0) {
      if (a == "--to" && i + 1 >= args.size()) {
        std::fprintf(stderr, "dmcf convert: --to needs a format\n%s", kUsage);
        return 2;
      }
      to = a == "--to" ? args[++i] : a.substr(5);
    } else if (a == "--wall-layers" || a == "--wall-spacing" || a == "--normal-sigma") {
      double v = 0;
      std::size_t used = 0;
      try {
        if (i + 1 < args.size()) v = std::stod(args[i + 1], &used);
      } catch (const std::exception&) {
        used = 0;
      }
      const bool integer = a != "--wall-layers" || v == double(int(v));
      if (i + 1 >= args.size() || used != args[i + 1].size() || v < 0 || !integer || (a == "--wall-spacing" && v == 0)) {
        std::fprintf(stderr, "dmcf convert: %s needs a number %s\n%s", a.c_str(),
                     a == "--wall-layers" ? ">= 0 (an integer)" : a == "--wall-spacing" ? "> 0" : ">= 0", kUsage);
        return 2;
      }
      ++i;
      if (a != "--normal-sigma" && !options.walls) options.walls = data::WallSampling{};
      if (a == "--wall-layers") options.walls->layers = int(v);
      if (a == "--wall-spacing") options.walls->spacing = v;
      if (a == "--normal-sigma") options.normal_sigma = v;
    } else if (!a.empty() && a[0] == '-') {
      std::fprintf(stderr, "dmcf convert: unknown option '%s'\n%s", a.c_str(), kUsage);
      return 2;
    } else {
      paths.push_back(a);
    }
  }
  if (paths.size() != 2) {
    std::fprintf(stderr, "dmcf convert: expected SRC and DST, found %zu paths\n%s", paths.size(), kUsage);
    return 2;
  }
  data::Format format;
  try {
    format = data::format_from_name(to);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "dmcf convert: --to: %s\n%s", e.what(), kUsage);
    return 2;
  }
  const data::DataSet src = data::open_dataset(paths[0]);
  data::Progress progress(data::Progress::stderr_is_terminal());
  data::convert_dataset(src, paths[1], format, [&](const std::string& split, std::uint64_t d, std::uint64_t t) {
    progress.update(split, d, t);
  }, options);
  progress.finish();
  return 0;
}

}  // namespace dmcf::cli
