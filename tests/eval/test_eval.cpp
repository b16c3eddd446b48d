// dmcf rollout / dmcf evaluate: momentum conservation of a random DMCF model against a random CConv
// model on free drops, the rollout.h5 layout, --steps/--trajectories/--gravity, TorchScript rollouts against
// native ones, the robustness protocols, evaluate's outputs, metrics of hand-made rollouts, and bad inputs.
#include <ATen/ATen.h>
#include <hdf5.h>
#include <sys/wait.h>
#include <unistd.h>
#include <torch/script.h>
// The jit headers bring glog, whose CHECK would shadow Catch's.
#undef CHECK
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "config/config.h"
#include "data/dataset.h"
#include "eval/evaluate.h"
#include "eval/rollout.h"
#include "export/export.h"
#include "model_file/model_file.h"
#include "models/advection.h"
#include "data/rollout_file.h"

namespace fs = std::filesystem;
using dmcf::data::Trajectory;

namespace {

constexpr double kDt = 0.0025;
constexpr float kSpacing = 0.005f;

struct TempDir {
  fs::path path;
  TempDir() : path(fs::temp_directory_path() / ("dmcf-eval-" + std::to_string(::getpid()))) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  std::string operator/(const std::string& name) const { return (path / name).string(); }
};
const TempDir& tmp() {
  static const TempDir dir;
  return dir;
}

std::pair<int, std::string> run_dmcf(const std::string& args) {
  const std::string err = tmp() / "stderr.txt";
  const int status = std::system((std::string(DMCF_BINARY) + " " + args + " >/dev/null 2>" + err).c_str());
  std::ifstream in(err);
  std::stringstream ss;
  ss << in.rdbuf();
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, ss.str()};
}

// A square drop of k x k fluid particles at spacing kSpacing centred at c, moving with velocity v.
void add_drop(std::vector<std::array<float, 4>>& particles, float cx, float cy, int k, float vx, float vy) {
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j)
      particles.push_back({cx + (float(i) - (k - 1) / 2.0f) * kSpacing, cy + (float(j) - (k - 1) / 2.0f) * kSpacing, vx, vy});
}

// Ballistic trajectory of the particles (x, y, vx, vy) without gravity; static ones have v = 0.
Trajectory ballistic(const std::vector<std::array<float, 4>>& p, const std::vector<int64_t>& types, int frames,
                     bool velocities) {
  Trajectory t;
  t.dim = 2;
  t.frames = frames;
  t.particles = int64_t(p.size());
  t.particle_type = types;
  t.dt = kDt;
  t.gravity = {0, 0};
  for (int f = 0; f < frames; ++f)
    for (const auto& q : p) {
      t.position.push_back(q[0] + float(f * kDt) * q[2]);
      t.position.push_back(q[1] + float(f * kDt) * q[3]);
      if (velocities) t.velocity.insert(t.velocity.end(), {q[2], q[3]});
    }
  return t;
}

std::string write_data(const std::string& name, const std::vector<Trajectory>& trajs, double dt = kDt) {
  dmcf::data::Metadata md;
  md.dim = 2;
  md.dt = dt;
  md.roles = {{0, dmcf::data::Role::fluid}, {1, dmcf::data::Role::static_boundary}};
  const std::string dir = tmp() / name;
  auto w = dmcf::data::make_writer(dmcf::data::Format::hdf5, dir, md);
  w->begin_split("test");
  for (auto t : trajs) {
    t.dt = dt;
    w->write(t);
  }
  w->end_split();
  w->finish();
  return dir;
}

// Two drops colliding, no gravity, no walls; 51 frames with velocities.
const std::string& drops_data() {
  static const std::string dir = [] {
    std::vector<Trajectory> trajs;
    for (int k = 0; k < 2; ++k) {
      std::vector<std::array<float, 4>> p;
      add_drop(p, -0.02f, 0.001f * float(k), 6, 0.5f, 0.1f);
      add_drop(p, 0.02f, 0.0f, 5 + k, -0.3f, 0.0f);
      trajs.push_back(ballistic(p, std::vector<int64_t>(p.size(), 0), 51, true));
    }
    return write_data("drops", trajs);
  }();
  return dir;
}

// Fluid particles interleaved with static ones (a floor, type 1), no velocities (so the rollout starts at 1).
const std::string& floor_data() {
  static const std::string dir = [] {
    std::vector<Trajectory> trajs;
    for (int k = 0; k < 3; ++k) {
      std::vector<std::array<float, 4>> p;
      std::vector<int64_t> types;
      for (int i = 0; i < 8; ++i) p.push_back({-0.02f + float(i) * kSpacing, -0.03f, 0, 0}), types.push_back(1);
      add_drop(p, 0.0f, 0.0f, 5, 0.0f, -0.2f - 0.1f * float(k));
      types.resize(p.size(), 0);
      for (int i = 0; i < 4; ++i) p.push_back({-0.02f + float(i) * kSpacing, -0.035f, 0, 0}), types.push_back(1);
      trajs.push_back(ballistic(p, types, 12 + k, false));
    }
    return write_data("floor", trajs);
  }();
  return dir;
}

std::string config_text(const std::string& file) {
  std::ifstream in(std::string(DMCF_SOURCE_DIR) + "/" + file);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A model file for `yaml` (randomly initialised with `seed`).
std::string model_file(const std::string& name, const std::string& yaml, const std::vector<std::string>& overrides = {},
                       uint64_t seed = 1) {
  const std::string path = tmp() / name;
  if (fs::exists(path)) return path;
  at::manual_seed(seed);
  const auto c = dmcf::config::parse_config(yaml, name, overrides);
  auto m = dmcf::build_model(c);
  dmcf::save_model(path, c, *m);
  return path;
}

const char* const kTiny = R"(model:
  name: dmcf
  dim: 2
  layer_channels: [[4], [8, 4], [8]]
  strides: [1, 2]
  particle_radii: [0.01, 0.02]
  voxel_size: [0.005, 0.005, 0]
  dt: 0.0025
  out_scale: [1e-4, 1e-4, 0]
)";
const std::string& tiny_model() {
  static const std::string p = model_file("tiny.model", kTiny);
  return p;
}

// Total momentum (unit masses) of the fluid rows per frame, from finite differences; frame 0 from `v0`.
std::vector<std::array<double, 2>> momenta(const dmcf::eval::Rollout& r) {
  const at::Tensor x = r.position.index_select(1, at::nonzero(r.fluid).flatten()).to(at::kDouble);
  const at::Tensor v = (x.slice(0, 1) - x.slice(0, 0, -1)) / kDt;
  std::vector<std::array<double, 2>> out;
  for (int64_t f = 0; f < v.size(0); ++f)
    out.push_back({v[f].select(1, 0).sum().item<double>(), v[f].select(1, 1).sum().item<double>()});
  return out;
}

// max_t |P_t - P_0| / sum_i |v_i^t| over the predicted frames, P_0 the data's initial momentum.
double momentum_drift(const dmcf::eval::Rollout& r, std::array<double, 2> p0) {
  const at::Tensor x = r.position.index_select(1, at::nonzero(r.fluid).flatten()).to(at::kDouble);
  const at::Tensor v = (x.slice(0, 1) - x.slice(0, 0, -1)) / kDt;
  const auto p = momenta(r);
  double worst = 0;
  for (std::size_t f = 0; f < p.size(); ++f) {
    const double dp = std::hypot(p[f][0] - p0[0], p[f][1] - p0[1]);
    worst = std::max(worst, dp / v[int64_t(f)].norm(2, {1}).sum().item<double>());
  }
  return worst;
}

struct H5 {
  hid_t id;
  explicit H5(const std::string& path) : id(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT)) { REQUIRE(id >= 0); }
  ~H5() { H5Fclose(id); }
  std::vector<hsize_t> dims(const std::string& ds) const {
    const hid_t d = H5Dopen2(id, ds.c_str(), H5P_DEFAULT);
    REQUIRE(d >= 0);
    const hid_t s = H5Dget_space(d);
    std::vector<hsize_t> out(std::size_t(H5Sget_simple_extent_ndims(s)));
    H5Sget_simple_extent_dims(s, out.data(), nullptr);
    H5Sclose(s);
    H5Dclose(d);
    return out;
  }
  template <typename T>
  std::vector<T> read(const std::string& ds, hid_t type) const {
    std::size_t n = 1;
    for (auto d : dims(ds)) n *= d;
    std::vector<T> out(n);
    const hid_t d = H5Dopen2(id, ds.c_str(), H5P_DEFAULT);
    if (n) REQUIRE(H5Dread(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) >= 0);
    H5Dclose(d);
    return out;
  }
  bool has(const std::string& name) const { return H5Lexists(id, name.c_str(), H5P_DEFAULT) > 0; }
  double number(const char* name) const {
    double v = 0;
    const hid_t a = H5Aopen(id, name, H5P_DEFAULT);
    H5Aread(a, H5T_NATIVE_DOUBLE, &v);
    H5Aclose(a);
    return v;
  }
  std::string text(const char* name) const {
    const hid_t a = H5Aopen(id, name, H5P_DEFAULT);
    const hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, H5T_VARIABLE);
    char* s = nullptr;
    H5Aread(a, t, &s);
    std::string out = s ? s : "";
    H5free_memory(s);
    H5Tclose(t);
    H5Aclose(a);
    return out;
  }
};

at::Tensor floats(const std::vector<float>& v, std::vector<int64_t> shape) {
  return at::from_blob(const_cast<float*>(v.data()), shape, at::kFloat).clone();
}

}  // namespace

TEST_CASE("rollout: a random DMCF model conserves the momentum of free drops, a random CConv model does not", "[eval]") {
  const auto scenes = dmcf::eval::load_scenes(drops_data(), "test", dmcf::scene::SceneOptions{{}, 2});
  REQUIRE(scenes.size() == 2);
  // Corrections that matter: out_scale raised from 6.25e-6 to 2.5e-4 (a twentieth of the spacing per unit output).
  const auto dmcf = dmcf::load_any_model(
      model_file("wbc.model", config_text("configs/wbc_sph.yaml"), {"model.out_scale=[2.5e-4, 2.5e-4, 0]"}));
  const auto cconv = dmcf::load_any_model(model_file("cconv.model", config_text("configs/cconv_wbc_sph.yaml")));
  dmcf::eval::RolloutOptions o;
  o.steps = 50;           // the data has 51 frames: ground truth for every frame
  o.trajectories = {0};   // (the second is a variant; one keeps the test short)
  const auto adv = dmcf::eval::rollout(*dmcf::make_advection_model(2, kDt, 0.01), scenes, o);
  const auto rd = dmcf::eval::rollout(*dmcf.model, scenes, o);
  const auto rc = dmcf::eval::rollout(*cconv.model, scenes, o);
  for (std::size_t k = 0; k < rd.size(); ++k) {
    INFO("trajectory " << k);
    const at::Tensor v0 = scenes[k].velocities[0].to(at::kDouble);
    const std::array<double, 2> p0{v0.select(1, 0).sum().item<double>(), v0.select(1, 1).sum().item<double>()};
    // The corrections move the particles by a fifth of a spacing and more over the rollout ...
    const double moved = (rd[k].position[50] - adv[k].position[50]).norm(2, {1}).mean().item<double>();
    INFO("mean distance to plain advection at frame 50: " << moved);
    CHECK(moved > 0.2 * kSpacing);
    // ... and keep the total momentum, while CConv's do not.
    const double d = momentum_drift(rd[k], p0), c = momentum_drift(rc[k], p0);
    INFO("relative momentum drift: dmcf " << d << ", cconv " << c);
    CHECK(d <= 1e-5);
    CHECK(c > 1e-3);
    CHECK(c > 1000 * d);
    CHECK(momentum_drift(adv[k], p0) <= 1e-5);
  }
}

TEST_CASE("dmcf rollout: rollout.h5 layout, ground-truth start and non-fluid particles, --steps, --trajectories", "[eval]") {
  const std::string out = tmp() / "rollout-floor";
  auto [code, err] = run_dmcf("rollout --model " + tiny_model() + " --data " + floor_data() + " --out " + out);
  INFO(err);
  REQUIRE(code == 0);
  dmcf::data::DataSet ds = dmcf::data::open_dataset(floor_data());
  auto reader = ds.open(ds.splits.at(0));
  H5 f(out + "/rollout.h5");
  CHECK(f.number("dt") == kDt);
  CHECK(f.number("dim") == 2);
  CHECK(f.text("model") == "tiny.model");
  Trajectory t;
  for (int k = 0; reader->next(t); ++k) {
    char g[16];
    std::snprintf(g, sizeof g, "%05d", k);
    INFO("group " << g);
    const std::string G = std::string(g) + "/";
    // No velocities in the data: the rollout starts at frame 1 and runs to the last frame.
    const hsize_t T = hsize_t(t.frames - 1), N = hsize_t(t.particles);
    CHECK(f.dims(G + "position") == std::vector<hsize_t>{T, N, 2});
    CHECK(f.dims(G + "ground_truth") == std::vector<hsize_t>{T, N, 2});
    CHECK(f.read<int64_t>(G + "particle_type", H5T_NATIVE_INT64) == t.particle_type);
    const auto fluid = f.read<uint8_t>(G + "fluid", H5T_NATIVE_UINT8);
    for (std::size_t i = 0; i < fluid.size(); ++i) CHECK(fluid[i] == (t.particle_type[i] == 0));
    CHECK(f.dims(G + "boundary") == std::vector<hsize_t>{12, 2});  // the static particles as boundary samples
    const at::Tensor pos = floats(f.read<float>(G + "position", H5T_NATIVE_FLOAT), {int64_t(T), int64_t(N), 2});
    const at::Tensor gt = floats(f.read<float>(G + "ground_truth", H5T_NATIVE_FLOAT), {int64_t(T), int64_t(N), 2});
    const at::Tensor data = floats(t.position, {t.frames, int64_t(N), 2}).slice(0, 1);
    CHECK(at::equal(gt, data));
    CHECK(at::equal(pos[0], gt[0]));  // frame 0 is the ground truth
    const at::Tensor statics = at::nonzero(at::tensor(t.particle_type) != 0).flatten();
    CHECK(at::equal(pos.index_select(1, statics), gt.index_select(1, statics)));
    CHECK_FALSE(at::equal(pos[T - 1], gt[T - 1]));  // the fluid is predicted
  }
  // The render library reads the file.
  dmcf::data::RolloutFile rf(out + "/rollout.h5", 2);
  CHECK(rf.has_ground_truth());

  std::tie(code, err) = run_dmcf("rollout --model " + tiny_model() + " --data " + floor_data() + " --steps 4 --trajectories 2,0 --out " + out + " --overwrite");
  REQUIRE(code == 0);
  H5 s(out + "/rollout.h5");
  CHECK(s.has("00002"));
  CHECK(s.has("00000"));
  CHECK_FALSE(s.has("00001"));
  CHECK(s.dims("00002/position") == std::vector<hsize_t>{5, 25 + 12, 2});
}

TEST_CASE("rollout: free drops without boundary, --gravity, and rollouts past the data's end", "[eval]") {
  const std::string out = tmp() / "rollout-drops";
  auto [code, err] = run_dmcf("rollout --model " + tiny_model() + " --data " + drops_data() + " --steps 3 --gravity 0,-9.81 --out " + out);
  INFO(err);
  REQUIRE(code == 0);
  H5 f(out + "/rollout.h5");
  CHECK(f.dims("00000/boundary") == std::vector<hsize_t>{0, 2});
  CHECK(f.dims("00001/position") == std::vector<hsize_t>{4, 72, 2});

  // The gravity given is the gravity the model steps with (advection: x1 = x0 + dt (v0 + dt g)).
  const auto scenes = dmcf::eval::load_scenes(drops_data(), "test", dmcf::scene::SceneOptions{{}, 2});
  dmcf::eval::RolloutOptions o;
  o.steps = 60;  // beyond the 51 frames: no ground truth
  o.gravity = {1.5, -20};
  const auto r = dmcf::eval::rollout(*dmcf::make_advection_model(2, kDt, 0.01), scenes, o);
  CHECK_FALSE(r[0].ground_truth.defined());
  CHECK(r[0].position.size(0) == 61);
  const at::Tensor g = at::tensor({1.5, -20.0}).to(at::kFloat);
  const at::Tensor expected = scenes[0].positions[0] + kDt * (scenes[0].velocities[0] + kDt * g);
  CHECK(at::allclose(r[0].position[1], expected, 0, 1e-7));
  o.gravity = {1, 2, 3};
  CHECK_THROWS_WITH(dmcf::eval::rollout(*dmcf::make_advection_model(2, kDt, 0.01), scenes, o),
                    Catch::Contains("--gravity: expected 2 components"));
}

TEST_CASE("load_scenes: a single data file is its own split, and a time step and gravity it lacks are the model's", "[eval]") {
  // canyon.msgpack.zst states neither dt nor gravity.
  const std::string canyon = std::string(DMCF_EXTERNAL_DIR) + "/dmcf/canyon.msgpack.zst";
  const auto nm = dmcf::load_any_model(
      model_file("liquid3d-g.model", config_text("configs/liquid3d.yaml"), {"data.gravity=[0.5, -5, 0]"}));
  CHECK(nm.gravity == std::vector<double>{0.5, -5, 0});
  dmcf::eval::RolloutOptions o;
  auto scenes = dmcf::eval::load_scenes(canyon, "", dmcf::eval::scene_options(nm, o));
  REQUIRE(scenes.size() == 1);
  CHECK(scenes[0].name == "canyon/00000");
  CHECK(scenes[0].dt == Approx(0.02).epsilon(1e-12));
  CHECK(at::equal(scenes[0].gravity, at::tensor({0.5f, -5.0f, 0.0f})));
  o.dt = 0.01;  // --dt replaces it
  scenes = dmcf::eval::load_scenes(canyon, "", dmcf::eval::scene_options(nm, o));
  CHECK(scenes[0].dt == Approx(0.01).epsilon(1e-12));
  CHECK_NOTHROW(dmcf::eval::check_scenes(*nm.model, nm.file, scenes));  // a warning, not an error

  // Data with a time step keep theirs; a directory's default split is test.
  dmcf::scene::SceneOptions so{{}, 2};
  so.dt = 0.02;
  const auto drops = dmcf::eval::load_scenes(drops_data(), "", so);
  CHECK(drops[0].name == "test/00000");
  CHECK(drops[0].dt == Approx(kDt).epsilon(1e-12));
}

TEST_CASE("rollout: an exported TorchScript file rolls out as the model file does", "[eval]") {
  const std::string pt = tmp() / "tiny.pt";
  dmcf::export_torchscript(dmcf::load_model(tiny_model()), pt);
  const std::string a = tmp() / "native", b = tmp() / "script";
  for (const auto& [model, out] : {std::pair{tiny_model(), a}, std::pair{pt, b}}) {
    const auto [code, err] = run_dmcf("rollout --model " + model + " --data " + floor_data() + " --steps 8 --out " + out);
    INFO(err);
    REQUIRE(code == 0);
  }
  H5 fa(a + "/rollout.h5"), fb(b + "/rollout.h5");
  CHECK(fb.text("model") == "tiny.pt");
  for (const char* g : {"00000", "00001", "00002"}) {
    const auto dims = fa.dims(std::string(g) + "/position");
    REQUIRE(fb.dims(std::string(g) + "/position") == dims);
    const std::vector<int64_t> shape(dims.begin(), dims.end());
    const at::Tensor pa = floats(fa.read<float>(std::string(g) + "/position", H5T_NATIVE_FLOAT), shape);
    const at::Tensor pb = floats(fb.read<float>(std::string(g) + "/position", H5T_NATIVE_FLOAT), shape);
    // Relative to the displacement over the rollout (where the model's corrections show).
    const double diff = (pa - pb).abs().max().item<double>(), moved = (pa[-1] - pa[0]).abs().max().item<double>();
    INFO(g << ": max difference " << diff << ", max displacement " << moved);
    CHECK(diff <= 1e-5 * moved);
    CHECK(moved > 0);
  }
}

// A model that records the states it is given and steps like advection (to see the protocols' inputs).
class Recorder : public dmcf::StepModel {
 public:
  std::vector<dmcf::SceneState> seen;
  dmcf::StepResult step(const dmcf::SceneState& s) override {
    seen.push_back(s);
    dmcf::StepResult r;
    r.velocities = s.velocities + kDt * s.gravity;
    r.positions = s.positions + kDt * r.velocities;
    return r;
  }
  int dim() const override { return 2; }
  double dt() const override { return kDt; }
  double radius() const override { return 0.01; }
};

TEST_CASE("rollout protocols: input noise per particle and subsampling with scaled kernels", "[eval]") {
  const auto scenes = dmcf::eval::load_scenes(drops_data(), "test", dmcf::scene::SceneOptions{{}, 2});
  dmcf::eval::RolloutOptions o;
  o.steps = 2;
  Recorder clean;
  const auto r0 = dmcf::eval::rollout(clean, scenes, o);

  o.noise_percent = 50;  // std 0.5 * radius / 2 = 0.0025
  Recorder noisy;
  const auto r1 = dmcf::eval::rollout(noisy, scenes, o);
  const at::Tensor offset = noisy.seen[0].positions - clean.seen[0].positions;
  CHECK(offset.std().item<double>() == Approx(0.0025).epsilon(0.2));
  CHECK(at::allclose(noisy.seen[0].velocities, clean.seen[0].velocities));
  CHECK(at::equal(r1[0].position[0], r0[0].position[0]));  // frame 0 stays the ground truth

  o.noise_percent = 0;
  o.subsample = 0.5;
  Recorder sub;
  const auto r2 = dmcf::eval::rollout(sub, scenes, o);
  const int64_t n = scenes[0].particles();
  REQUIRE(r2[0].position.size(1) == std::llround(0.5 * double(n)));
  // The kept particles' ground truth, and the model sees lengths divided by s = 2^(1/2).
  const at::Tensor kept = at::nonzero(
      (r2[0].position[0].unsqueeze(1) - scenes[0].positions[0].unsqueeze(0)).abs().sum(2) == 0).select(1, 1);
  REQUIRE(kept.size(0) == r2[0].position.size(1));
  CHECK(at::equal(r2[0].ground_truth, scenes[0].positions.slice(0, 0, 3).index_select(1, kept)));
  const double s = std::sqrt(2.0);
  CHECK(at::allclose(sub.seen[0].positions * s, scenes[0].positions[0].index_select(0, kept), 0, 1e-7));
  CHECK(at::allclose(sub.seen[0].velocities * s, scenes[0].velocities[0].index_select(0, kept), 0, 1e-6));
  // Advection is scale-free: the subsampled rollout moves the kept particles as the full one does.
  CHECK(at::allclose(r2[0].position, r0[0].position.index_select(1, kept), 0, 1e-6));
}

TEST_CASE("metrics of a rollout against itself are 0, against a shifted copy the shift", "[eval]") {
  // Exactly representable ballistic motion (no gravity): finite-difference velocities are exact.
  dmcf::eval::Rollout r;
  r.group = "00000";
  const int64_t T = 12, n = 30;
  r.ground_truth = at::zeros({T, n, 2}, at::kFloat);
  for (int64_t f = 0; f < T; ++f)
    for (int64_t i = 0; i < n; ++i) {
      r.ground_truth[f][i][0] = float(i % 6) / 128 + float(f) / 1024;
      r.ground_truth[f][i][1] = float(i / 6) / 128 - float(f) / 2048;
    }
  r.position = r.ground_truth.clone();
  r.fluid = at::ones({n}, at::kByte);
  r.boundary = at::zeros({0, 2});
  r.gravity = at::zeros({2});
  dmcf::eval::MetricOptions mo;
  mo.r0 = 2.0 / 128;
  mo.sinkhorn_every = 5;
  const auto m = dmcf::eval::frame_metrics(r, kDt, mo);
  const auto means = dmcf::eval::trajectory_means(m);
  REQUIRE(means.size() == dmcf::eval::metric_names().size());
  for (std::size_t k = 0; k < means.size(); ++k) {
    INFO(dmcf::eval::metric_names()[k]);
    CHECK(std::abs(means[k]) <= 1e-12);
  }
  CHECK(std::isnan(m.values[3][1]));  // Sinkhorn on frames 0, 5, 10 and the last only
  CHECK_FALSE(std::isnan(m.values[3][5]));
  CHECK_FALSE(std::isnan(m.values[3][11]));

  // A shift of 0.001 (a tenth of the spacing) from frame 1 on.
  r.position.slice(0, 1) += at::tensor({0.0006f, 0.0008f});
  const auto s = dmcf::eval::trajectory_means(dmcf::eval::frame_metrics(r, kDt, mo));
  CHECK(s[0] == Approx(0.001).epsilon(1e-4));      // mean distance
  CHECK(s[1] == Approx(0.5e-6).epsilon(1e-3));     // mse: (0.0006^2 + 0.0008^2) / 2
  CHECK(s[2] == Approx(0.001).epsilon(1e-4));      // emd
  CHECK(s[4] == Approx(0.002).epsilon(1e-3));      // chamfer, both directions
  CHECK(s[0] > 0);
}

TEST_CASE("dmcf evaluate: results for two models and the advection baseline", "[eval]") {
  const std::string cconv = model_file("cconv-tiny.model", R"(model:
  name: cconv
  dim: 2
  dt: 0.0025
  layer_channels: [8, 8, 3]
  kernel_size: [1, 4, 4]
  radius: 0.0225
)");
  const std::string out = tmp() / "evaluation";
  const auto [code, err] = run_dmcf("evaluate --model " + tiny_model() + " --model " + cconv +
                                    " --baseline advection --data " + floor_data() + " --label dmcf --label cconv --out " + out);
  INFO(err);
  REQUIRE(code == 0);
  std::ifstream in(out + "/results.json");
  const auto j = nlohmann::json::parse(in);
  for (const char* label : {"dmcf", "cconv", "advection"}) {
    INFO(label);
    REQUIRE(j["models"].contains(label));
    for (const auto& name : dmcf::eval::metric_names()) {
      INFO(name);
      CHECK(j["models"][label][name].is_number());
    }
    CHECK(j["models"][label]["trajectories"].size() == 3);
    CHECK(fs::exists(out + "/" + label + "/rollout.h5"));
  }
  CHECK(j["evaluation"]["emd"]["exact"] == true);
  std::ifstream md(out + "/results.md");
  std::string line;
  int rows = 0;
  while (std::getline(md, line)) rows += line.rfind("| dmcf |", 0) == 0 || line.rfind("| cconv |", 0) == 0 || line.rfind("| advection |", 0) == 0;
  CHECK(rows == 3);
  std::ifstream csv(out + "/metrics.csv");
  std::getline(csv, line);
  CHECK(line.rfind("model,trajectory,frame,mean_distance,mse,emd,sinkhorn", 0) == 0);
  int lines = 0;
  while (std::getline(csv, line)) ++lines;
  CHECK(lines == 3 * (11 + 12 + 13));  // per model: every frame of the three trajectories (12..14 frames, start 1)
  std::ifstream png(out + "/metrics.png", std::ios::binary);
  char magic[8] = {};
  png.read(magic, 8);
  CHECK(std::string(magic + 1, 3) == "PNG");
}

TEST_CASE("dmcf rollout/evaluate: bad inputs exit non-zero, name the problem and leave no output", "[eval]") {
  const std::string other_dt = write_data("dt005", {ballistic({{0, 0, 0, 0}, {0.005f, 0, 0, 0}}, {0, 0}, 5, true)}, 0.005);
  const std::string out = tmp() / "never";
  const std::string m = tiny_model(), d = floor_data();
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--model " + tmp() / "missing.model" + " --data " + d, "missing.model"},
      {"--model " + tmp() / "stderr.txt" + " --data " + d, "stderr.txt"},
      {"--model " + m + " --data " + d + " --split valid", "no split 'valid'"},
      {"--model " + m + " --data " + tmp() / "nodata", "nodata"},
      {"--model " + m + " --data " + d + " --trajectories 0,7", "--trajectories: index 7"},
      {"--model " + m + " --data " + d + " --trajectories 0,x", "--trajectories"},
      {"--model " + m + " --data " + d + " --steps 0", "--steps"},
      {"--model " + m + " --data " + d + " --gravity 1", "--gravity"},
  };
  // Every case for rollout; evaluate shares the parsing and loading, so a few of them (process starts are slow).
  for (const char* command : {"rollout", "evaluate"})
    for (std::size_t k = 0; k < cases.size(); ++k) {
      const auto& [args, message] = cases[k];
      if (command == std::string("evaluate") && k % 2) continue;
      const auto [code, err] = run_dmcf(std::string(command) + " " + args + " --out " + out);
      INFO(command << " " << args << "\n" << err);
      CHECK(code != 0);
      CHECK_THAT(err, Catch::Contains(message));
      CHECK_FALSE(fs::exists(out));
    }
  // Data whose frames are another time step apart than the model steps: a warning, not an error.
  {
    const auto [code, err] = run_dmcf("rollout --model " + m + " --data " + other_dt + " --out " + out);
    CHECK(code == 0);
    CHECK_THAT(err, Catch::StartsWith("warning: tiny.model steps dt = 0.0025") && Catch::Contains("0.005"));
    fs::remove_all(out);
  }
  // Evaluation needs ground truth for every frame.
  const auto [code, err] = run_dmcf("evaluate --model " + m + " --data " + d + " --steps 50 --out " + out);
  CHECK(code != 0);
  CHECK_THAT(err, Catch::Contains("--steps 50"));
  CHECK_FALSE(fs::exists(out));
}
