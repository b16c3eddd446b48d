// Gradients of cconv and ascc w.r.t. features and filters: against central finite differences (float64)
// and against ordinary autograd through the naive reference (float32).
#include <ATen/ATen.h>
#include <catch2/catch.hpp>

#include <functional>
#include <sstream>

#include "test_helpers.h"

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
