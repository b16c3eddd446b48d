// Kernel axes of size 1 on 3D data (cconv.md 1.2-1.3 with S = 1): cconv and ascc, forward and both gradients,
// against the naive reference in every mode, and linear_border's zero border against a closed form. On such an
// axis c = u + offset without aligned corners; linear_border's corners are floor(c) and floor(c) + 1, of which
// only cell 0 lies inside the grid, so the axis weighs cell 0 by max(0, 1 - |c|) (Open3D's zero padding), while
// linear (clamped), nearest neighbour and aligned corners (c = 0) give weight 1.
#include <ATen/ATen.h>
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <map>
#include <sstream>

#include "kernels_test_util.h"

using namespace dmcf::test;
namespace naive = dmcf::naive;

namespace {

const std::vector<std::array<int64_t, 3>> kSizeOneKernels = {{1, 8, 8}, {4, 1, 4}, {4, 4, 1}, {1, 1, 8}};

std::string kernel_name(const std::array<int64_t, 3>& k) {
  std::ostringstream s;
  s << "[" << k[0] << "," << k[1] << "," << k[2] << "]";
  return s.str();
}

// Gradients (filters, features) of sum(fn(filters, features) * R) by autograd.
template <typename Fn>
std::pair<at::Tensor, at::Tensor> grads_of(const Fn& fn, const at::Tensor& filters, const at::Tensor& features,
                                           const at::Tensor& R) {
  const at::Tensor w = filters.detach().clone().requires_grad_(true);
  const at::Tensor f = features.detach().clone().requires_grad_(true);
  (fn(w, f) * R).sum().backward();
  return {w.grad(), f.grad()};
}

// Relative errors of the output, the filters' gradient and the features' gradient.
using Errors = std::array<double, 3>;
const char* const kErrorNames[3] = {"forward", "d filters", "d features"};

template <typename Op, typename Ref>
Errors errors_of(const Op& op, const Ref& ref, const at::Tensor& filters, const at::Tensor& features) {
  const at::Tensor want = ref(filters, features);
  const at::Tensor got = op(filters, features);
  if (got.sizes() != want.sizes()) return {1e300, 1e300, 1e300};
  const at::Tensor R = at::randn(want.sizes(), f64());
  const auto [gw, gf] = grads_of(op, filters, features, R);
  const auto [rw, rf] = grads_of(ref, filters, features, R);
  return {rel_err(got, want), rel_err(gw, rw), rel_err(gf, rf)};
}

// Every mapping x interpolation x align_corners, float64, 3D points and a random offset. Failing cases are
// listed with their errors, after the worst errors of each kernel shape under linear_border without aligned
// corners.
template <typename MakeCase>
void sweep_size_one_axes(const char* op_name, uint64_t seed, const MakeCase& make_case) {
  at::manual_seed(seed);
  Rng rng(static_cast<uint32_t>(seed));
  std::vector<std::string> failures;
  std::map<std::string, Errors> zero_border_worst;
  int cases = 0;
  for (const auto& kernel : kSizeOneKernels)
    for (const auto& mapping : all_mappings())
      for (const auto& interp : all_interpolations())
        for (bool align : {false, true}) {
          const Errors err = make_case(kernel, mapping, interp, align, rng);
          ++cases;
          if (interp == "linear_border" && !align) {
            Errors& w = zero_border_worst[kernel_name(kernel)];
            for (int i = 0; i < 3; ++i) w[i] = std::max(w[i], err[i]);
          }
          if (!(*std::max_element(err.begin(), err.end()) <= 1e-12)) {
            std::ostringstream s;
            s << op_name << " kernel " << kernel_name(kernel) << " " << mapping << " " << interp
              << " align_corners=" << align << ": relative errors " << err[0] << ", " << err[1] << ", " << err[2];
            failures.push_back(s.str());
          }
        }
  std::ostringstream msg;
  msg << op_name << ": " << failures.size() << " of " << cases << " cases off the reference by more than 1e-12";
  for (const auto& [k, e] : zero_border_worst) {
    msg << "\n  linear_border, align_corners=0, kernel " << k << ", worst relative errors:";
    for (int i = 0; i < 3; ++i) msg << " " << kErrorNames[i] << " " << e[i];
  }
  for (const auto& f : failures) msg << "\n  " << f;
  INFO(msg.str());
  CHECK(failures.empty());
}

}  // namespace

TEST_CASE("cconv - kernel axes of size 1 on 3D data match the naive reference (forward, both gradients)", "[ops]") {
  sweep_size_one_axes("cconv", 601, [](std::array<int64_t, 3> kernel, const std::string& mapping,
                                       const std::string& interp, bool align, Rng& rng) {
    const int64_t Ni = 30, No = 20, Cin = 2, Cout = 2;
    const at::Tensor inp = random_points(Ni, 3), out = random_points(No, 3);
    const at::Tensor extents = make_extents(rng.pick(4), No, 0.5, 0.1);
    const at::Tensor offset = at::rand({3}, f64()) - 0.5;
    EdgeList e = brute_force_neighbors(inp, out, 0.33, false);
    {
      const at::Tensor rel = inp.index_select(0, e.index) - out.index_select(0, e.rows);
      const at::Tensor ext = naive::expand_extents(extents, No).index_select(0, e.rows);
      e = filter_edges(e, well_conditioned_edges(rel, ext, kernel, align, offset, mapping, interp), No);
    }
    const bool normalize = rng.coin(), importances = rng.coin();
    const at::Tensor inp_imp = importances ? 0.5 + at::rand({Ni}, f64()) : empty_importance(at::kDouble);
    const at::Tensor nb_imp = importances ? 0.5 + at::rand({e.index.size(0)}, f64()) : empty_importance(at::kDouble);
    const at::Tensor index = e.index.to(at::kInt);
    const auto op = [&](const at::Tensor& w, const at::Tensor& f) {
      return dmcf::ops::cconv(w, out, extents, offset, inp, f, inp_imp, index, nb_imp, e.row_splits, align, mapping,
                              normalize, interp);
    };
    const auto ref = [&](const at::Tensor& w, const at::Tensor& f) {
      return naive::naive_cconv(w, out, extents, offset, inp, f, inp_imp, e.index, nb_imp, e.row_splits, align,
                                mapping, normalize, interp);
    };
    return errors_of(op, ref, at::randn({kernel[0], kernel[1], kernel[2], Cin, Cout}, f64()),
                       at::randn({Ni, Cin}, f64()));
  });
}

TEST_CASE("ascc - kernel axes of size 1 on 3D data match the naive reference (forward, both gradients)", "[ops]") {
  sweep_size_one_axes("ascc", 602, [](std::array<int64_t, 3> kernel, const std::string& mapping,
                                      const std::string& interp, bool align, Rng& rng) {
    const int64_t N = 30, Cin = 2, Cout = 2;
    const at::Tensor pos = random_points(N, 3);
    const at::Tensor extents = make_extents(rng.pick(4), N, 0.5, 0.1);
    EdgeList e = brute_force_neighbors(pos, pos, 0.33, true);
    {
      const at::Tensor rel = pos.index_select(0, e.index) - pos.index_select(0, e.rows);
      const at::Tensor ext = naive::expand_extents(extents, N).index_select(0, e.rows);
      e = filter_edges(e, well_conditioned_edges(rel, ext, kernel, align, at::zeros({3}, f64()), mapping, interp), N);
    }
    const at::Tensor imp = 0.5 + at::rand({e.index.size(0)}, f64());
    const auto op = [&](const at::Tensor& w, const at::Tensor& f) {
      return dmcf::ops::ascc(w, pos, extents, f, e.index, imp, e.row_splits, align, mapping, interp);
    };
    const auto ref = [&](const at::Tensor& w, const at::Tensor& f) {
      return naive::naive_ascc(w, pos, extents, f, e.index, imp, e.row_splits, align, mapping, interp);
    };
    return errors_of(op, ref, at::randn({kernel[0], kernel[1], kernel[2], Cin, Cout}, f64()),
                       at::randn({N, Cin}, f64()));
  });
}

TEST_CASE("cconv - linear_border weighs an axis of size 1 by max(0, 1 - |u + offset|) (zero border)", "[ops]") {
  // The identity mapping is separable, so the size-1 axes' factor can be moved into the neighbour importance:
  // cconv on 3D points must equal cconv on the points with the size-1 coordinates (and offsets) set to 0,
  // where c = 0 and the axis weighs 1, with neighbors_importance = prod over size-1 axes of max(0, 1 - |c|).
  // Offsets up to 0.7 put some |c| beyond 1 (weight 0).
  at::manual_seed(603);
  const int64_t Ni = 40, No = 25, Cin = 2, Cout = 3;
  const at::Tensor inp = random_points(Ni, 3), out = random_points(No, 3);
  const EdgeList e = brute_force_neighbors(inp, out, 0.3, false);
  const at::Tensor extents = at::tensor(std::vector<double>{0.55, 0.6, 0.5}, f64()).view({1, 3});
  const at::Tensor offset = at::tensor(std::vector<double>{0.7, -0.6, 0.65}, f64());
  const at::Tensor features = at::randn({Ni, Cin}, f64());
  const at::Tensor rel = inp.index_select(0, e.index) - out.index_select(0, e.rows);
  const at::Tensor c = rel / extents + offset;  // [E, 3] (x, y, z): the grid coordinate of a size-1 axis
  const at::Tensor none = empty_importance(at::kDouble);
  for (const auto& kernel : kSizeOneKernels) {
    INFO("kernel " << kernel_name(kernel));
    const at::Tensor filters = at::randn({kernel[0], kernel[1], kernel[2], Cin, Cout}, f64());
    const int64_t size_xyz[3] = {kernel[2], kernel[1], kernel[0]};
    at::Tensor keep = at::ones({3}, f64()), factor = at::ones({e.index.size(0)}, f64());
    for (int a = 0; a < 3; ++a)
      if (size_xyz[a] == 1) {
        keep[a] = 0.0;
        factor = factor * (1.0 - c.select(1, a).abs()).clamp_min(0.0);
      }
    const at::Tensor got = dmcf::ops::cconv(filters, out, extents, offset, inp, features, none, e.index, none,
                                            e.row_splits, false, "identity", false, "linear_border");
    const at::Tensor want = dmcf::ops::cconv(filters, out * keep, extents, offset * keep, inp * keep, features, none,
                                             e.index, factor, e.row_splits, false, "identity", false, "linear_border");
    CHECK(factor.lt(1.0).all().item<bool>());
    CHECK(factor.eq(0.0).any().item<bool>());
    DMCF_CHECK_CLOSE(got, want, 1e-12);
    const at::Tensor ref = naive::naive_cconv(filters, out, extents, offset, inp, features, none, e.index, none,
                                              e.row_splits, false, "identity", false, "linear_border");
    DMCF_CHECK_CLOSE(ref, want, 1e-12);
  }
}
