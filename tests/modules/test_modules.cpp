// ContinuousConv and AntisymmetricConv: parameters, windows, shared neighbour lists, and the ASCC's
// momentum property at module level.
#include <ATen/ATen.h>
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include "modules/continuous_conv.h"
#include "support/naive_ops.h"

namespace {

at::Tensor points(int64_t n, bool planar) {
  at::Tensor p = at::rand({n, 3});
  if (planar) p.select(1, 2).zero_();
  return p;
}

double rel_err(const at::Tensor& got, const at::Tensor& want) {
  return ((got - want).abs().max() / want.abs().max()).item<double>();
}

}  // namespace

TEST_CASE("ContinuousConv: parameters, init range and the naive reference with a poly6 window", "[ops]") {
  at::manual_seed(7);
  dmcf::ContinuousConv conv(dmcf::ContinuousConvOptions(4, 6, {1, 8, 8}, 0.2)
                                .window("poly6")
                                .coordinate_mapping("ball_to_cube_volume_preserving"));
  REQUIRE(conv->kernel.sizes() == at::IntArrayRef({1, 8, 8, 4, 6}));
  REQUIRE(conv->bias.sizes() == at::IntArrayRef({6}));
  CHECK(conv->kernel.abs().max().item<float>() <= 0.05f);
  CHECK(conv->kernel.abs().max().item<float>() > 0.04f);  // uniform(-0.05, 0.05), 384 draws
  CHECK(conv->bias.abs().max().item<float>() == 0.0f);
  CHECK(conv->parameters().size() == 2);

  torch::NoGradGuard no_grad;
  conv->bias.uniform_(-1, 1);
  const at::Tensor inp = points(80, true), out = points(30, true), f = at::randn({80, 4});
  const at::Tensor got = conv->forward(f, inp, out);

  const auto nb = dmcf::naive::naive_radius_search(inp, out, 0.2, false);
  const at::Tensor window = dmcf::naive::window_poly6(nb.distances / (0.2 * 0.2));
  const at::Tensor want =
      dmcf::naive::naive_cconv(conv->kernel, out, at::full({1, 1}, 0.4), at::zeros({3}), inp, f, at::empty({0}),
                               nb.index, window, nb.row_splits, true, "ball_to_cube_volume_preserving", false,
                               "linear") +
      conv->bias;
  CHECK(rel_err(got, want) < 1e-5);

  // A neighbour list made once gives the same result as the layer's own search.
  const dmcf::NeighborList shared = conv->neighbors(inp, out);
  CHECK(at::equal(conv->forward(f, inp, out, &shared), got));
}

TEST_CASE("ContinuousConv: gradients reach kernel, bias and input features", "[ops]") {
  at::manual_seed(8);
  dmcf::ContinuousConv conv(dmcf::ContinuousConvOptions(3, 2, {3, 3, 3}, 0.3).window("poly6"));
  const at::Tensor p = points(40, false);
  const at::Tensor f = at::randn({40, 3}).requires_grad_(true);
  conv->forward(f, p, p).square().sum().backward();
  CHECK(conv->kernel.grad().abs().sum().item<float>() > 0);
  CHECK(conv->bias.grad().abs().sum().item<float>() > 0);
  CHECK(f.grad().abs().sum().item<float>() > 0);
}

TEST_CASE("forward_parts: two layers over the parts of one point set equal the two layers, gradients too", "[ops]") {
  at::manual_seed(9);
  const auto layer = [](int64_t cin, int64_t cout) {
    return dmcf::ContinuousConv(dmcf::ContinuousConvOptions(cin, cout, {1, 8, 8}, 0.2)
                                    .window("poly6")
                                    .coordinate_mapping("ball_to_cube_volume_preserving"));
  };
  dmcf::ContinuousConv a = layer(7, 8), b = layer(4, 5);
  {
    torch::NoGradGuard no_grad;
    a->bias.uniform_(-1, 1);
  }
  const at::Tensor pa = points(60, true), pb = points(25, true), out = at::cat({pa, pb});
  const at::Tensor fa = at::randn({60, 7}).requires_grad_(true), fb = at::randn({25, 4}).requires_grad_(true);
  const at::Tensor want = at::cat({a->forward(fa, pa, out), b->forward(fb, pb, out)}, 1);
  const at::Tensor w = at::randn_like(want);
  (want * w).sum().backward();
  const at::Tensor want_ka = a->kernel.grad().clone(), want_kb = b->kernel.grad().clone();
  const at::Tensor want_bb = b->bias.grad().clone();
  const at::Tensor want_fa = fa.grad().clone(), want_fb = fb.grad().clone();
  for (auto* p : {&a->kernel, &b->kernel, &b->bias}) p->grad().zero_();
  fa.grad().zero_();
  fb.grad().zero_();

  dmcf::NeighborList list = a->neighbors(out, out);
  a->add_corners(list, out, out);  // with the corners computed once, as DMCF does
  const at::Tensor got = dmcf::forward_parts(*a, *b, fa, fb, out, out, list);
  CHECK(rel_err(got, want) < 1e-5);
  (got * w).sum().backward();
  CHECK(rel_err(a->kernel.grad(), want_ka) < 1e-5);
  CHECK(rel_err(b->kernel.grad(), want_kb) < 1e-5);
  CHECK(rel_err(b->bias.grad(), want_bb) < 1e-5);
  CHECK(rel_err(fa.grad(), want_fa) < 1e-5);
  CHECK(rel_err(fb.grad(), want_fb) < 1e-5);

  dmcf::ContinuousConv wider = dmcf::ContinuousConv(dmcf::ContinuousConvOptions(4, 5, {1, 8, 8}, 0.3));
  CHECK_THROWS_WITH(dmcf::forward_parts(*a, *wider, fa, fb, out, out, list), Catch::Contains("same settings"));
}

TEST_CASE("without_coincident: filtering the list with self edges equals the search that ignores them", "[ops]") {
  // 4,000 points: rows in several tasks of the CPU's parallel loops; the wide copy: an int64 index, double
  // distances (the search's own are int32 and float).
  for (const int64_t n : {90, 4000})
    for (const bool wide : {false, true}) {
      CAPTURE(n, wide);
      at::manual_seed(10);
      at::Tensor p = points(n, true);
      p[17] = p[3];  // a duplicate: both copies are dropped from each other's rows, as by the search
      const double radius = n < 1000 ? 0.15 : 0.03;
      dmcf::NeighborList all = dmcf::find_neighbors(p, p, radius, dmcf::Window::Poly6, false);
      dmcf::NeighborList want = dmcf::find_neighbors(p, p, radius, dmcf::Window::Peak, true);
      if (wide)
        for (dmcf::NeighborList* l : {&all, &want}) {
          l->index = l->index.to(at::kLong);
          l->squared_distances = l->squared_distances.to(at::kDouble);
        }
      const dmcf::NeighborList got = dmcf::without_coincident(all, radius, dmcf::Window::Peak);
      REQUIRE(want.index.size(0) < all.index.size(0) - n);  // the duplicate's two edges went too
      CHECK(got.index.scalar_type() == all.index.scalar_type());
      CHECK(at::equal(got.index, want.index));
      CHECK(at::equal(got.row_splits, want.row_splits));
      // A strided index: the ATen form instead of the raw loops.
      dmcf::NeighborList strided = all;
      strided.index = at::stack({all.index, all.index}, 1).select(1, 0);
      const dmcf::NeighborList aten = dmcf::without_coincident(strided, radius, dmcf::Window::Peak);
      CHECK(at::equal(aten.index, want.index));
      CHECK(at::equal(aten.row_splits, want.row_splits));
      CHECK(at::equal(got.squared_distances, want.squared_distances));
      if (wide)  // in double from double distances, against the search's float
        CHECK(at::allclose(got.importance.to(at::kFloat), want.importance, 0, 1e-6));
      else
        CHECK(at::equal(got.importance, want.importance));
    }
  const at::Tensor p = points(90, true);
  const dmcf::NeighborList all = dmcf::find_neighbors(p, p, 0.15, dmcf::Window::Poly6, false);
  CHECK_THROWS_WITH(dmcf::without_coincident(dmcf::transposed(all, 90), 0.15, dmcf::Window::Peak),
                    Catch::Contains("no squared distances"));
}

TEST_CASE("count_sources_below: per row, the edges whose source index is below the limit", "[ops]") {
  at::manual_seed(12);
  const at::Tensor p = points(3000, true);
  dmcf::NeighborList list = dmcf::find_neighbors(p, p, 0.04, dmcf::Window::None, false);
  const int64_t rows = 2500, limit = 1700;
  // Each edge's row from the splits, then the edges below the limit added up per row.
  const at::Tensor counts = list.row_splits.slice(0, 1) - list.row_splits.slice(0, 0, -1);
  const at::Tensor row_of = at::repeat_interleave(counts);
  const at::Tensor below = (list.index < limit).to(at::kLong);
  const at::Tensor want = at::zeros({p.size(0)}, at::kLong).index_add_(0, row_of, below).slice(0, 0, rows);
  REQUIRE(want.sum().item<int64_t>() < counts.slice(0, 0, rows).sum().item<int64_t>());  // some sources are not
  for (const bool wide : {false, true}) {
    CAPTURE(wide);
    if (wide) list.index = list.index.to(at::kLong);
    const at::Tensor got = dmcf::count_sources_below(list, rows, limit);
    REQUIRE(got.sizes() == at::IntArrayRef{rows});
    REQUIRE(got.scalar_type() == at::kLong);
    CHECK(at::equal(got, want));
  }
  // A strided index: the ATen form instead of the raw loop.
  dmcf::NeighborList strided = list;
  strided.index = at::stack({list.index, list.index}, 1).select(1, 0);
  REQUIRE(!strided.index.is_contiguous());
  CHECK(at::equal(dmcf::count_sources_below(strided, rows, limit), want));
  CHECK(dmcf::count_sources_below(list, 0, limit).numel() == 0);
  CHECK_THROWS_WITH(dmcf::count_sources_below(list, 3001, limit), Catch::Contains("rows: expected 0 to 3000"));
}

TEST_CASE("transposed: the lists of the swapped search, importances included", "[ops]") {
  at::manual_seed(13);
  // Enough edges (~60k) for the importances' parallel gather.
  const at::Tensor a = points(3000, true), b = points(1000, true);
  const dmcf::NeighborList ab = dmcf::find_neighbors(a, b, 0.08, dmcf::Window::Poly6, false);
  const dmcf::NeighborList want = dmcf::find_neighbors(b, a, 0.08, dmcf::Window::Poly6, false);
  REQUIRE(ab.index.size(0) > 50000);
  const dmcf::NeighborList got = dmcf::transposed(ab, a.size(0));
  CHECK(at::equal(got.index, want.index));
  CHECK(at::equal(got.row_splits, want.row_splits));
  CHECK(at::equal(got.importance, want.importance));
}

// Exactly with LibTorch 1.13; LibTorch 2.x's vectorised CPU sqrt is off the correctly rounded one by 1 ulp at
// times (13,000 of 70,000 float32 inputs), which the peak window doubles.
TEST_CASE("window_importance: the CPU loop gives the ATen expression's values, to the rounding of sqrt", "[ops]") {
  at::manual_seed(12);
  for (const auto dtype : {at::kFloat, at::kDouble})
    for (const auto window : {dmcf::Window::Poly6, dmcf::Window::Peak}) {
      const double radius = 0.037;
      // Beyond the radius too (poly6 clamps there), and at 0 and the radius exactly.
      at::Tensor d2 = (at::rand({70001}, at::TensorOptions().dtype(dtype)) * 1.2 * radius * radius);
      d2[0] = 0;
      d2[1] = radius * radius;
      // A strided view takes the ATen expression, the contiguous tensor the loop.
      const at::Tensor strided = at::stack({d2, d2}, 1).select(1, 0);
      REQUIRE(!strided.is_contiguous());
      const at::Tensor got = dmcf::window_importance(d2, radius, window);
      const at::Tensor want = dmcf::window_importance(strided, radius, window);
      CHECK(got.is_contiguous());
      const double ulp = dtype == at::kFloat ? 1.1920929e-07 : 2.220446049250313e-16;  // of 1; windows are <= 1
      CHECK((got - want).abs().max().item<double>() <= 2 * ulp);
    }
}

TEST_CASE("ContinuousConv: invalid options are refused", "[ops]") {
  CHECK_THROWS_WITH(dmcf::ContinuousConv(dmcf::ContinuousConvOptions(3, 2, {3, 3}, 0.3)),
                    Catch::Contains("kernel_size"));
  CHECK_THROWS_WITH(dmcf::ContinuousConv(dmcf::ContinuousConvOptions(3, 2, {3, 3, 3}, 0.3).window("gauss")),
                    Catch::Contains("none, poly6, peak"));
}

TEST_CASE("AntisymmetricConv: half-kernel parameter, antisymmetric full kernel, zero total output", "[ops]") {
  at::manual_seed(9);
  for (const bool planar : {true, false}) {
    const std::vector<int64_t> ks = planar ? std::vector<int64_t>{1, 8, 8} : std::vector<int64_t>{4, 4, 4};
    dmcf::AntisymmetricConv ascc(dmcf::AntisymmetricConvOptions(5, planar ? 2 : 3, ks, 0.15));
    const auto& k = ks;
    REQUIRE(ascc->half_kernel.sizes() == at::IntArrayRef({k[0], k[1] / 2, k[2], 5, planar ? 2 : 3}));
    CHECK(ascc->parameters().size() == 1);  // no bias

    const at::Tensor K = ascc->full_kernel();
    REQUIRE(K.sizes() == at::IntArrayRef({k[0], k[1], k[2], 5, planar ? 2 : 3}));
    CHECK(at::equal(at::flip(K, {0, 1, 2}), -K));  // K[D-1-z, H-1-y, W-1-x] = -K[z, y, x]
    CHECK(at::equal(K, dmcf::naive::full_kernel_from_half(ascc->half_kernel)));

    const at::Tensor p = points(300, planar);
    const at::Tensor f = at::randn({300, 5}).requires_grad_(true);
    const at::Tensor out = ascc->forward(f, p);
    const double total = out.sum(0).abs().max().item<double>(), scale = out.abs().sum().item<double>();
    INFO("planar " << planar << ": |sum out| = " << total << ", sum |out| = " << scale);
    CHECK(scale > 0);
    CHECK(total <= 1e-6 * scale);

    // The window is peak, the point itself is excluded: compare with the naive ascc on such lists.
    const auto nb = dmcf::naive::naive_radius_search(p, p, 0.15, true);
    const at::Tensor want = dmcf::naive::naive_ascc(K, p, at::full({1, 1}, 0.3), f, nb.index,
                                                    dmcf::naive::window_peak(nb.distances / (0.15 * 0.15)),
                                                    nb.row_splits, true, "ball_to_cube_volume_preserving", "linear");
    CHECK(rel_err(out, want) < 1e-5);

    // Gradients flow through the full-kernel construction into the half kernel.
    out.square().sum().backward();
    CHECK(ascc->half_kernel.grad().abs().sum().item<float>() > 0);
  }
}

TEST_CASE("AntisymmetricConv: an odd mirrored axis is refused", "[ops]") {
  CHECK_THROWS_WITH(dmcf::AntisymmetricConv(dmcf::AntisymmetricConvOptions(3, 2, {1, 7, 8}, 0.1)),
                    Catch::Contains("even H"));
}
