// The `dmcf inspect` and `dmcf convert` commands as a user runs them.
#include <sys/wait.h>

#include <algorithm>
#include <cstdio>

#include "data/dataset.h"
#include "data/formats.h"
#include "data_test_util.h"

using namespace dmcf::data;
using namespace dmcf::data::test;
using Catch::Contains;

namespace {

struct Run {
  int code;
  std::string out, err;
};

Run run(const std::string& args) {
  TempDir dir;
  const std::string cmd = std::string(DMCF_BINARY) + " " + args + " >" + (dir / "out") + " 2>" + (dir / "err");
  const int status = std::system(cmd.c_str());
  REQUIRE(WIFEXITED(status));
  return {WEXITSTATUS(status), read_file(dir / "out"), read_file(dir / "err")};
}

}  // namespace

TEST_CASE("dmcf inspect --json describes the canyon and LagrangeBench samples", "[data]") {
  Run r = run("inspect " + external("dmcf/canyon.msgpack.zst") + " --json");
  REQUIRE(r.code == 0);
  CHECK(r.err.empty());  // no progress line: stderr is not a terminal
  nlohmann::json j = nlohmann::json::parse(r.out);
  CHECK(j["format"] == "dmcf");
  CHECK(j["dim"] == 3);
  CHECK(j["splits"][0]["trajectories"] == 1);
  CHECK(j["splits"][0]["frames"]["max"] == 13);
  CHECK(j["splits"][0]["types"]["0"]["total"] == 1280);
  CHECK(j["splits"][0]["types"]["0"]["role"] == "fluid");
  CHECK(j["splits"][0]["boundary_points"]["max"] == 185447);

  r = run("inspect " + external("lagrangebench"));
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("hdf5 data set, dim 3") && Catch::Contains("split train: 1 trajectories, 1214 frames, 3 particles") &&
                        Catch::Contains("type 0 (fluid): 3 per trajectory") && Catch::Contains("bounds [0, 5] x [0, 5] x [0, 5]"));
}

TEST_CASE("dmcf convert writes a data set that dmcf inspect reads back", "[data]") {
  TempDir dir;
  fs::create_directories(dir / "gns");
  auto w = make_writer(Format::gns, dir / "gns", gns_metadata(2, 4));
  w->begin_split("valid");
  w->write(make_trajectory(0, 2, 4, 10, {5, 3}));
  w->end_split();
  w->finish();
  Run r = run("convert " + (dir / "gns") + " " + (dir / "h5"));
  REQUIRE(r.code == 0);
  CHECK(fs::exists(dir / "h5/valid.h5"));
  r = run("inspect --json " + (dir / "h5"));
  REQUIRE(r.code == 0);
  const nlohmann::json j = nlohmann::json::parse(r.out);
  CHECK(j["format"] == "hdf5");
  CHECK(j["dt"] == 0.0025);
  CHECK(j["splits"][0]["types"]["3"]["role"] == "kinematic");
  CHECK(j["splits"][0]["types"]["5"]["total"] == 5);
}

TEST_CASE("dmcf inspect/convert: usage errors exit 2, data errors exit 1 with one line", "[data]") {
  TempDir dir;
  CHECK(run("inspect").code == 2);
  CHECK(run("inspect a b").code == 2);
  CHECK(run("inspect --yaml x").code == 2);
  CHECK(run("convert onlyone").code == 2);
  CHECK(run("convert a b --to csv").code == 2);
  CHECK(run("inspect --help").code == 0);
  Run r = run("inspect " + (dir / "missing"));
  CHECK(r.code == 1);
  CHECK(r.err == "dmcf inspect: error: " + (dir / "missing") + ": no such file or directory\n");
  r = run("convert " + (dir / "missing") + " " + (dir / "out"));
  CHECK(r.code == 1);
  CHECK_THAT(r.err, Catch::StartsWith("dmcf convert: error: "));
  CHECK_FALSE(fs::exists(dir / "out"));
}

TEST_CASE("dmcf convert GNS -> DMCF -> GNS: dmcf inspect reads the result, 2D with the source's bounds", "[data]") {
  TempDir dir;
  auto w = make_writer(Format::gns, dir / "gns", gns_metadata(2, 4));
  w->begin_split("train");
  w->write(make_trajectory(0, 2, 4, 10, {5}));
  w->end_split();
  w->finish();
  REQUIRE(run("convert " + (dir / "gns") + " " + (dir / "dmcf") + " --to dmcf").code == 0);
  Run r = run("convert " + (dir / "dmcf") + " " + (dir / "back") + " --to gns");
  REQUIRE(r.code == 0);
  r = run("inspect " + (dir / "back"));
  CHECK(r.err.empty());
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Contains("gns data set, dim 2\n") && Contains("bounds [0.1, 0.9] x [0.1, 0.9]\n") &&
                        Contains("type 5 (fluid): 10 per trajectory") && Contains("boundary samples: 6084"));
}

TEST_CASE("dmcf convert refuses to lose data in one line unless --allow-loss names it", "[data]") {
  TempDir dir;
  Metadata md = gns_metadata(2, 3);
  md.roles = {{0, Role::fluid}};
  Trajectory t = make_trajectory(0, 2, 3, 4, {0});
  t.mass.assign(4, 1.0f);
  auto w = make_writer(Format::hdf5, dir / "h5", md);
  w->begin_split("train");
  w->write(t);
  w->end_split();
  w->finish();
  Run r = run("convert " + (dir / "h5") + " " + (dir / "gns") + " --to gns");
  CHECK(r.code == 1);
  CHECK(r.err == "dmcf convert: error: " + (dir / "h5") +
                     ": split train: trajectory 0: GNS cannot hold mass (--allow-loss mass leaves them out)\n");
  CHECK_FALSE(fs::exists(dir / "gns"));
  r = run("convert " + (dir / "h5") + " " + (dir / "gns") + " --to gns --allow-loss mass,colour");
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("--allow-loss: expected a comma-separated list of velocity"));
  REQUIRE(run("convert " + (dir / "h5") + " " + (dir / "gns") + " --to gns --allow-loss mass").code == 0);
  CHECK(run("inspect " + (dir / "gns")).code == 0);
}

TEST_CASE("dmcf inspect says when a DMCF data set is planar, and a flipped byte is one line naming the file",
          "[data]") {
  TempDir dir;
  fs::create_directories(dir / "dmcf/train");
  Trajectory t = make_trajectory(0, 3, 3, 4, {0});
  for (std::size_t i = 2; i < t.position.size(); i += 3) t.position[i] = 0;
  const std::string file = dir / "dmcf/train/a.msgpack.zst";
  write_dmcf_file(file, t);
  Run r = run("inspect " + (dir / "dmcf"));
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Contains("dmcf data set, dim 3 with z = 0 throughout (converts as 2D)\n"));
  r = run("inspect --json " + (dir / "dmcf"));
  REQUIRE(r.code == 0);
  CHECK(nlohmann::json::parse(r.out)["planar"] == true);
  std::string bytes = read_file(file);
  bytes[bytes.size() / 2] ^= 0x04;
  write_file(file, bytes);
  r = run("inspect " + (dir / "dmcf"));
  CHECK(r.code == 1);
  CHECK_THAT(r.err, Catch::StartsWith("dmcf inspect: error: " + file + ": ") && Catch::EndsWith("\n"));
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
}
