// `dmcf SUBCOMMAND [args...]`: dispatches to the subcommands of commands.h. Errors from any subcommand are
// reported as one line on stderr with a non-zero exit; SIGINT/SIGTERM remove the outputs being written.
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

#include "cli/commands.h"
#include "output/output.h"
#include "runtime/device.h"
#include "runtime/error_line.h"

namespace dmcf::cli {

const std::vector<Command>& commands() {
  static const std::vector<Command> table = {
      {"version", "print the dmcf and LibTorch versions", cmd_version},
      {"inspect", "describe a data set (GNS, DMCF or HDF5): splits, trajectories, particles", cmd_inspect},
      {"convert", "convert a data set to gns, dmcf or hdf5", cmd_convert},
      {"generate", "simulate the scenes of a config (configs/data) into a data set with the SPH solver", cmd_generate},
      {"summary", "print the layers and the parameter count of a configured model", cmd_summary},
      {"init", "write an untrained model file for a config", cmd_init},
      {"import-tf", "write a model file with the weights of a DMCF TensorFlow checkpoint", cmd_import_tf},
      {"train", "train a model from a config (data, model and train sections)", cmd_train},
      {"rollout", "roll a model out on a data split into rollout.h5", cmd_rollout},
      {"evaluate", "roll models out and score them with the paper's metrics", cmd_evaluate},
      {"export", "write a model as a self-contained TorchScript file", cmd_export},
      {"render", "draw a rollout as a GIF or PNG (prediction beside ground truth)", cmd_render},
      {"bench", "ms per frame of a model and of the SPH solver at given sizes", cmd_bench},
  };
  return table;
}

}  // namespace dmcf::cli

namespace {

void print_usage(std::FILE* out) {
  std::fprintf(out, "usage: dmcf COMMAND [ARGS...]\n\ncommands:\n");
  for (const auto& c : dmcf::cli::commands()) std::fprintf(out, "  %-12s %s\n", c.name, c.summary);
  std::fprintf(out, "\n`dmcf COMMAND --help` describes one command.\n");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h")) {
    print_usage(argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  const std::string name = argv[1];
  for (const auto& c : dmcf::cli::commands()) {
    if (name != c.name) continue;
    try {
      dmcf::output::handle_interrupts();
      return c.run(dmcf::cli::Args(argv + 2, argv + argc));
    } catch (const dmcf::DeviceUnavailable& e) {  // a usage error, on one line: the usage would not help
      std::fprintf(stderr, "dmcf %s: error: %s\n", c.name, e.what());
      return 2;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "dmcf %s: error: %s\n", c.name, dmcf::error_line(e).c_str());
      return 1;
    }
  }
  std::fprintf(stderr, "dmcf: unknown command '%s'\n", name.c_str());
  print_usage(stderr);
  return 2;
}
