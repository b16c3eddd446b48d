// Gradients of cconv and ascc w.r.t. features and filters: against central finite differences (float64)
// and against ordinary autograd through the naive reference (float32); second derivatives (the gradients of
// a loss of the gradients) against finite differences.
#include <ATen/ATen.h>
#include <ATen/core/grad_mode.h>
#include <catch2/catch.hpp>
#include <torch/autograd.h>

#include <functional>
#include <sstream>

#include "kernels_test_util.h"

using namespace dmcf::test;
namespace naive = dmcf::naive;

namespace {

// One operator evaluation as a function of (filters, features); everything else fixed.
using Fn = std::function<at::Tensor(const at::Tensor& filters, const at::Tensor& features)>;

struct Problem {
  at::Tensor filters, features;
  Fn op, reference;
  std::string name;
};

struct Geometry {
  at::Tensor out, inp, extents, offset, inp_imp, nb_imp, index, row_splits;
};

// Random cconv geometry (tie-free for nearest neighbour) in dtype T.
Geometry make_geometry(std::array<int64_t, 3> kernel, at::ScalarType T, const std::string& mapping,
                       const std::string& interp, bool align, bool importances, bool same_points, int64_t Ni,
                       int64_t No) {
  const int dims = kernel[0] == 1 ? 2 : 3;
  Geometry g;
  g.inp = random_points(Ni, dims).to(T);
  g.out = same_points ? g.inp : random_points(No, dims).to(T);
  No = g.out.size(0);
  g.extents = make_extents(3, No, 0.5, 0.1).to(T);
  g.offset = (align ? at::zeros({3}, f64()) : 0.5 * (at::rand({3}, f64()) - 0.5)).to(T);
  EdgeList e = brute_force_neighbors(g.inp, g.out, 0.33, same_points);
  const at::Tensor rel = g.inp.to(at::kDouble).index_select(0, e.index) - g.out.to(at::kDouble).index_select(0, e.rows);
  const at::Tensor ext = naive::expand_extents(g.extents.to(at::kDouble), No).index_select(0, e.rows);
  e = filter_edges(e, well_conditioned_edges(rel, ext, kernel, align, g.offset, mapping, interp), No);
  g.index = e.index.to(at::kInt);
  g.row_splits = e.row_splits;
  g.inp_imp = importances ? (0.5 + at::rand({Ni}, f64())).to(T) : empty_importance(T);
  g.nb_imp = importances ? (0.5 + at::rand({e.index.size(0)}, f64())).to(T) : empty_importance(T);
  return g;
}

Problem cconv_problem(std::array<int64_t, 3> kernel, at::ScalarType T, const std::string& mapping,
                      const std::string& interp, bool align, bool normalize, bool importances) {
  const int64_t Ni = 24, No = 16, Cin = 2, Cout = 2;
  Geometry g = make_geometry(kernel, T, mapping, interp, align, importances, false, Ni, No);
  Problem p;
  p.filters = at::randn({kernel[0], kernel[1], kernel[2], Cin, Cout}, f64()).to(T);
  p.features = at::randn({Ni, Cin}, f64()).to(T);
  p.op = [=](const at::Tensor& w, const at::Tensor& f) {
    return dmcf::ops::cconv(w, g.out, g.extents, g.offset, g.inp, f, g.inp_imp, g.index, g.nb_imp, g.row_splits,
                            align, mapping, normalize, interp);
  };
  p.reference = [=](const at::Tensor& w, const at::Tensor& f) {
    return naive::naive_cconv(w, g.out, g.extents, g.offset, g.inp, f, g.inp_imp, g.index, g.nb_imp, g.row_splits,
                              align, mapping, normalize, interp);
  };
  std::ostringstream s;
  s << "cconv kernel [" << kernel[0] << "," << kernel[1] << "," << kernel[2] << "] " << mapping << " " << interp
    << " align_corners=" << align << " normalize=" << normalize << " importances=" << importances;
  p.name = s.str();
  return p;
}

Problem ascc_problem(std::array<int64_t, 3> kernel, at::ScalarType T, const std::string& mapping,
                     const std::string& interp, bool align, bool importance) {
  const int64_t N = 24, Cin = 2, Cout = 2;
  Geometry g = make_geometry(kernel, T, mapping, interp, align, importance, true, N, N);
  Problem p;
  p.filters = at::randn({kernel[0], kernel[1], kernel[2], Cin, Cout}, f64()).to(T);
  p.features = at::randn({N, Cin}, f64()).to(T);
  p.op = [=](const at::Tensor& w, const at::Tensor& f) {
    return dmcf::ops::ascc(w, g.inp, g.extents, f, g.index, g.nb_imp, g.row_splits, align, mapping, interp);
  };
  p.reference = [=](const at::Tensor& w, const at::Tensor& f) {
    return naive::naive_ascc(w, g.inp, g.extents, f, g.index, g.nb_imp, g.row_splits, align, mapping, interp);
  };
  std::ostringstream s;
  s << "ascc kernel [" << kernel[0] << "," << kernel[1] << "," << kernel[2] << "] " << mapping << " " << interp
    << " align_corners=" << align << " importance=" << importance;
  p.name = s.str();
  return p;
}

// Autograd gradients of L = sum(fn(filters, features) * R).
std::pair<at::Tensor, at::Tensor> autograd_grads(const Fn& fn, const at::Tensor& filters, const at::Tensor& features,
                                                 const at::Tensor& R) {
  const at::Tensor w = filters.detach().clone().requires_grad_(true);
  const at::Tensor f = features.detach().clone().requires_grad_(true);
  const at::Tensor out = fn(w, f);
  (out * R).sum().backward();
  REQUIRE(w.grad().defined());
  REQUIRE(f.grad().defined());
  return {w.grad(), f.grad()};
}

// Central finite differences of L in float64 (L is linear in each argument, so they are exact up to
// rounding for any step).
at::Tensor finite_differences(const std::function<double(const at::Tensor&)>& L, const at::Tensor& x, double eps) {
  at::Tensor g = at::zeros_like(x);
  at::Tensor xp = x.detach().clone().contiguous();
  double* px = xp.data_ptr<double>();
  double* pg = g.data_ptr<double>();
  for (int64_t k = 0; k < xp.numel(); ++k) {
    const double x0 = px[k];
    px[k] = x0 + eps;
    const double lp = L(xp);
    px[k] = x0 - eps;
    const double lm = L(xp);
    px[k] = x0;
    pg[k] = (lp - lm) / (2 * eps);
  }
  return g;
}

void check_against_finite_differences(const Problem& p) {
  INFO(p.name);
  const at::Tensor out0 = p.op(p.filters, p.features);
  const at::Tensor R = at::randn(out0.sizes(), f64());
  const auto [gw, gf] = autograd_grads(p.op, p.filters, p.features, R);
  at::NoGradGuard no_grad;
  const double eps = 1e-3;
  const at::Tensor fd_w = finite_differences(
      [&](const at::Tensor& w) { return (p.op(w, p.features) * R).sum().item<double>(); }, p.filters, eps);
  const at::Tensor fd_f = finite_differences(
      [&](const at::Tensor& f) { return (p.op(p.filters, f) * R).sum().item<double>(); }, p.features, eps);
  {
    INFO("d filters");
    DMCF_CHECK_CLOSE(gw, fd_w, 1e-8);
  }
  {
    INFO("d features");
    DMCF_CHECK_CLOSE(gf, fd_f, 1e-8);
  }
  CHECK(fd_w.abs().max().item<double>() > 0.0);
  CHECK(fd_f.abs().max().item<double>() > 0.0);
}

void check_against_naive_autograd(const Problem& p) {
  INFO(p.name);
  const at::Tensor R = at::randn(p.op(p.filters, p.features).sizes(), f64()).to(p.filters.scalar_type());
  const auto [gw, gf] = autograd_grads(p.op, p.filters, p.features, R);
  const auto [rw, rf] = autograd_grads(p.reference, p.filters, p.features, R);
  {
    INFO("d filters");
    DMCF_CHECK_CLOSE(gw, rw, 1e-5);
  }
  {
    INFO("d features");
    DMCF_CHECK_CLOSE(gf, rf, 1e-5);
  }
}

const std::vector<std::array<int64_t, 3>> kGradKernels = {{1, 4, 4}, {4, 4, 4}, {2, 3, 4}};

// A loss of the first gradients, as gradient penalties are: with (dW, df) the gradients of <op(W, f), G>,
// M(W, f, G) = <dW, S_w> + <df, S_f>. Evaluated from a first-order backward (create_graph as given: true
// leaves M differentiable).
struct GradientLoss {
  Fn op;
  at::Tensor S_w, S_f;

  at::Tensor operator()(const at::Tensor& w, const at::Tensor& f, const at::Tensor& G, bool create_graph) const {
    const at::Tensor out = op(w, f);
    const auto d = torch::autograd::grad({out}, {w, f}, {G}, /*retain_graph=*/true, create_graph);
    return (d[0] * S_w).sum() + (d[1] * S_f).sum();
  }
};

// dM/dW, dM/df and dM/dG by double backward against central finite differences of M (M is linear in each
// argument alone, so the differences are exact up to rounding).
void check_double_backward(const Problem& p) {
  INFO(p.name);
  const at::Tensor G0 = at::randn(p.op(p.filters, p.features).sizes(), f64());
  const GradientLoss M{p.op, at::randn(p.filters.sizes(), f64()), at::randn(p.features.sizes(), f64())};
  const at::Tensor w = p.filters.detach().clone().requires_grad_(true);
  const at::Tensor f = p.features.detach().clone().requires_grad_(true);
  const at::Tensor G = G0.clone().requires_grad_(true);
  const auto got = torch::autograd::grad({M(w, f, G, true)}, {w, f, G});
  const auto value = [&](const at::Tensor& wv, const at::Tensor& fv, const at::Tensor& Gv) {
    return M(wv.detach().requires_grad_(true), fv.detach().requires_grad_(true), Gv, false).item<double>();
  };
  const double eps = 1e-3;
  const at::Tensor want[3] = {
      finite_differences([&](const at::Tensor& x) { return value(x, p.features, G0); }, p.filters, eps),
      finite_differences([&](const at::Tensor& x) { return value(p.filters, x, G0); }, p.features, eps),
      finite_differences([&](const at::Tensor& x) { return value(p.filters, p.features, x); }, G0, eps)};
  const char* names[3] = {"d filters", "d features", "d output gradient"};
  for (int i = 0; i < 3; ++i) {
    INFO(names[i]);
    REQUIRE(got[i].defined());
    DMCF_CHECK_CLOSE(got[i], want[i], 1e-8);
    CHECK(want[i].abs().max().item<double>() > 0.0);
  }
}

}  // namespace

TEST_CASE("cconv gradients match finite differences in float64", "[ops]") {
  at::manual_seed(31);
  Rng rng(31);
  for (const auto& kernel : kGradKernels)
    for (const auto& mapping : all_mappings())
      for (const auto& interp : all_interpolations()) {
        const bool align = rng.coin();
        check_against_finite_differences(
            cconv_problem(kernel, at::kDouble, mapping, interp, align, rng.coin(), rng.coin()));
      }
  // normalize with importances, both corner conventions
  for (bool align : {false, true})
    check_against_finite_differences(
        cconv_problem({3, 3, 3}, at::kDouble, "ball_to_cube_volume_preserving", "linear", align, true, true));
}

TEST_CASE("cconv gradients match naive autograd in float32", "[ops]") {
  at::manual_seed(32);
  Rng rng(32);
  for (const auto& kernel : kGradKernels)
    for (const auto& mapping : all_mappings())
      for (const auto& interp : all_interpolations())
        for (bool normalize : {false, true}) {
          const bool align = rng.coin();
          check_against_naive_autograd(cconv_problem(kernel, at::kFloat, mapping, interp, align, normalize, rng.coin()));
        }
}

TEST_CASE("cconv gradient w.r.t. one argument only", "[ops]") {
  at::manual_seed(33);
  const Problem p = cconv_problem({4, 4, 4}, at::kFloat, "ball_to_cube_radial", "linear", true, false, true);
  const at::Tensor R = at::randn(p.op(p.filters, p.features).sizes());
  const auto [rw, rf] = autograd_grads(p.reference, p.filters, p.features, R);
  SECTION("filters only") {
    const at::Tensor w = p.filters.clone().requires_grad_(true);
    (p.op(w, p.features) * R).sum().backward();
    REQUIRE(w.grad().defined());
    DMCF_CHECK_CLOSE(w.grad(), rw, 1e-5);
  }
  SECTION("features only") {
    const at::Tensor f = p.features.clone().requires_grad_(true);
    (p.op(p.filters, f) * R).sum().backward();
    REQUIRE(f.grad().defined());
    DMCF_CHECK_CLOSE(f.grad(), rf, 1e-5);
  }
}

TEST_CASE("ascc gradients match finite differences in float64", "[ops]") {
  at::manual_seed(41);
  Rng rng(41);
  for (const auto& kernel : kGradKernels)
    for (const auto& mapping : all_mappings())
      for (const auto& interp : all_interpolations())
        check_against_finite_differences(ascc_problem(kernel, at::kDouble, mapping, interp, rng.coin(), rng.coin()));
}

TEST_CASE("ascc gradients match naive autograd in float32", "[ops]") {
  at::manual_seed(42);
  Rng rng(42);
  for (const auto& kernel : kGradKernels)
    for (const auto& mapping : all_mappings())
      for (const auto& interp : all_interpolations())
        check_against_naive_autograd(ascc_problem(kernel, at::kFloat, mapping, interp, rng.coin(), rng.coin()));
}

TEST_CASE("cconv and ascc backward with no edges give zero gradients", "[ops]") {
  const at::Tensor w = at::randn({2, 2, 2, 3, 4}).requires_grad_(true);
  const at::Tensor f = at::randn({5, 3}).requires_grad_(true);
  const at::Tensor pos = at::rand({5, 3});
  const at::Tensor idx0 = at::zeros({0}, at::TensorOptions().dtype(at::kInt));
  const at::Tensor rs = at::zeros({6}, i64());
  SECTION("cconv") {
    const at::Tensor out = dmcf::ops::cconv(w, pos, at::full({1, 1}, 0.5), at::zeros({3}), pos, f,
                                            empty_importance(), idx0, empty_importance(), rs, true,
                                            "ball_to_cube_volume_preserving", false, "linear");
    out.sum().backward();
  }
  SECTION("ascc") {
    const at::Tensor out = dmcf::ops::ascc(w, pos, at::full({1, 1}, 0.5), f, idx0, empty_importance(), rs, true,
                                           "ball_to_cube_volume_preserving", "linear");
    out.sum().backward();
  }
  REQUIRE(w.grad().defined());
  REQUIRE(f.grad().defined());
  CHECK(w.grad().sizes() == w.sizes());
  CHECK(f.grad().sizes() == f.sizes());
  CHECK(w.grad().abs().max().item<float>() == 0.0f);
  CHECK(f.grad().abs().max().item<float>() == 0.0f);
}

TEST_CASE("cconv double backward matches finite differences in float64", "[ops]") {
  at::manual_seed(51);
  check_double_backward(cconv_problem({2, 3, 4}, at::kDouble, "ball_to_cube_volume_preserving", "linear", false, true,
                                      true));
  check_double_backward(cconv_problem({1, 4, 4}, at::kDouble, "ball_to_cube_radial", "linear_border", false, false,
                                      false));
  check_double_backward(cconv_problem({3, 3, 3}, at::kDouble, "identity", "nearest_neighbor", true, false, true));
  {  // corners computed once by conv_corners and given to cconv
    Problem p;
    const at::Tensor inp = random_points(24, 3), out = random_points(16, 3);
    const EdgeList e = brute_force_neighbors(inp, out, 0.33, false);
    const at::Tensor ext = at::full({1, 1}, 0.5, f64()), off = at::zeros({3}, f64());
    const at::Tensor none = empty_importance(at::kDouble);
    const dmcf::ops::Corners corners = dmcf::ops::conv_corners(
        {3, 3, 3}, out, ext, off, inp, none, e.index, none, e.row_splits, true, "ball_to_cube_radial", true, "linear");
    p.filters = at::randn({3, 3, 3, 2, 2}, f64());
    p.features = at::randn({24, 2}, f64());
    p.op = [=](const at::Tensor& w, const at::Tensor& f) {
      return dmcf::ops::cconv(w, out, ext, off, inp, f, none, e.index, none, e.row_splits, true,
                              "ball_to_cube_radial", true, "linear", corners);
    };
    p.name = "cconv kernel [3,3,3] ball_to_cube_radial linear align_corners=1 normalize=1, corners given";
    check_double_backward(p);
  }
}

TEST_CASE("ascc double backward matches finite differences in float64", "[ops]") {
  at::manual_seed(53);
  check_double_backward(ascc_problem({1, 4, 4}, at::kDouble, "ball_to_cube_volume_preserving", "linear", true, true));
  check_double_backward(ascc_problem({2, 3, 4}, at::kDouble, "identity", "linear_border", false, false));
}

TEST_CASE("cconv and ascc double backward from one argument: only the terms that depend on it", "[ops]") {
  // Filters constant: df = A(W)^T G does not depend on f, so the second derivative of <df, S> w.r.t. f is zero
  // and w.r.t. G is A(W) S = op(W, S).
  at::manual_seed(54);
  for (const Problem& p : {cconv_problem({2, 3, 4}, at::kDouble, "ball_to_cube_radial", "linear", false, true, true),
                           ascc_problem({2, 3, 4}, at::kDouble, "identity", "linear", true, true)}) {
    INFO(p.name);
    const at::Tensor f = p.features.detach().clone().requires_grad_(true);
    const at::Tensor out = p.op(p.filters, f);
    const at::Tensor G = at::randn(out.sizes(), f64()).requires_grad_(true);
    const at::Tensor df = torch::autograd::grad({out}, {f}, {G}, true, true)[0];
    const at::Tensor S = at::randn(df.sizes(), f64());
    const auto second = torch::autograd::grad({(df * S).sum()}, {f, G}, {}, c10::nullopt, false, /*allow_unused=*/true);
    CHECK((!second[0].defined() || second[0].abs().max().item<double>() == 0.0));
    REQUIRE(second[1].defined());
    DMCF_CHECK_CLOSE(second[1], p.op(p.filters, S), 1e-12);
  }
}
