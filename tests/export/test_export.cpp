// dmcf export: the TorchScript step against the native step, loaded in this process and by a
// program that links only LibTorch and libdmcf_ops.so; the comparison's sensitivity; the error cases.
#include <sys/wait.h>
#include <torch/script.h>
#include <torch/torch.h>
// The jit headers bring glog, whose CHECK would shadow Catch's.
#undef CHECK
#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "config/config.h"
#include "export/export.h"
#include "export_cases.h"
#include "model_file/model_file.h"
#include "raw_tensors.h"

namespace fs = std::filesystem;
using dmcf::test::relative_difference;

namespace {

constexpr double kTolerance = 1e-5;

struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& name)
      : path(fs::temp_directory_path() / (name + "-" + std::to_string(::getpid()))) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  std::string operator/(const std::string& name) const { return (path / name).string(); }
};

// Positions, velocities and the displacement pos_next - pos (where the correction shows) within kTolerance.
void check_same_step(const std::vector<at::Tensor>& inputs, const at::Tensor& pos_next, const at::Tensor& vel_next,
                     const std::vector<at::Tensor>& native) {
  REQUIRE(pos_next.sizes() == native[0].sizes());
  REQUIRE(vel_next.sizes() == native[1].sizes());
  const double dp = relative_difference(pos_next, native[0]), dv = relative_difference(vel_next, native[1]);
  const double dd = relative_difference(pos_next - inputs[0], native[0] - inputs[0]);
  INFO("relative max difference: positions " << dp << ", velocities " << dv << ", displacement " << dd);
  CHECK(dp <= kTolerance);
  CHECK(dv <= kTolerance);
  CHECK(dd <= kTolerance);
}

std::pair<at::Tensor, at::Tensor> run_script(torch::jit::Module& m, const std::vector<at::Tensor>& inputs) {
  torch::NoGradGuard no_grad;
  const auto out = m.forward(std::vector<c10::IValue>(inputs.begin(), inputs.end())).toTuple();
  return {out->elements()[0].toTensor(), out->elements()[1].toTensor()};
}

struct Run {
  int status;
  std::string err;
};

Run run(const std::string& command, const TempDir& dir) {
  const std::string err = dir / "stderr.txt";
  const int raw = std::system((command + " >/dev/null 2>" + err).c_str());
  std::ifstream f(err);
  std::stringstream text;
  text << f.rdbuf();
  return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, text.str()};
}

}  // namespace

TEST_CASE("export: the TorchScript step equals the native step (2D and 3D, walls, gravity frames)", "[eval]") {
  TempDir dir("dmcf-export-inproc");
  uint64_t seed = 100;
  for (const auto& c : dmcf::test::export_cases()) {
    SECTION(c.name) {
      const auto f = dmcf::test::write_case(c, dir / c.name, seed);
      torch::jit::Module m = torch::jit::load(f.exported);
      const auto [pos, vel] = run_script(m, f.input_tensors);
      check_same_step(f.input_tensors, pos, vel, f.native_tensors);
      const double dt = dmcf::load_model(f.model).model->dt();
      // Where out_scale was raised, the correction is a visible part of the compared displacement.
      if (!c.overrides.empty() && c.overrides[0].rfind("model.out_scale", 0) == 0) {
        const auto& x = f.input_tensors;
        const at::Tensor advected = x[0] + dt * (x[1] + dt * x[4]);
        CHECK((f.native_tensors[0] - advected).abs().max().item<double>() >
              0.1 * (f.native_tensors[0] - x[0]).abs().max().item<double>());
      }
      CHECK(m.attr("dt").toDouble() == dt);
      CHECK(m.attr("dim").toInt() == f.input_tensors[0].size(1));
      CHECK_FALSE(m.is_training());
      m.train();
      CHECK(m.is_training());
    }
    ++seed;
  }
}

TEST_CASE("export: a program linking only LibTorch and libdmcf_ops runs the exported file", "[eval]") {
  TempDir dir("dmcf-export-loader");
  const auto& cases = dmcf::test::export_cases();
  for (const std::string name : {"wbc_sph_walls", "liquid3d_walls_rotated"}) {
    const auto c = std::find_if(cases.begin(), cases.end(), [&](const auto& e) { return e.name == name; });
    REQUIRE(c != cases.end());
    const auto f = dmcf::test::write_case(*c, dir / name, 7);
    const std::string out = dir / (name + "-out.bin");
    const Run r = run(std::string(LOAD_TORCHSCRIPT) + " " + f.exported + " " + f.inputs + " " + out, dir);
    INFO(name << ": " << r.err);
    REQUIRE(r.status == 0);
    const auto result = dmcf::test::read_tensors(out);
    REQUIRE(result.size() == 2);
    check_same_step(f.input_tensors, result[0], result[1], f.native_tensors);
  }
}

TEST_CASE("export: the comparison fails when the exported weights differ from the native ones", "[eval]") {
  TempDir dir("dmcf-export-sensitivity");
  const auto f = dmcf::test::write_case(dmcf::test::export_cases()[0], dir / "case", 5);
  torch::jit::Module m = torch::jit::load(f.exported);
  const auto [pos, vel] = run_script(m, f.input_tensors);
  // Perturb, one at a time, the output layer and the coarsest scale's first convolution of the native model.
  for (const std::string param : {"sym_convs.half_kernel", "conv1_0to3.kernel"}) {
    dmcf::LoadedModel native = dmcf::load_model(f.model);
    torch::NoGradGuard no_grad;
    auto params = native.model->named_parameters();
    REQUIRE(params.contains(param));
    params[param].add_(0.02);
    const auto& x = f.input_tensors;
    const dmcf::StepResult s = native.model->step({x[0], x[1], {}, x[4], x[2], x[3]});
    INFO(param);
    CHECK(relative_difference(pos - x[0], s.positions - x[0]) > 1e-3);
  }
}

TEST_CASE("export: input shapes are checked by the exported step", "[eval]") {
  TempDir dir("dmcf-export-shapes");
  const auto f = dmcf::test::write_case(dmcf::test::export_cases()[3], dir / "case", 9);
  torch::jit::Module m = torch::jit::load(f.exported);
  auto x = f.input_tensors;
  x[0] = at::zeros({10, 3});  // a 3D scene for a 2D model
  CHECK_THROWS_WITH(run_script(m, x), Catch::Contains("pos: expected [N, 2] positions"));
  x = f.input_tensors;
  x[4] = at::zeros({3});
  CHECK_THROWS_WITH(run_script(m, x), Catch::Contains("gravity: expected [2]"));
}

TEST_CASE("export: errors name the problem and leave no output file", "[eval]") {
  TempDir dir("dmcf-export-errors");
  const std::string dmcf = DMCF_BINARY, out = dir / "model.pt";

  // A model of another kind, through the library and through the CLI.
  const auto cconv = dmcf::config::parse_config("model:\n  name: cconv\n", "cconv test config");
  dmcf::save_model(dir / "cconv.dmcf", cconv, *dmcf::build_model(cconv));
  CHECK_THROWS_WITH(dmcf::export_torchscript(dmcf::load_model(dir / "cconv.dmcf"), out),
                    "export supports dmcf models (model.name is cconv)");
  CHECK_FALSE(fs::exists(out));
  Run r = run(dmcf + " export --model " + (dir / "cconv.dmcf") + " --out " + out, dir);
  CHECK(r.status == 1);
  CHECK_THAT(r.err, Catch::Contains("export supports dmcf models (model.name is cconv)"));
  CHECK_FALSE(fs::exists(out));

  r = run(dmcf + " export --model " + (dir / "missing.dmcf") + " --out " + out, dir);
  CHECK(r.status == 1);
  CHECK_THAT(r.err, Catch::Contains("missing.dmcf: no such model file"));
  CHECK_FALSE(fs::exists(out));

  std::ofstream(dir / "garbage.dmcf") << "not a model";
  r = run(dmcf + " export --model " + (dir / "garbage.dmcf") + " --out " + out, dir);
  CHECK(r.status == 1);
  CHECK_THAT(r.err, Catch::Contains("garbage.dmcf: not a dmcf model file"));
  CHECK_FALSE(fs::exists(out));

  const auto dmcf_config = dmcf::config::load_config(std::string(DMCF_SOURCE_DIR) + "/configs/water_ramps.yaml");
  dmcf::save_model(dir / "ramps.dmcf", dmcf_config, *dmcf::build_model(dmcf_config));
  r = run(dmcf + " export --model " + (dir / "ramps.dmcf"), dir);
  CHECK(r.status == 2);
  CHECK_THAT(r.err, Catch::Contains("dmcf export: --out is required"));
  r = run(dmcf + " export --model " + (dir / "ramps.dmcf") + " --out " + (dir / "ramps.dmcf/model.pt"), dir);
  CHECK(r.status == 1);
  CHECK_THAT(r.err, Catch::Contains("ramps.dmcf/model.pt: cannot create the directory"));
  // Missing directories are made.
  r = run(dmcf + " export --model " + (dir / "ramps.dmcf") + " --out " + (dir / "new/dir/model.pt"), dir);
  CHECK(r.status == 0);
  CHECK(fs::is_regular_file(dir.path / "new/dir/model.pt"));

  // And the CLI's success path writes a file that loads.
  r = run(dmcf + " export --model " + (dir / "ramps.dmcf") + " --out " + out, dir);
  REQUIRE(r.status == 0);
  CHECK(torch::jit::load(out).attr("dim").toInt() == 2);
  for (const auto& e : fs::directory_iterator(dir.path))
    CHECK(e.path().filename().string().find(".partial-") == std::string::npos);
}
