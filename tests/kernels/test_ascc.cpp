// dmcf::ops::ascc against the naive reference, its momentum conservation with an antisymmetric kernel,
// and the full-from-half kernel construction (cconv.md 4).
#include <ATen/ATen.h>
#include <catch2/catch.hpp>

#include <sstream>

#include "kernels_test_util.h"

using namespace dmcf::test;
namespace naive = dmcf::naive;

namespace {

void ascc_sweep(std::array<int64_t, 3> kernel, uint64_t seed) {
  at::manual_seed(seed);
  Rng rng(static_cast<uint32_t>(seed));
  const int dims = kernel[0] == 1 ? 2 : 3;
  const int64_t N = dims == 2 ? 30 : 45, Cin = 3, Cout = 2;
  std::vector<std::string> failures;
  int cases = 0;
  int64_t edges = 0;
  for (at::ScalarType T : {at::kFloat, at::kDouble})
    for (const auto& mapping : all_mappings())
      for (const auto& interp : all_interpolations())
        for (bool align : {false, true})
          for (bool nb_imp : {false, true}) {
            const int ext_kind = rng.pick(4);
            const bool int32 = rng.coin();
            const at::Tensor pos = random_points(N, dims).to(T);
            const at::Tensor extents = make_extents(ext_kind, N, 0.5, 0.1).to(T);
            const at::Tensor features = at::randn({N, Cin}, f64()).to(T);
            const at::Tensor filters = at::randn({kernel[0], kernel[1], kernel[2], Cin, Cout}, f64()).to(T);
            EdgeList e = brute_force_neighbors(pos, pos, 0.33, true);
            const at::Tensor rel =
                pos.to(at::kDouble).index_select(0, e.index) - pos.to(at::kDouble).index_select(0, e.rows);
            const at::Tensor ext = naive::expand_extents(extents.to(at::kDouble), N).index_select(0, e.rows);
            e = filter_edges(
                e, well_conditioned_edges(rel, ext, kernel, align, at::zeros({3}, f64()), mapping, interp), N);
            const int64_t E = e.index.size(0);
            edges += E;
            const at::Tensor imp = nb_imp ? (0.5 + at::rand({E}, f64())).to(T) : empty_importance(T);
            const at::Tensor got = dmcf::ops::ascc(filters, pos, extents, features,
                                                   int32 ? e.index.to(at::kInt) : e.index, imp, e.row_splits, align,
                                                   mapping, interp);
            auto d = [](const at::Tensor& t) { return t.to(at::kDouble); };
            const at::Tensor want = naive::naive_ascc(d(filters), d(pos), d(extents), d(features), e.index, d(imp),
                                                      e.row_splits, align, mapping, interp);
            const double tol = T == at::kFloat ? 1e-5 : 1e-12;
            const double err =
                (got.sizes() == want.sizes() && got.scalar_type() == T) ? rel_err(got, want) : 1e300;
            ++cases;
            if (!(err <= tol)) {
              std::ostringstream s;
              s << mapping << " " << interp << " align_corners=" << align << " neighbors_importance=" << nb_imp
                << " extents " << extents_kind_name(ext_kind) << " index " << (int32 ? "int32" : "int64") << " "
                << (T == at::kFloat ? "float32" : "float64") << ": relative error " << err << " > " << tol;
              failures.push_back(s.str());
            }
          }
  std::ostringstream msg;
  msg << failures.size() << " of " << cases << " cases failed";
  for (size_t i = 0; i < failures.size() && i < 25; ++i) msg << "\n  " << failures[i];
  INFO(msg.str());
  CHECK(failures.empty());
  CHECK(edges > 50 * cases);
}

// |sum_i out_i| / sum_i |out_i| per channel (max over channels) of the ASCC with a full antisymmetric kernel.
struct Momentum {
  double op, reference;
  int64_t edges;
};

Momentum momentum(std::array<int64_t, 3> kernel, at::ScalarType T, const std::string& mapping,
                  const std::string& interp, uint64_t seed) {
  at::manual_seed(seed);
  const int dims = kernel[0] == 1 ? 2 : 3;
  const int64_t N = dims == 2 ? 60 : 80, Cin = 4, Cout = 3;
  const double radius = dims == 2 ? 0.2 : 0.3;
  const at::Tensor pos = random_points(N, dims).to(T);
  const at::Tensor half = at::randn({kernel[0], kernel[1] / 2, kernel[2], Cin, Cout}, f64()).to(T);
  const at::Tensor filters = naive::full_kernel_from_half(half);
  const at::Tensor features = at::randn({N, Cin}, f64()).to(T);
  const dmcf::ops::Neighbors nb = dmcf::ops::radius_search(pos, pos, radius, true, true);
  const at::Tensor window = naive::window_peak(nb.distances / (radius * radius));
  const at::Tensor ext = at::full({1, 1}, 2 * radius, f64()).to(T);
  auto ratio = [](const at::Tensor& out) {
    const at::Tensor o = out.to(at::kDouble);
    return (o.sum(0).abs() / o.abs().sum(0)).max().item<double>();
  };
  const at::Tensor out = dmcf::ops::ascc(filters, pos, ext, features, nb.index, window, nb.row_splits, true, mapping,
                                         interp);
  const at::Tensor ref =
      naive::naive_ascc(filters, pos, ext, features, nb.index, window, nb.row_splits, true, mapping, interp);
  return {ratio(out), ratio(ref), nb.index.size(0)};
}

}  // namespace

TEST_CASE("ascc matches naive - 2D kernel 1x4x4", "[ops]") { ascc_sweep({1, 4, 4}, 201); }
TEST_CASE("ascc matches naive - 2D kernel 1x8x8", "[ops]") { ascc_sweep({1, 8, 8}, 202); }
TEST_CASE("ascc matches naive - 3D kernel 3x3x3", "[ops]") { ascc_sweep({3, 3, 3}, 203); }
TEST_CASE("ascc matches naive - 3D kernel 2x3x4", "[ops]") { ascc_sweep({2, 3, 4}, 204); }

TEST_CASE("ascc conserves momentum with an antisymmetric kernel", "[ops]") {
  struct Setting {
    std::array<int64_t, 3> kernel;
    const char* mapping;
    const char* interp;
  };
  const std::vector<Setting> settings = {
      {{1, 8, 8}, "ball_to_cube_volume_preserving", "linear"},  // the reference 2D configuration
      {{6, 6, 6}, "ball_to_cube_volume_preserving", "linear"},  // the reference 3D configuration
      {{1, 4, 4}, "ball_to_cube_radial", "linear_border"},
      {{4, 4, 4}, "identity", "linear"},
      {{2, 4, 3}, "ball_to_cube_radial", "linear"},
      {{1, 6, 5}, "identity", "linear_border"},
  };
  uint64_t seed = 301;
  for (const auto& s : settings)
    for (at::ScalarType T : {at::kFloat, at::kDouble}) {
      const Momentum m = momentum(s.kernel, T, s.mapping, s.interp, seed++);
      const double tol = T == at::kFloat ? 1e-6 : 1e-12;
      INFO("kernel [" << s.kernel[0] << "," << s.kernel[1] << "," << s.kernel[2] << "] " << s.mapping << " "
                      << s.interp << " " << (T == at::kFloat ? "float32" : "float64") << ": |sum out|/sum|out| op "
                      << m.op << ", naive " << m.reference << ", " << m.edges << " edges");
      CHECK(m.edges > 100);
      CHECK(m.op <= tol);
      CHECK(m.reference <= tol);  // the reference must conserve it too
    }
}

TEST_CASE("ascc - full kernel from a half kernel is point-antisymmetric", "[ops]") {
  at::manual_seed(5);
  for (std::array<int64_t, 3> k : {std::array<int64_t, 3>{1, 8, 8}, {6, 6, 6}, {3, 4, 5}}) {
    const at::Tensor half = at::randn({k[0], k[1] / 2, k[2], 2, 3}, f64());
    const at::Tensor full = naive::full_kernel_from_half(half);
    REQUIRE(full.sizes() == at::IntArrayRef({k[0], k[1], k[2], 2, 3}));
    // K[D-1-z, H-1-y, W-1-x] = -K[z, y, x], element by element.
    auto a = full.accessor<double, 5>();
    double worst = 0.0;
    for (int64_t z = 0; z < k[0]; ++z)
      for (int64_t y = 0; y < k[1]; ++y)
        for (int64_t x = 0; x < k[2]; ++x)
          for (int64_t i = 0; i < 2; ++i)
            for (int64_t o = 0; o < 3; ++o)
              worst = std::max(worst, std::abs(a[k[0] - 1 - z][k[1] - 1 - y][k[2] - 1 - x][i][o] + a[z][y][x][i][o]));
    CHECK(worst == 0.0);
    // The upper half (y >= H/2) is the parameter itself.
    CHECK(at::equal(full.slice(1, k[1] / 2, k[1]), half));
  }
}

TEST_CASE("ascc - a lone particle and empty inputs give zeros", "[ops]") {
  at::manual_seed(6);
  const at::Tensor w = at::randn({1, 4, 4, 2, 3});
  SECTION("lone particle") {
    const at::Tensor pos = at::tensor(std::vector<float>{0.5f, 0.5f, 0.0f}).view({1, 3});
    const dmcf::ops::Neighbors nb = dmcf::ops::radius_search(pos, pos, 0.1, true, true);
    const at::Tensor out = dmcf::ops::ascc(w, pos, at::full({1, 1}, 0.2), at::randn({1, 2}), nb.index,
                                           empty_importance(), nb.row_splits, true, "ball_to_cube_volume_preserving",
                                           "linear");
    REQUIRE(out.sizes() == at::IntArrayRef({1, 3}));
    CHECK(out.abs().max().item<float>() == 0.0f);
  }
  SECTION("no particles") {
    const at::Tensor out =
        dmcf::ops::ascc(w, at::zeros({0, 3}), at::full({1, 1}, 0.2), at::zeros({0, 2}),
                        at::zeros({0}, at::TensorOptions().dtype(at::kInt)), empty_importance(), at::zeros({1}, i64()),
                        true, "ball_to_cube_volume_preserving", "linear");
    CHECK(out.sizes() == at::IntArrayRef({0, 3}));
  }
}
