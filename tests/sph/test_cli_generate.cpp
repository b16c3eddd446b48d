// `dmcf generate` as users run it: exit codes, messages, output in each format.
#include <catch2/catch.hpp>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "data/dataset.h"

namespace fs = std::filesystem;

namespace {

struct Run {
  int code;
  std::string err;
};

Run run_dmcf(const std::string& args) {
  const fs::path err = fs::temp_directory_path() / ("dmcf_sph_cli_err_" + std::to_string(::getpid()));
  const int status = std::system((std::string(DMCF_BINARY) + " " + args + " 2>" + err.string()).c_str());
  std::ifstream in(err);
  std::stringstream ss;
  ss << in.rdbuf();
  fs::remove(err);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, ss.str()};
}

fs::path write_config(const std::string& name, const std::string& text) {
  const fs::path p = fs::temp_directory_path() / ("dmcf_sph_cli_" + std::to_string(::getpid()) + "_" + name);
  std::ofstream(p) << text;
  return p;
}

const char* const kConfig = R"(dim: 2
frames: 4
solver: {spacing: 0.05, sound_speed: 30}
random:
  splits: {train: 1, valid: 1}
  fluid_size: [0.2, 0.4]
  min_particles: 10
)";

}  // namespace

TEST_CASE("dmcf generate: usage errors exit 2, data errors exit 1 without output", "[sph]") {
  const fs::path cfg = write_config("ok.yaml", kConfig);
  const fs::path out = fs::temp_directory_path() / ("dmcf_sph_cli_out_" + std::to_string(::getpid()));
  fs::remove_all(out);
  CHECK(run_dmcf("generate").code == 2);
  CHECK(run_dmcf("generate --config " + cfg.string()).code == 2);
  const Run fmt = run_dmcf("generate --config " + cfg.string() + " --out " + out.string() + " --format xyz");
  CHECK(fmt.code == 2);
  CHECK_THAT(fmt.err, Catch::Contains("--format"));
  CHECK(run_dmcf("generate --config " + cfg.string() + " --out " + out.string() + " --seed -3").code == 2);
  const fs::path bad = write_config("bad.yaml", "dim: 2\nfrmes: 3\n");
  const Run r = run_dmcf("generate --config " + bad.string() + " --out " + out.string());
  CHECK(r.code == 1);
  CHECK_THAT(r.err, Catch::Contains("dmcf generate: error: " + bad.string() +
                                    ":2: unknown key 'frmes'; the nearest valid key is 'frames'"));
  CHECK(!fs::exists(out));
  fs::remove(bad);
  fs::remove(cfg);
}

TEST_CASE("dmcf generate writes hdf5, gns and dmcf data sets that read back", "[sph]") {
  const fs::path cfg = write_config("fmt.yaml", kConfig);
  for (const char* format : {"hdf5", "gns", "dmcf"}) {
    INFO(format);
    const fs::path out = fs::temp_directory_path() / ("dmcf_sph_cli_" + std::string(format) + std::to_string(::getpid()));
    fs::remove_all(out);
    const Run r = run_dmcf("generate --config " + cfg.string() + " --out " + out.string() + " --seed 3 --format " + format);
    REQUIRE(r.code == 0);
    CHECK_THAT(r.err, Catch::Contains("2 scenes"));
    const dmcf::data::DataSet ds = dmcf::data::open_dataset(out.string());
    CHECK(dmcf::data::format_name(ds.format) == std::string(format));
    CHECK(ds.splits.size() == 2);
    auto reader = ds.open(ds.splits.at(0));
    dmcf::data::Trajectory t;
    REQUIRE(reader->next(t));
    CHECK(t.dim == 2);  // DMCF files are 3D with z = 0; their metadata.json says dim 2
    CHECK(t.particles > 0);
    fs::remove_all(out);
  }
  fs::remove(cfg);
}
