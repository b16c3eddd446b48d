// The CUDA kernels of the dmcf operators against the CPU kernels (float64 unless said): cconv forward and both
// gradients for every mapping x interpolation x align_corners x normalize x importance, ascc with its zero column
// sum, kernel axes of size 1, double backward, radius_search rows, query_points and autograd through the CUDA
// kernels. Needs only the operator library (tests/kernels/cuda/standalone builds it without the framework). Without a
// CUDA device each case warns and returns.
#include <ATen/ATen.h>
#include <catch2/catch.hpp>
#include <torch/autograd.h>
#include <torch/torch.h>

#include <array>
#include <string>
#include <vector>

#include "kernels/cuda/cuda_test_util.h"
#include "dmcf/ops.h"
#include "kernels/kernels_test_util.h"

namespace {

using dmcf::test::rel_err;

using dmcf::test::gpu;

// A cconv problem: inputs, outputs, their neighbour list (CPU search, int32 index) and the optional scales.
struct Problem {
  at::Tensor filters, out_pos, extents, offset, inp_pos, features, inp_importance, index, importance, splits, grad;
};

Problem make_problem(int64_t ni, int64_t no, std::array<int64_t, 3> dhw, int64_t cin, int64_t cout, double radius,
                     bool importance, dmcf::test::Rng& rng, int dims = 3) {
  const auto f64 = dmcf::test::f64();
  Problem p;
  p.filters = at::randn({dhw[0], dhw[1], dhw[2], cin, cout}, f64);
  p.inp_pos = dmcf::test::random_points(ni, dims);
  p.out_pos = dmcf::test::random_points(no, dims);
  p.extents = dmcf::test::make_extents(rng.pick(4), no, 2 * radius, 0.3 * radius);
  p.offset = 0.3 * at::randn({3}, f64);
  p.features = at::randn({ni, cin}, f64);
  const auto nb = dmcf::ops::radius_search(p.inp_pos, p.out_pos, radius, false, true);
  p.index = nb.index;
  p.splits = nb.row_splits;
  p.inp_importance = importance ? at::rand({ni}, f64) + 0.5 : at::empty({0}, f64);
  p.importance = importance ? at::rand({p.index.size(0)}, f64) : at::empty({0}, f64);
  p.grad = at::randn({no, cout}, f64);
  return p;
}

struct Settings {
  bool align_corners;
  std::string mapping;
  bool normalize;
  std::string interpolation;
};

at::Tensor cconv_on(const Problem& p, const Settings& s, bool cuda) {
  const auto d = [&](const at::Tensor& t) { return cuda ? gpu(t) : t; };
  return dmcf::ops::cconv(d(p.filters), d(p.out_pos), d(p.extents), d(p.offset), d(p.inp_pos), d(p.features),
                          d(p.inp_importance), d(p.index), d(p.importance), d(p.splits), s.align_corners, s.mapping,
                          s.normalize, s.interpolation);
}

std::tuple<at::Tensor, at::Tensor> cconv_backward_on(const Problem& p, const Settings& s, bool cuda) {
  const auto d = [&](const at::Tensor& t) { return cuda ? gpu(t) : t; };
  return dmcf::ops::cconv_backward(d(p.grad), d(p.filters), d(p.out_pos), d(p.extents), d(p.offset), d(p.inp_pos),
                                   d(p.features), d(p.inp_importance), d(p.index), d(p.importance), d(p.splits),
                                   s.align_corners, s.mapping, s.normalize, s.interpolation, true, true);
}

void compare_cconv(const Problem& p, const Settings& s, double tol) {
  INFO("mapping " << s.mapping << ", interpolation " << s.interpolation << ", align_corners " << s.align_corners
                  << ", normalize " << s.normalize << ", importance " << (p.importance.numel() > 0));
  const at::Tensor want = cconv_on(p, s, false), got = cconv_on(p, s, true);
  REQUIRE(got.is_cuda());
  DMCF_CHECK_CLOSE(got.cpu(), want, tol);
  const auto [want_f, want_w] = cconv_backward_on(p, s, false);
  const auto [got_f, got_w] = cconv_backward_on(p, s, true);
  DMCF_CHECK_CLOSE(got_f.cpu(), want_f, tol);
  DMCF_CHECK_CLOSE(got_w.cpu(), want_w, tol);
}

// Neighbours of a point set among itself, self excluded, with the peak window (the ASCC's settings).
struct SelfNeighbors {
  at::Tensor index, splits, importance;
};
SelfNeighbors self_neighbors(const at::Tensor& pos, double radius) {
  const auto nb = dmcf::ops::radius_search(pos, pos, radius, true, true);
  const at::Tensor q = nb.distances / (radius * radius);
  return {nb.index, nb.row_splits, 1 - 2 * at::sqrt(q) + q};
}

at::Tensor antisymmetric(const at::Tensor& half) { return at::cat({-at::flip(half, {0, 1, 2}), half}, 1); }

// ascc forward and both gradients on the GPU against the CPU; returns the GPU's output (on the CPU).
at::Tensor compare_ascc(const at::Tensor& filters, const at::Tensor& pos, const at::Tensor& extents,
                        const at::Tensor& feats, const SelfNeighbors& nb, const at::Tensor& grad, bool align,
                        const std::string& mapping, const std::string& interpolation, double tol) {
  const auto run = [&](bool cuda) {
    const auto d = [&](const at::Tensor& t) { return cuda ? gpu(t) : t; };
    const at::Tensor out = dmcf::ops::ascc(d(filters), d(pos), d(extents), d(feats), d(nb.index), d(nb.importance),
                                           d(nb.splits), align, mapping, interpolation);
    const auto [gf, gw] = dmcf::ops::ascc_backward(d(grad), d(filters), d(pos), d(extents), d(feats), d(nb.index),
                                                   d(nb.importance), d(nb.splits), align, mapping, interpolation, true,
                                                   true);
    return std::make_tuple(out.cpu(), gf.cpu(), gw.cpu());
  };
  const auto [out_cpu, gf_cpu, gw_cpu] = run(false);
  const auto [out_gpu, gf_gpu, gw_gpu] = run(true);
  DMCF_CHECK_CLOSE(out_gpu, out_cpu, tol);
  DMCF_CHECK_CLOSE(gf_gpu, gf_cpu, tol);
  DMCF_CHECK_CLOSE(gw_gpu, gw_cpu, tol);
  return out_gpu;
}

}  // namespace

TEST_CASE("cuda cconv: forward and gradients equal the CPU for every mapping, interpolation and scale", "[cuda]") {
  DMCF_REQUIRE_CUDA();
  at::manual_seed(1);
  dmcf::test::Rng rng(1);
  for (const bool importance : {false, true}) {
    const Problem p = make_problem(180, 140, {3, 4, 5}, 5, 6, 0.3, importance, rng);
    for (const auto& mapping : dmcf::test::all_mappings())
      for (const auto& interpolation : dmcf::test::all_interpolations())
        for (const bool align : {false, true})
          for (const bool normalize : {false, true}) compare_cconv(p, {align, mapping, normalize, interpolation}, 1e-9);
  }
}

TEST_CASE("cuda cconv: 2D data, int64 indices, empty rows and several im2col chunks", "[cuda]") {
  DMCF_REQUIRE_CUDA();
  at::manual_seed(2);
  dmcf::test::Rng rng(2);
  const Settings dmcf_settings{true, "ball_to_cube_volume_preserving", false, "linear"};
  SECTION("2D, kernel [1, 8, 8]") {
    const Problem p = make_problem(400, 300, {1, 8, 8}, 8, 7, 0.08, true, rng, 2);
    compare_cconv(p, dmcf_settings, 1e-9);
  }
  SECTION("int64 neighbour index") {
    Problem p = make_problem(150, 120, {4, 4, 4}, 3, 4, 0.3, false, rng);
    p.index = p.index.to(at::kLong);
    compare_cconv(p, dmcf_settings, 1e-9);
  }
  SECTION("rows without neighbours and no edges at all") {
    Problem p = make_problem(50, 80, {3, 3, 3}, 3, 2, 0.05, false, rng);  // most rows are empty
    compare_cconv(p, dmcf_settings, 1e-9);
    p.index = at::empty({0}, at::TensorOptions().dtype(at::kInt));
    p.splits = at::zeros({81}, dmcf::test::i64());
    const at::Tensor out = cconv_on(p, dmcf_settings, true);
    CHECK(out.abs().max().item<double>() == 0);
  }
  SECTION("im2col wider than one chunk: 216 cells x 80 channels, 2500 rows") {
    const Problem p = make_problem(600, 2500, {6, 6, 6}, 80, 3, 0.12, true, rng);
    compare_cconv(p, dmcf_settings, 1e-9);
  }
}

TEST_CASE("cuda cconv: float32 on the reference workload shape agrees with float64 CPU", "[cuda]") {
  DMCF_REQUIRE_CUDA();
  at::manual_seed(3);
  dmcf::test::Rng rng(3);
  const Problem p = make_problem(3000, 3000, {1, 8, 8}, 32, 32, 0.03, true, rng, 2);
  const Settings s{true, "ball_to_cube_volume_preserving", false, "linear"};
  Problem f = p;
  for (at::Tensor* t : {&f.filters, &f.out_pos, &f.extents, &f.offset, &f.inp_pos, &f.features, &f.inp_importance,
                        &f.importance, &f.grad})
    *t = t->to(at::kFloat);
  DMCF_CHECK_CLOSE(cconv_on(f, s, true).cpu(), cconv_on(p, s, false), 1e-4);
}

TEST_CASE("cuda cconv: autograd runs the CUDA backward", "[cuda]") {
  DMCF_REQUIRE_CUDA();
  at::manual_seed(4);
  dmcf::test::Rng rng(4);
  const Problem p = make_problem(120, 100, {3, 3, 3}, 4, 5, 0.3, true, rng);
  const Settings s{false, "ball_to_cube_radial", true, "linear_border"};
  const auto grads = [&](bool cuda) {
    const auto d = [&](const at::Tensor& t) { return cuda ? gpu(t) : t; };
    const at::Tensor w = d(p.filters).detach().requires_grad_(true), f = d(p.features).detach().requires_grad_(true);
    const at::Tensor out = dmcf::ops::cconv(w, d(p.out_pos), d(p.extents), d(p.offset), d(p.inp_pos), f,
                                            d(p.inp_importance), d(p.index), d(p.importance), d(p.splits),
                                            s.align_corners, s.mapping, s.normalize, s.interpolation);
    (out * d(p.grad)).sum().backward();
    return std::make_pair(w.grad().cpu(), f.grad().cpu());
  };
  const auto [w_cpu, f_cpu] = grads(false);
  const auto [w_gpu, f_gpu] = grads(true);
  DMCF_CHECK_CLOSE(w_gpu, w_cpu, 1e-9);
  DMCF_CHECK_CLOSE(f_gpu, f_cpu, 1e-9);
}

TEST_CASE("cuda cconv: inputs on different devices are refused naming the argument", "[cuda]") {
  DMCF_REQUIRE_CUDA();
  dmcf::test::Rng rng(5);
  const Problem p = make_problem(20, 20, {2, 2, 2}, 2, 2, 0.5, false, rng);
  CHECK_THROWS_WITH(dmcf::ops::cconv(gpu(p.filters), p.out_pos, gpu(p.extents), gpu(p.offset), gpu(p.inp_pos),
                                     gpu(p.features), gpu(p.inp_importance), gpu(p.index), gpu(p.importance),
                                     gpu(p.splits)),
                    Catch::Contains("out_positions") && Catch::Contains("device"));
}

TEST_CASE("cuda ascc: forward and gradients equal the CPU, and the outputs sum to zero", "[cuda]") {
  DMCF_REQUIRE_CUDA();
  at::manual_seed(6);
  const double radius = 0.15;
  for (const int dims : {2, 3}) {
    const at::Tensor pos = dmcf::test::random_points(300, dims);
    const SelfNeighbors nb = self_neighbors(pos, radius);
    const std::array<int64_t, 3> dhw = dims == 2 ? std::array<int64_t, 3>{1, 8, 8} : std::array<int64_t, 3>{4, 4, 4};
    const at::Tensor filters = antisymmetric(at::randn({dhw[0], dhw[1] / 2, dhw[2], 6, 3}, dmcf::test::f64()));
    const at::Tensor feats = at::randn({300, 6}, dmcf::test::f64());
    const at::Tensor extents = at::full({1, 1}, 2 * radius, dmcf::test::f64());
    const at::Tensor grad = at::randn({300, 3}, dmcf::test::f64());
    for (const auto& mapping : dmcf::test::all_mappings())
      for (const auto& interpolation : dmcf::test::all_interpolations())
        for (const bool align : {false, true}) {
          INFO("dims " << dims << ", mapping " << mapping << ", interpolation " << interpolation << ", align_corners "
                       << align);
          const at::Tensor out_gpu =
              compare_ascc(filters, pos, extents, feats, nb, grad, align, mapping, interpolation, 1e-9);
          if (align && interpolation != "nearest_neighbor") {  // a point-symmetric grid: antisymmetric pairs
            const double total = out_gpu.sum(0).abs().max().item<double>();
            const double scale = out_gpu.abs().sum().item<double>();
            INFO("|column sum| " << total << ", sum |out| " << scale);
            CHECK(scale > 0);
            CHECK(total <= 1e-12 * scale);
          }
        }
  }
}

TEST_CASE("cuda cconv and ascc: kernel axes of size 1 on 3D data equal the CPU in every mode", "[cuda]") {
  // On an axis of size 1 linear_border without aligned corners weighs cell 0 by max(0, 1 - |u + offset|) (the
  // CPU's against the naive reference: tests/kernels/test_size_one_axes.cpp); every mode must agree here.
  DMCF_REQUIRE_CUDA();
  at::manual_seed(9);
  dmcf::test::Rng rng(9);
  for (const std::array<int64_t, 3> dhw : {std::array<int64_t, 3>{1, 8, 8}, {4, 1, 4}, {4, 4, 1}, {1, 1, 8}}) {
    INFO("kernel [" << dhw[0] << "," << dhw[1] << "," << dhw[2] << "]");
    const Problem p = make_problem(120, 100, dhw, 3, 4, 0.3, true, rng);
    const at::Tensor pos = dmcf::test::random_points(150, 3);
    const SelfNeighbors nb = self_neighbors(pos, 0.25);
    const at::Tensor filters = at::randn({dhw[0], dhw[1], dhw[2], 3, 2}, dmcf::test::f64());
    const at::Tensor feats = at::randn({150, 3}, dmcf::test::f64());
    const at::Tensor extents = at::full({1, 1}, 0.5, dmcf::test::f64());
    const at::Tensor grad = at::randn({150, 2}, dmcf::test::f64());
    for (const auto& mapping : dmcf::test::all_mappings())
      for (const auto& interpolation : dmcf::test::all_interpolations())
        for (const bool align : {false, true}) {
          compare_cconv(p, {align, mapping, rng.coin(), interpolation}, 1e-9);
          INFO("ascc, mapping " << mapping << ", interpolation " << interpolation << ", align_corners " << align);
          compare_ascc(filters, pos, extents, feats, nb, grad, align, mapping, interpolation, 1e-9);
        }
  }
}

TEST_CASE("cuda cconv and ascc: double backward equals the CPU's", "[cuda]") {
  // The gradients of M = <dW, S_w> + <df, S_f>, with (dW, df) the gradients of <out, G>, w.r.t. W, f and G.
  DMCF_REQUIRE_CUDA();
  at::manual_seed(10);
  dmcf::test::Rng rng(10);
  const Problem p = make_problem(100, 80, {3, 3, 3}, 3, 4, 0.3, true, rng);
  const at::Tensor pos = dmcf::test::random_points(120, 3);
  const SelfNeighbors nb = self_neighbors(pos, 0.25);
  const at::Tensor ascc_features = at::randn({120, 3}, dmcf::test::f64());
  const at::Tensor ascc_grad = at::randn({120, 4}, dmcf::test::f64());
  const at::Tensor ext = at::full({1, 1}, 0.5, dmcf::test::f64());
  const at::Tensor S_w = at::randn(p.filters.sizes(), dmcf::test::f64());
  const at::Tensor S_f = at::randn(p.features.sizes(), dmcf::test::f64()), S_a = at::randn({120, 3}, dmcf::test::f64());
  const Settings s{false, "ball_to_cube_volume_preserving", true, "linear_border"};
  const auto second = [&](bool cuda, bool ascc) {
    const auto d = [&](const at::Tensor& t) { return cuda ? gpu(t) : t; };
    const at::Tensor w = d(p.filters).detach().requires_grad_(true);
    const at::Tensor f = d(ascc ? ascc_features : p.features).detach().requires_grad_(true);
    const at::Tensor G = d(ascc ? ascc_grad : p.grad).detach().requires_grad_(true);
    const at::Tensor out =
        ascc ? dmcf::ops::ascc(w, d(pos), d(ext), f, d(nb.index), d(nb.importance), d(nb.splits), true,
                               "ball_to_cube_volume_preserving", "linear")
             : dmcf::ops::cconv(w, d(p.out_pos), d(p.extents), d(p.offset), d(p.inp_pos), f, d(p.inp_importance),
                                d(p.index), d(p.importance), d(p.splits), s.align_corners, s.mapping, s.normalize,
                                s.interpolation);
    const auto first = torch::autograd::grad({out}, {w, f}, {G}, true, true);
    const at::Tensor M = (first[0] * d(S_w)).sum() + (first[1] * d(ascc ? S_a : S_f)).sum();
    const auto r = torch::autograd::grad({M}, {w, f, G});
    return std::vector<at::Tensor>{r[0].cpu(), r[1].cpu(), r[2].cpu()};
  };
  for (const bool ascc : {false, true}) {
    INFO((ascc ? "ascc" : "cconv"));
    const auto want = second(false, ascc), got = second(true, ascc);
    for (int i = 0; i < 3; ++i) DMCF_CHECK_CLOSE(got[i], want[i], 1e-9);
  }
}

TEST_CASE("cuda radius_search: rows, order and distances equal the CPU's", "[cuda]") {
  DMCF_REQUIRE_CUDA();
  at::manual_seed(7);
  const auto compare = [](const at::Tensor& points, const at::Tensor& queries, double radius, bool ignore,
                          bool distances) {
    INFO("points " << points.size(0) << ", queries " << queries.size(0) << ", radius " << radius << ", ignore "
                   << ignore << ", distances " << distances << ", dtype " << points.scalar_type());
    const auto want = dmcf::ops::radius_search(points, queries, radius, ignore, distances);
    const auto got = dmcf::ops::radius_search(gpu(points), gpu(queries), radius, ignore, distances);
    REQUIRE(got.index.is_cuda());
    CHECK(got.index.scalar_type() == at::kInt);
    CHECK(at::equal(got.row_splits.cpu(), want.row_splits));
    CHECK(at::equal(got.index.cpu(), want.index));
    REQUIRE(got.distances.sizes() == want.distances.sizes());
    if (want.distances.numel()) {
      const double tol = points.scalar_type() == at::kFloat ? 1e-6 : 1e-14;
      CHECK(rel_err(got.distances.cpu(), want.distances) <= tol);
    }
  };
  for (const auto dtype : {at::kFloat, at::kDouble})
    for (const int dims : {2, 3}) {
      const at::Tensor pts = dmcf::test::random_points(3000, dims).to(dtype);
      const at::Tensor qs = dmcf::test::random_points(700, dims).to(dtype);
      for (const bool ignore : {false, true})
        for (const bool distances : {false, true}) {
          compare(pts, pts, 0.03, ignore, distances);
          compare(pts, qs, 0.05, ignore, distances);
        }
    }
  SECTION("a sparse cloud whose radius-sized grid would be too large") {
    const at::Tensor pts = at::rand({500, 3}, dmcf::test::f64()) * 1000;
    compare(pts, pts, 60.0, true, true);
  }
  SECTION("queries outside the points' bounding box, and empty sets") {
    const at::Tensor pts = dmcf::test::random_points(200, 3);
    compare(pts, pts * 3 - 1, 0.2, false, true);
    compare(pts, at::empty({0, 3}, dmcf::test::f64()), 0.2, false, true);
    compare(at::empty({0, 3}, dmcf::test::f64()), pts, 0.2, false, true);
  }
}

TEST_CASE("cuda query_points: the same lattice points in the same order", "[cuda]") {
  DMCF_REQUIRE_CUDA();
  at::manual_seed(8);
  for (const auto dtype : {at::kFloat, at::kDouble})
    for (const int dims : {2, 3})
      for (const int64_t stride : {1, 2, 4}) {
        const at::Tensor pos = (dmcf::test::random_points(2000, dims) * 0.8 + 0.1).to(dtype);
        const std::vector<double> voxel = dims == 2 ? std::vector<double>{0.01, 0.01, 0} : std::vector<double>{0.02, 0.02, 0.02};
        INFO("dtype " << dtype << ", dims " << dims << ", stride " << stride);
        const at::Tensor want = dmcf::ops::query_points(pos, voxel, stride);
        const at::Tensor got = dmcf::ops::query_points(gpu(pos), voxel, stride);
        REQUIRE(got.is_cuda());
        REQUIRE(got.sizes() == want.sizes());
        CHECK(rel_err(got.cpu(), want) <= (dtype == at::kFloat ? 1e-7 : 1e-15));
      }
  CHECK(dmcf::ops::query_points(gpu(at::empty({0, 3})), {0.1, 0.1, 0.1}, 2).size(0) == 0);
}
