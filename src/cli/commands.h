// The `dmcf` subcommands. Each takes the arguments after its name and returns the process exit code.
#pragma once

#include <string>
#include <vector>

namespace dmcf::cli {

using Args = std::vector<std::string>;

struct Command {
  const char* name;
  const char* summary;
  int (*run)(const Args& args);
};

int cmd_version(const Args& args);
int cmd_inspect(const Args& args);
int cmd_convert(const Args& args);
int cmd_generate(const Args& args);
int cmd_summary(const Args& args);
int cmd_init(const Args& args);
int cmd_import_tf(const Args& args);
int cmd_train(const Args& args);
int cmd_rollout(const Args& args);
int cmd_evaluate(const Args& args);
int cmd_export(const Args& args);
int cmd_render(const Args& args);
int cmd_bench(const Args& args);

// The table main() dispatches on, in the order `dmcf --help` lists them.
const std::vector<Command>& commands();

}  // namespace dmcf::cli
