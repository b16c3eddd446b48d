// Larger (but still sub-second) problems: many output rows and channels (several blocks of rows, several
// threads), sparse and dense neighbourhoods, both neighbour search regimes (compact and spread-out point
// sets), output widths of the CPU engine's register-tiled GEMM, non-contiguous inputs and broadcast gradients.
// All against the naive reference.
#include <ATen/ATen.h>
#include <catch2/catch.hpp>

#include <sstream>

#include "kernels_test_util.h"

using namespace dmcf::test;
namespace naive = dmcf::naive;

namespace {

struct Big {
  std::array<int64_t, 3> kernel;
  int64_t ni, no, cin, cout;
  double radius;  // neighbour search radius; the extent is 2 * radius (slightly less per point)
};

std::string name(const Big& b, const std::string& mapping, const std::string& interp, bool align, at::ScalarType T) {
  std::ostringstream s;
  s << "kernel [" << b.kernel[0] << "," << b.kernel[1] << "," << b.kernel[2] << "] Ni " << b.ni << " No " << b.no
    << " Cin " << b.cin << " Cout " << b.cout << " radius " << b.radius << " " << mapping << " " << interp
    << " align_corners=" << align << " " << (T == at::kFloat ? "float32" : "float64");
  return s.str();
}

void big_cconv(const Big& b, const std::string& mapping, const std::string& interp, bool align, at::ScalarType T,
               bool check_grads) {
  INFO(name(b, mapping, interp, align, T));
  const int dims = b.kernel[0] == 1 ? 2 : 3;
  const at::Tensor inp = random_points(b.ni, dims).to(T), out = random_points(b.no, dims).to(T);
  const at::Tensor extents = (2 * b.radius * (0.9 + 0.1 * at::rand({b.no, 1}, f64()))).to(T);
  const at::Tensor offset = (align ? at::zeros({3}, f64()) : 0.4 * (at::rand({3}, f64()) - 0.5)).to(T);
  EdgeList e = brute_force_neighbors(inp, out, b.radius, false);
  {
    const at::Tensor rel = inp.to(at::kDouble).index_select(0, e.index) - out.to(at::kDouble).index_select(0, e.rows);
    const at::Tensor ext = naive::expand_extents(extents.to(at::kDouble), b.no).index_select(0, e.rows);
    e = filter_edges(e, well_conditioned_edges(rel, ext, b.kernel, align, offset, mapping, interp), b.no);
  }
  INFO(e.index.size(0) << " edges");
  const at::Tensor filters = at::randn({b.kernel[0], b.kernel[1], b.kernel[2], b.cin, b.cout}, f64()).to(T);
  const at::Tensor features = at::randn({b.ni, b.cin}, f64()).to(T);
  const at::Tensor inp_imp = (0.5 + at::rand({b.ni}, f64())).to(T);
  const at::Tensor nb_imp = naive::window_poly6(e.dist2 / (b.radius * b.radius)).to(T);
  const at::Tensor index = e.index.to(at::kInt);
  const double tol = T == at::kFloat ? 1e-5 : 1e-12;

  auto op = [&](const at::Tensor& w, const at::Tensor& f) {
    return dmcf::ops::cconv(w, out, extents, offset, inp, f, inp_imp, index, nb_imp, e.row_splits, align, mapping,
                            true, interp);
  };
  auto d = [](const at::Tensor& t) { return t.to(at::kDouble); };
  auto ref = [&](const at::Tensor& w, const at::Tensor& f) {
    return naive::naive_cconv(w, d(out), d(extents), d(offset), d(inp), f, d(inp_imp), e.index, d(nb_imp),
                              e.row_splits, align, mapping, true, interp);
  };
  const at::Tensor got = op(filters, features);
  const at::Tensor want = ref(d(filters), d(features));
  DMCF_CHECK_CLOSE(got, want, tol);
  if (!check_grads) return;
  const at::Tensor R = at::randn({b.no, b.cout}, f64());
  const at::Tensor w = filters.clone().requires_grad_(true), f = features.clone().requires_grad_(true);
  (op(w, f) * R.to(T)).sum().backward();
  const at::Tensor wr = d(filters).requires_grad_(true), fr = d(features).requires_grad_(true);
  (ref(wr, fr) * R).sum().backward();
  {
    INFO("d filters");
    DMCF_CHECK_CLOSE(w.grad(), wr.grad(), tol);
  }
  {
    INFO("d features");
    DMCF_CHECK_CLOSE(f.grad(), fr.grad(), tol);
  }
}

const std::vector<Big> kBig = {
    {{1, 8, 8}, 400, 300, 16, 8, 0.04},   // 2D, ~2 neighbours: sparse im2col
    {{1, 8, 8}, 400, 300, 16, 8, 0.3},    // 2D, ~100 neighbours: dense
    {{4, 4, 4}, 500, 200, 32, 16, 0.12},  // 3D, few neighbours, wide rows
    {{4, 4, 4}, 500, 200, 32, 16, 0.35},  // 3D, ~80 neighbours
    {{6, 6, 6}, 300, 150, 5, 3, 0.15},    // many cells, few neighbours
    {{3, 3, 3}, 200, 700, 1, 1, 0.2},     // one channel in and out, many rows
    // float32 with AVX-512: register tiles of 8 rows x 32 columns and 16 x 16, rows not a multiple of either
    {{1, 8, 8}, 400, 301, 16, 32, 0.3},
    {{4, 4, 4}, 300, 203, 8, 48, 0.35},  // a 32-column and a 16-column panel
};

}  // namespace

TEST_CASE("cconv matches naive on larger problems - forward", "[ops]") {
  at::manual_seed(81);
  for (const auto& b : kBig)
    for (at::ScalarType T : {at::kFloat, at::kDouble}) {
      big_cconv(b, "ball_to_cube_volume_preserving", "linear", true, T, false);
      big_cconv(b, "ball_to_cube_radial", "linear_border", false, T, false);
      big_cconv(b, "identity", "nearest_neighbor", false, T, false);
    }
}

TEST_CASE("cconv matches naive on larger problems - gradients", "[ops]") {
  at::manual_seed(82);
  for (const auto& b : kBig) {
    big_cconv(b, "ball_to_cube_volume_preserving", "linear", true, at::kDouble, true);
    big_cconv(b, "identity", "nearest_neighbor", false, at::kDouble, true);
  }
  big_cconv(kBig[1], "ball_to_cube_radial", "linear_border", false, at::kFloat, true);
  // the register tiles in float32: the forward, the feature gradient (32 -> 16) and the filter gradient
  big_cconv(kBig[6], "ball_to_cube_volume_preserving", "linear", true, at::kFloat, true);
  big_cconv(kBig[7], "ball_to_cube_volume_preserving", "linear", true, at::kFloat, true);
}

TEST_CASE("ascc matches naive on larger problems", "[ops]") {
  at::manual_seed(83);
  struct Case {
    std::array<int64_t, 3> kernel;
    int64_t n, cin, cout;
    double radius;
  };
  for (const Case& c : {Case{{1, 8, 8}, 500, 32, 2, 0.05}, Case{{1, 8, 8}, 400, 8, 4, 0.25},
                        Case{{6, 6, 6}, 400, 16, 3, 0.15}, Case{{4, 4, 4}, 300, 4, 8, 0.4}})
    for (const char* interp : {"linear", "nearest_neighbor"}) {
      const int dims = c.kernel[0] == 1 ? 2 : 3;
      INFO("kernel [" << c.kernel[0] << "," << c.kernel[1] << "," << c.kernel[2] << "] N " << c.n << " radius "
                      << c.radius << " " << interp);
      const at::Tensor pos = random_points(c.n, dims);
      EdgeList e = brute_force_neighbors(pos, pos, c.radius, true);
      const at::Tensor ext = at::full({1, 1}, 2 * c.radius, f64());
      {
        const at::Tensor rel = pos.index_select(0, e.index) - pos.index_select(0, e.rows);
        e = filter_edges(e,
                         well_conditioned_edges(rel, ext.expand({rel.size(0), 3}), c.kernel, true,
                                                at::zeros({3}, f64()), "ball_to_cube_volume_preserving", interp),
                         c.n);
      }
      const at::Tensor imp = naive::window_peak(e.dist2 / (c.radius * c.radius));
      const at::Tensor filters = at::randn({c.kernel[0], c.kernel[1], c.kernel[2], c.cin, c.cout}, f64());
      const at::Tensor features = at::randn({c.n, c.cin}, f64());
      const at::Tensor w = filters.clone().requires_grad_(true), f = features.clone().requires_grad_(true);
      const at::Tensor got = dmcf::ops::ascc(w, pos, ext, f, e.index.to(at::kInt), imp, e.row_splits, true,
                                             "ball_to_cube_volume_preserving", interp);
      const at::Tensor wr = filters.clone().requires_grad_(true), fr = features.clone().requires_grad_(true);
      const at::Tensor want = naive::naive_ascc(wr, pos, ext, fr, e.index, imp, e.row_splits, true,
                                                "ball_to_cube_volume_preserving", interp);
      DMCF_CHECK_CLOSE(got, want, 1e-12);
      const at::Tensor R = at::randn(want.sizes(), f64());
      (got * R).sum().backward();
      (want * R).sum().backward();
      DMCF_CHECK_CLOSE(w.grad(), wr.grad(), 1e-12);
      DMCF_CHECK_CLOSE(f.grad(), fr.grad(), 1e-12);
      // float32 forward
      const at::Tensor got32 =
          dmcf::ops::ascc(filters.to(at::kFloat), pos.to(at::kFloat), ext.to(at::kFloat), features.to(at::kFloat),
                          e.index.to(at::kInt), imp.to(at::kFloat), e.row_splits, true,
                          "ball_to_cube_volume_preserving", interp);
      DMCF_CHECK_CLOSE(got32, want, 1e-5);
    }
}

TEST_CASE("cconv and ascc accept non-contiguous inputs and broadcast output gradients", "[ops]") {
  at::manual_seed(84);
  const int64_t Ni = 60, No = 40, Cin = 4, Cout = 3;
  const at::Tensor inp = random_points(Ni, 3), out = random_points(No, 3);
  EdgeList e = brute_force_neighbors(inp, out, 0.3, false);
  const at::Tensor filters = at::randn({3, 4, 5, Cin, Cout}, f64());
  const at::Tensor features = at::randn({Ni, Cin}, f64());
  const at::Tensor ext = at::full({No, 3}, 0.6, f64());
  const at::Tensor off = at::zeros({3}, f64());
  const at::Tensor imp = at::rand({e.index.size(0)}, f64());
  // Non-contiguous copies of the same values.
  const at::Tensor inp_nc = inp.t().contiguous().t();
  const at::Tensor out_nc = at::cat({out, out}, 1).slice(1, 0, 3);
  const at::Tensor feat_nc = features.t().contiguous().t();
  const at::Tensor filt_nc = filters.permute({4, 3, 2, 1, 0}).contiguous().permute({4, 3, 2, 1, 0});
  const at::Tensor ext_nc = at::full({3, No}, 0.6, f64()).t();
  const at::Tensor imp_nc = at::stack({imp, imp}, 1).select(1, 1);
  const at::Tensor idx_nc = at::stack({e.index, e.index}, 1).select(1, 0).to(at::kInt);
  REQUIRE_FALSE(inp_nc.is_contiguous());
  REQUIRE_FALSE(out_nc.is_contiguous());
  REQUIRE_FALSE(feat_nc.is_contiguous());
  REQUIRE_FALSE(filt_nc.is_contiguous());
  REQUIRE_FALSE(ext_nc.is_contiguous());
  REQUIRE_FALSE(imp_nc.is_contiguous());
  const at::Tensor want = naive::naive_cconv(filters, out, ext, off, inp, features, empty_importance(at::kDouble),
                                             e.index, imp, e.row_splits, true, "ball_to_cube_radial", false, "linear");
  const at::Tensor w = filt_nc.clone().requires_grad_(true);  // clone keeps the strides
  const at::Tensor f = feat_nc.clone().requires_grad_(true);
  const at::Tensor got = dmcf::ops::cconv(w, out_nc, ext_nc, off, inp_nc, f, empty_importance(at::kDouble), idx_nc,
                                          imp_nc, e.row_splits, true, "ball_to_cube_radial", false, "linear");
  DMCF_CHECK_CLOSE(got, want, 1e-12);
  // L = sum(out): the output gradient arrives as an expanded (stride 0) tensor.
  got.sum().backward();
  const at::Tensor wr = filters.clone().requires_grad_(true), fr = features.clone().requires_grad_(true);
  naive::naive_cconv(wr, out, ext, off, inp, fr, empty_importance(at::kDouble), e.index, imp, e.row_splits, true,
                     "ball_to_cube_radial", false, "linear")
      .sum()
      .backward();
  DMCF_CHECK_CLOSE(w.grad(), wr.grad(), 1e-12);
  DMCF_CHECK_CLOSE(f.grad(), fr.grad(), 1e-12);
  // A column slice of the output as the loss: non-contiguous, partly zero gradient.
  const at::Tensor w2 = filters.clone().requires_grad_(true), f2 = features.clone().requires_grad_(true);
  dmcf::ops::cconv(w2, out, ext, off, inp, f2, empty_importance(at::kDouble), e.index.to(at::kInt), imp,
                   e.row_splits, true, "ball_to_cube_radial", false, "linear")
      .select(1, 1)
      .sum()
      .backward();
  const at::Tensor wr2 = filters.clone().requires_grad_(true), fr2 = features.clone().requires_grad_(true);
  naive::naive_cconv(wr2, out, ext, off, inp, fr2, empty_importance(at::kDouble), e.index, imp, e.row_splits, true,
                     "ball_to_cube_radial", false, "linear")
      .select(1, 1)
      .sum()
      .backward();
  DMCF_CHECK_CLOSE(w2.grad(), wr2.grad(), 1e-12);
  DMCF_CHECK_CLOSE(f2.grad(), fr2.grad(), 1e-12);

  // ascc with non-contiguous positions / features and a broadcast gradient
  EdgeList s = brute_force_neighbors(inp, inp, 0.3, true);
  const at::Tensor fa = at::randn({Ni, Cin}, f64());
  const at::Tensor wa = filters.clone().requires_grad_(true), fa1 = fa.t().contiguous().t().requires_grad_(true);
  const at::Tensor ga = dmcf::ops::ascc(wa, inp_nc, at::full({1, 1}, 0.6, f64()), fa1, s.index.to(at::kInt),
                                        empty_importance(at::kDouble), s.row_splits, true,
                                        "ball_to_cube_volume_preserving", "linear");
  const at::Tensor war = filters.clone().requires_grad_(true), far = fa.clone().requires_grad_(true);
  const at::Tensor gr = naive::naive_ascc(war, inp, at::full({1, 1}, 0.6, f64()), far, s.index,
                                          empty_importance(at::kDouble), s.row_splits, true,
                                          "ball_to_cube_volume_preserving", "linear");
  DMCF_CHECK_CLOSE(ga, gr, 1e-12);
  ga.sum().backward();
  gr.sum().backward();
  DMCF_CHECK_CLOSE(wa.grad(), war.grad(), 1e-12);
  DMCF_CHECK_CLOSE(fa1.grad(), far.grad(), 1e-12);
}

TEST_CASE("radius_search matches brute force - larger and spread-out point sets", "[ops]") {
  at::manual_seed(85);
  auto compare = [](const at::Tensor& pts, const at::Tensor& qs, double r, bool ignore) {
    const dmcf::ops::Neighbors got = dmcf::ops::radius_search(pts, qs, r, ignore, true);
    const naive::Neighbors want = naive::naive_radius_search(pts, qs, r, ignore);
    INFO(pts.size(0) << " points, " << qs.size(0) << " queries, radius " << r << ", ignore " << ignore << ", "
                     << want.index.size(0) << " pairs expected, " << got.index.size(0) << " found");
    REQUIRE(got.row_splits.sizes() == want.row_splits.sizes());
    CHECK(at::equal(got.row_splits, want.row_splits));
    REQUIRE(got.index.sizes() == want.index.sizes());
    CHECK(at::equal(got.index.to(at::kLong), want.index));
    CHECK(rel_err(got.distances, want.distances) <= 1e-6);
  };
  // compact: 1000 points in the unit cube
  const at::Tensor pts = at::rand({1000, 3});
  const at::Tensor qs = at::rand({300, 3});
  for (double r : {0.02, 0.08, 0.2}) {
    compare(pts, qs, r, false);
    compare(pts, pts, r, true);
  }
  // spread out: two clusters 1000 apart (a grid over the bounding box would need far too many cells)
  const at::Tensor far = at::cat({pts.slice(0, 0, 500), pts.slice(0, 500) + 1000.0}, 0);
  const at::Tensor farq = at::cat({qs.slice(0, 0, 150), qs.slice(0, 150) + 1000.0}, 0);
  for (double r : {0.02, 0.1}) {
    compare(far, farq, r, false);
    compare(far, far, r, true);
  }
  // exact-radius pairs (dyadic lattice, |d|^2 == r^2 exactly) in a spread-out set too
  std::vector<float> v;
  for (int z = 0; z < 6; ++z)
    for (int y = 0; y < 6; ++y)
      for (int x = 0; x < 6; ++x) v.insert(v.end(), {0.25f * x, 0.25f * y, 0.25f * z});
  const at::Tensor lattice = at::tensor(v).view({216, 3});
  compare(lattice, lattice, 0.5, false);
  const at::Tensor spread = at::cat({lattice, lattice + 4096.0f}, 0);  // + 4096 stays exact in float32
  compare(spread, spread, 0.5, false);
  compare(spread, spread, 0.5, true);
  compare(spread.to(at::kDouble), spread.to(at::kDouble), 0.5, false);
  // 2D in 3D, spread out
  at::Tensor p2 = at::cat({at::rand({500, 3}), at::rand({500, 3}) * 500.0}, 0);
  p2.select(1, 2).zero_();
  compare(p2, p2.slice(0, 0, 300), 0.05, false);
  compare(p2, p2, 0.05, true);
}
