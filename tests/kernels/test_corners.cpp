// dmcf::ops::conv_corners and cconv with given corners (the shortcut DMCF uses for layers that share a
// neighbour list): the same outputs and gradients as cconv computing its own, for every option; malformed
// corners are refused.
#include <ATen/ATen.h>
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <random>

#include "impl/filter_coordinates.h"
#include "kernels_test_util.h"

using namespace dmcf::test;
using Catch::Matchers::Contains;

namespace {

struct Inputs {
  at::Tensor filters, out, ext, offset, inp, feats, inp_imp, index, nb_imp, splits;
};

Inputs make_inputs(const std::vector<int64_t>& kernel, at::ScalarType T, bool importances) {
  const int dims = kernel[0] == 1 ? 2 : 3;
  Inputs a;
  a.inp = random_points(40, dims).to(T);
  a.out = random_points(25, dims).to(T);
  a.ext = at::full({1, 1}, 0.6, f64()).to(T);
  a.offset = (at::rand({3}, f64()) - 0.5).to(T);
  a.feats = at::randn({40, 3}, f64()).to(T);
  a.filters = at::randn({kernel[0], kernel[1], kernel[2], 3, 2}, f64()).to(T);
  const EdgeList e = brute_force_neighbors(a.inp, a.out, 0.3, false);
  a.index = e.index.to(at::kInt);
  a.splits = e.row_splits;
  a.inp_imp = importances ? at::rand({40}, f64()).to(T) : at::empty({0}, f64()).to(T);
  a.nb_imp = importances ? at::rand({e.index.size(0)}, f64()).to(T) : at::empty({0}, f64()).to(T);
  return a;
}

}  // namespace

TEST_CASE("cconv with the corners of conv_corners: bitwise the same outputs and gradients", "[ops]") {
  at::manual_seed(91);
  for (const auto& kernel : std::vector<std::vector<int64_t>>{{1, 8, 8}, {3, 4, 4}})
    for (const std::string& mapping : all_mappings())
      for (const std::string& interp : all_interpolations())
        for (const bool align : {false, true})
          for (const bool normalize : {false, true})
            for (const at::ScalarType T : {at::kFloat, at::kDouble}) {
              const Inputs a = make_inputs(kernel, T, normalize);
              INFO("kernel " << kernel[0] << "x" << kernel[1] << "x" << kernel[2] << " " << mapping << " " << interp
                             << " align_corners " << align << " normalize " << normalize << " "
                             << c10::toString(T));
              const auto c = dmcf::ops::conv_corners(kernel, a.out, a.ext, a.offset, a.inp, a.inp_imp, a.index,
                                                     a.nb_imp, a.splits, align, mapping, normalize, interp);
              const int64_t per_edge = interp == "nearest_neighbor" ? 1 : (kernel[0] > 1 ? 8 : 4);
              REQUIRE(c.cells.sizes() == at::IntArrayRef({a.index.size(0), per_edge}));
              CHECK(c.cells.scalar_type() == at::kInt);
              CHECK(c.weights.scalar_type() == T);
              CHECK(c.cells.min().item<int>() >= 0);
              CHECK(c.cells.max().item<int>() < kernel[0] * kernel[1] * kernel[2]);
              at::Tensor outs[2], grads[2][2];
              for (int given = 0; given < 2; ++given) {
                const at::Tensor w = a.filters.clone().requires_grad_(true), f = a.feats.clone().requires_grad_(true);
                const at::Tensor y = dmcf::ops::cconv(w, a.out, a.ext, a.offset, a.inp, f, a.inp_imp, a.index, a.nb_imp,
                                                      a.splits, align, mapping, normalize, interp,
                                                      given ? c : dmcf::ops::Corners{});
                (y * at::arange(y.numel(), y.options()).view_as(y)).sum().backward();
                outs[given] = y.detach();
                grads[given][0] = w.grad();
                grads[given][1] = f.grad();
              }
              CHECK(at::equal(outs[0], outs[1]));
              CHECK(at::equal(grads[0][0], grads[1][0]));
              CHECK(at::equal(grads[0][1], grads[1][1]));
            }
}

TEST_CASE("cconv with given corners refuses malformed ones, conv_corners malformed arguments", "[ops]") {
  at::manual_seed(92);
  const Inputs a = make_inputs({1, 8, 8}, at::kFloat, false);
  const auto c = dmcf::ops::conv_corners({1, 8, 8}, a.out, a.ext, a.offset, a.inp, a.inp_imp, a.index, a.nb_imp,
                                         a.splits, true, "ball_to_cube_volume_preserving");
  const auto call = [&](const dmcf::ops::Corners& corners) {
    return dmcf::ops::cconv(a.filters, a.out, a.ext, a.offset, a.inp, a.feats, a.inp_imp, a.index, a.nb_imp, a.splits,
                            true, "ball_to_cube_volume_preserving", false, "linear", corners);
  };
  // The given corners are what the CPU convolution reads: those of another mapping change the result.
  const auto radial = dmcf::ops::conv_corners({1, 8, 8}, a.out, a.ext, a.offset, a.inp, a.inp_imp, a.index, a.nb_imp,
                                              a.splits, true, "ball_to_cube_radial");
  CHECK(at::equal(call(c), call({})));
  CHECK(!at::allclose(call(radial), call({})));
  CHECK_THROWS_WITH(call({c.cells, at::Tensor()}), Contains("corner_weights") && Contains("come together"));
  CHECK_THROWS_WITH(call({c.cells.slice(0, 1), c.weights.slice(0, 1)}),
                    Contains("corner_cells") && Contains("edges x 4 corners"));
  CHECK_THROWS_WITH(call({c.cells.to(at::kLong), c.weights}), Contains("corner_cells") && Contains("int32"));
  // A cell outside the kernel is refused even where its weight is zero (the engine reads it regardless).
  at::Tensor outside = c.cells.clone(), unweighted = c.weights.clone();
  outside.view({-1})[0] = 64;
  unweighted.view({-1})[0] = 0;
  CHECK_THROWS_WITH(call({outside, unweighted}), Contains("corner_cells") && Contains("values in [0, 64)"));
  outside.view({-1})[0] = -1;
  CHECK_THROWS_WITH(call({outside, unweighted}), Contains("corner_cells") && Contains("[-1,"));
  CHECK_THROWS_WITH(call({c.cells, c.weights.to(at::kDouble)}), Contains("corner_weights") && Contains("Float"));
  // 8 corners per edge are a 3D kernel's, not this 2D one's.
  CHECK_THROWS_WITH(call({c.cells.repeat({1, 2}), c.weights.repeat({1, 2})}), Contains("edges x 4 corners"));
  CHECK_THROWS_WITH(dmcf::ops::conv_corners({1, 8}, a.out, a.ext, a.offset, a.inp, a.inp_imp, a.index, a.nb_imp,
                                            a.splits),
                    Contains("kernel_size") && Contains("[D, H, W]"));
  CHECK_THROWS_WITH(dmcf::ops::conv_corners({1, 8, 8}, a.out.to(at::kInt), a.ext, a.offset, a.inp, a.inp_imp, a.index,
                                            a.nb_imp, a.splits),
                    Contains("out_positions") && Contains("float32 or float64"));
  CHECK_THROWS_WITH(dmcf::ops::conv_corners({1, 8, 8}, a.out, a.ext.to(at::kDouble), a.offset, a.inp, a.inp_imp,
                                            a.index, a.nb_imp, a.splits),
                    Contains("extents") && Contains("as out_positions"));
}

TEST_CASE("volume-preserving mapping of planar points: the 2D path gives the 3D mapping's values", "[ops]") {
  // The CPU corners take map_to_unit_cube's planar form for chunks of edges with z = 0; it must give the
  // ball -> cylinder -> cube values exactly (its scale is |p| / |p| = 1 there, and both end
  // in the same disk_to_square), signs of zero included, on the axes, at the origin, on the diagonals and
  // beyond the unit ball.
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-0.7f, 0.7f);
  std::vector<std::pair<float, float>> pts = {{0, 0}, {0.3f, 0}, {0, -0.3f}, {0.2f, 0.2f}, {-0.25f, 0.25f},
                                              {1e-7f, 0}, {0.5f, -0.5f}};
  for (int i = 0; i < 20000; ++i) pts.emplace_back(u(rng), u(rng));
  int differ = 0;
  for (const auto& [px, py] : pts) {
    float x = px, y = py, z = 0, x2 = px, y2 = py, z2 = 0;
    dmcf::impl::map_to_unit_cube<dmcf::impl::Mapping::BallToCubeVolumePreserving>(x, y, z, 1.4f, 1.4f, 1.4f);
    dmcf::impl::map_to_unit_cube<dmcf::impl::Mapping::BallToCubeVolumePreserving, true>(x2, y2, z2, 1.4f, 1.4f,
                                                                                         1.4f);
    differ += z != 0 || z2 != 0 || std::memcmp(&x, &x2, sizeof x) != 0 || std::memcmp(&y, &y2, sizeof y) != 0;
  }
  CHECK(differ == 0);
}
