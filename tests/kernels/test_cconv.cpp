// dmcf::ops::cconv against the naive reference (every option combination) and against conv3d (cconv.md 1.6).
#include <ATen/ATen.h>
#include <catch2/catch.hpp>
#include <torch/autograd.h>

#include <sstream>
#include <string>
#include <tuple>

#include "cpu/tiled_gemm.h"
#include "kernels_test_util.h"

using namespace dmcf::test;
namespace naive = dmcf::naive;

namespace {

struct SweepCase {
  std::array<int64_t, 3> kernel;  // D, H, W
  std::string mapping, interpolation;
  bool align_corners = false, normalize = false, inp_importance = false, nb_importance = false;
  int extents_kind = 0;
  bool index_int32 = false, nonzero_offset = false, same_points = false;
  at::ScalarType dtype = at::kFloat;

  std::string describe() const {
    std::ostringstream s;
    s << "kernel [" << kernel[0] << "," << kernel[1] << "," << kernel[2] << "] " << mapping << " " << interpolation
      << " align_corners=" << align_corners << " normalize=" << normalize << " inp_importance=" << inp_importance
      << " neighbors_importance=" << nb_importance << " extents " << extents_kind_name(extents_kind)
      << " index " << (index_int32 ? "int32" : "int64") << " offset " << (nonzero_offset ? "random" : "zero")
      << (same_points ? " inp=out" : " inp!=out") << " " << (dtype == at::kFloat ? "float32" : "float64");
    return s.str();
  }
};

// Relative error of one case; cin/cout small, tens of points. The reference runs in float64 on the same
// (rounded) inputs.
double run_case(const SweepCase& c, int64_t* num_edges) {
  const int dims = c.kernel[0] == 1 ? 2 : 3;
  const int64_t Ni = dims == 2 ? 30 : 45, No = c.same_points ? Ni : 24;
  const int64_t Cin = 3, Cout = 2;
  const double base_extent = 0.5, radius = 0.33;  // some neighbours lie beyond the filter's radius 0.25
  const at::ScalarType T = c.dtype;

  // Inputs in the test dtype first, so the float64 reference sees exactly the same values.
  const at::Tensor inp = random_points(Ni, dims).to(T);
  const at::Tensor out = c.same_points ? inp : random_points(No, dims).to(T);
  const at::Tensor extents = make_extents(c.extents_kind, No, base_extent, 0.1).to(T);
  const at::Tensor offset = c.nonzero_offset ? (at::rand({3}, f64()) - 0.5).to(T) : at::zeros({3}, f64()).to(T);
  const at::Tensor features = at::randn({Ni, Cin}, f64()).to(T);
  const at::Tensor filters =
      at::randn({c.kernel[0], c.kernel[1], c.kernel[2], Cin, Cout}, f64()).to(T);

  EdgeList e = brute_force_neighbors(inp, out, radius, false);
  {
    const at::Tensor rel = inp.to(at::kDouble).index_select(0, e.index) - out.to(at::kDouble).index_select(0, e.rows);
    const at::Tensor ext = naive::expand_extents(extents.to(at::kDouble), No).index_select(0, e.rows);
    e = filter_edges(e,
                     well_conditioned_edges(rel, ext, c.kernel, c.align_corners, offset, c.mapping, c.interpolation),
                     No);
  }
  const int64_t E = e.index.size(0);
  *num_edges = E;
  const at::Tensor inp_imp = c.inp_importance ? (0.5 + at::rand({Ni}, f64())).to(T) : empty_importance(T);
  const at::Tensor nb_imp = c.nb_importance ? (0.5 + at::rand({E}, f64())).to(T) : empty_importance(T);
  const at::Tensor index = c.index_int32 ? e.index.to(at::kInt) : e.index;

  const at::Tensor got = dmcf::ops::cconv(filters, out, extents, offset, inp, features, inp_imp, index, nb_imp,
                                          e.row_splits, c.align_corners, c.mapping, c.normalize, c.interpolation);
  auto d = [](const at::Tensor& t) { return t.to(at::kDouble); };
  const at::Tensor want = naive::naive_cconv(d(filters), d(out), d(extents), d(offset), d(inp), d(features),
                                             d(inp_imp), e.index, d(nb_imp), e.row_splits, c.align_corners, c.mapping,
                                             c.normalize, c.interpolation);
  if (got.sizes() != want.sizes() || got.scalar_type() != T) return 1e300;
  return rel_err(got, want);
}

void sweep(std::array<int64_t, 3> kernel, uint64_t seed) {
  at::manual_seed(seed);
  Rng rng(static_cast<uint32_t>(seed));
  std::vector<std::string> failures;
  int cases = 0;
  int64_t edges = 0;
  for (at::ScalarType T : {at::kFloat, at::kDouble})
    for (const auto& mapping : all_mappings())
      for (const auto& interp : all_interpolations())
        for (bool align : {false, true})
          for (bool normalize : {false, true})
            for (bool inp_imp : {false, true})
              for (bool nb_imp : {false, true}) {
                SweepCase c;
                c.kernel = kernel;
                c.mapping = mapping;
                c.interpolation = interp;
                c.align_corners = align;
                c.normalize = normalize;
                c.inp_importance = inp_imp;
                c.nb_importance = nb_imp;
                c.extents_kind = rng.pick(4);
                c.index_int32 = rng.coin();
                c.nonzero_offset = rng.pick(4) != 0;
                c.same_points = rng.pick(3) == 0;
                c.dtype = T;
                const double tol = T == at::kFloat ? 1e-5 : 1e-12;
                int64_t ne = 0;
                const double err = run_case(c, &ne);
                edges += ne;
                ++cases;
                if (!(err <= tol)) {
                  std::ostringstream s;
                  s << c.describe() << ": relative error " << err << " > " << tol;
                  failures.push_back(s.str());
                }
              }
  std::ostringstream msg;
  msg << failures.size() << " of " << cases << " cases failed (" << edges << " edges in all)";
  for (size_t i = 0; i < failures.size() && i < 25; ++i) msg << "\n  " << failures[i];
  INFO(msg.str());
  CHECK(failures.empty());
  CHECK(edges > 50 * cases);  // the sweep really exercised neighbourhoods
}

}  // namespace

TEST_CASE("cconv matches naive - 2D kernel 1x4x4", "[ops]") { sweep({1, 4, 4}, 101); }
TEST_CASE("cconv matches naive - 2D kernel 1x5x5", "[ops]") { sweep({1, 5, 5}, 102); }
TEST_CASE("cconv matches naive - 3D kernel 3x3x3", "[ops]") { sweep({3, 3, 3}, 103); }
TEST_CASE("cconv matches naive - 3D kernel 4x4x4", "[ops]") { sweep({4, 4, 4}, 104); }
TEST_CASE("cconv matches naive - 3D kernel 2x3x4", "[ops]") { sweep({2, 3, 4}, 105); }

TEST_CASE("cconv - a size-1 kernel axis ignores that coordinate", "[ops]") {
  // Kernel [1,4,4] on 3D points, aligned corners: the z axis maps to cell 0 with weight 1. With the identity
  // mapping (separable per axis) the result must equal the one for the points projected onto z = 0; for
  // every mapping it must match the reference. (Without aligned corners see test_size_one_axes.cpp.)
  at::manual_seed(7);
  const at::Tensor inp = random_points(40, 3).to(at::kFloat), out = random_points(20, 3).to(at::kFloat);
  EdgeList e = brute_force_neighbors(inp, out, 0.3, false);
  const at::Tensor filters = at::randn({1, 4, 4, 2, 3});
  const at::Tensor features = at::randn({40, 2});
  const at::Tensor ext = at::full({1, 1}, 0.6);
  const at::Tensor flat = at::tensor(std::vector<float>{1.0f, 1.0f, 0.0f});
  for (const auto& mapping : all_mappings())
    for (const auto& interp : all_interpolations()) {
      INFO(mapping << " " << interp);
      const at::Tensor got = dmcf::ops::cconv(filters, out, ext, at::zeros({3}), inp, features, empty_importance(),
                                              e.index, empty_importance(), e.row_splits, true, mapping, false, interp);
      const at::Tensor want = naive::naive_cconv(
          filters.to(at::kDouble), out.to(at::kDouble), ext.to(at::kDouble), at::zeros({3}, f64()),
          inp.to(at::kDouble), features.to(at::kDouble), empty_importance(at::kDouble), e.index,
          empty_importance(at::kDouble), e.row_splits, true, mapping, false, interp);
      DMCF_CHECK_CLOSE(got, want, 1e-5);
      if (mapping == "identity") {
        const at::Tensor projected =
            dmcf::ops::cconv(filters, out * flat, ext, at::zeros({3}), inp * flat, features, empty_importance(),
                             e.index, empty_importance(), e.row_splits, true, mapping, false, interp);
        DMCF_CHECK_CLOSE(got, projected, 1e-6);
      }
    }
}

// ---------------------------------------------------------------------------------------------------------
// conv3d oracle (cconv.md 1.6). Identity mapping, nearest neighbour, integer lattice points and extent = S
// (voxels) per axis. Then u = p / S and, with align_corners false and offset o,
//   c = p + o + floor(S/2) - (S even ? 1/2 : 0);
// offset 0 for odd S and 1/2 for even S gives the cell k = p + h, h = floor(S/2), for p in [-h, S-1-h].
// Hence out[x_o] = sum_k W[k]^T f(x_o + k - h): a cross-correlation, i.e. at::conv3d with
// weight[co, ci, kz, ky, kx] = filters[kz, ky, kx, ci, co] over the zero-padded voxel grid.
namespace {

void conv3d_oracle(std::array<int64_t, 3> kernel_dhw, at::ScalarType T, uint64_t seed) {
  at::manual_seed(seed);
  const int64_t S[3] = {kernel_dhw[2], kernel_dhw[1], kernel_dhw[0]};  // x, y, z
  const int64_t G[3] = {6, 5, kernel_dhw[0] == 1 ? 1 : 4};           // lattice extent per axis (x, y, z)
  const int64_t Cin = 2, Cout = 3;
  const auto opts = at::TensorOptions().dtype(T);

  // All lattice voxels; inputs are a random ~60% subset, outputs a random ~50% subset.
  std::vector<double> all;
  for (int64_t z = 0; z < G[2]; ++z)
    for (int64_t y = 0; y < G[1]; ++y)
      for (int64_t x = 0; x < G[0]; ++x) all.insert(all.end(), {double(x), double(y), double(z)});
  const int64_t V = static_cast<int64_t>(all.size()) / 3;
  const at::Tensor lattice = at::tensor(all, f64()).view({V, 3});
  const at::Tensor inp = lattice.index_select(0, at::rand({V}, f64()).lt(0.6).nonzero().squeeze(1));
  const at::Tensor out = lattice.index_select(0, at::rand({V}, f64()).lt(0.5).nonzero().squeeze(1));
  const int64_t Ni = inp.size(0), No = out.size(0);
  REQUIRE(Ni > 0);
  REQUIRE(No > 0);

  int64_t h[3];
  double off[3];
  for (int a = 0; a < 3; ++a) {
    h[a] = S[a] / 2;
    off[a] = (S[a] % 2 == 0) ? 0.5 : 0.0;
  }
  // Neighbours: every input with p_a in [-h_a, S_a-1-h_a] on every axis (brute force).
  std::vector<int64_t> index, splits = {0};
  auto inp_a = inp.accessor<double, 2>();
  auto out_a = out.accessor<double, 2>();
  for (int64_t o = 0; o < No; ++o) {
    for (int64_t i = 0; i < Ni; ++i) {
      bool in = true;
      for (int a = 0; a < 3; ++a) {
        const double p = inp_a[i][a] - out_a[o][a];
        in = in && p >= -double(h[a]) && p <= double(S[a] - 1 - h[a]);
      }
      if (in) index.push_back(i);
    }
    splits.push_back(static_cast<int64_t>(index.size()));
  }
  const at::Tensor nb_index = at::tensor(index, i64()).to(at::kInt);
  const at::Tensor nb_splits = at::tensor(splits, i64());

  const at::Tensor filters = at::randn({kernel_dhw[0], kernel_dhw[1], kernel_dhw[2], Cin, Cout}, opts);
  const at::Tensor features = at::randn({Ni, Cin}, opts);
  const at::Tensor extents = at::tensor(std::vector<double>{double(S[0]), double(S[1]), double(S[2])}, opts).view({1, 3});
  const at::Tensor offset = at::tensor(std::vector<double>{off[0], off[1], off[2]}, opts);

  const at::Tensor got =
      dmcf::ops::cconv(filters, out.to(T), extents, offset, inp.to(T), features, empty_importance(T), nb_index,
                       empty_importance(T), nb_splits, false, "identity", false, "nearest_neighbor");

  // Dense voxel grid [1, Cin, Z, Y, X], zero-padded by P = S per axis.
  const int64_t P[3] = {S[0], S[1], S[2]};
  at::Tensor grid = at::zeros({1, Cin, G[2] + 2 * P[2], G[1] + 2 * P[1], G[0] + 2 * P[0]}, opts);
  const at::Tensor ii = inp.to(at::kLong);
  for (int64_t i = 0; i < Ni; ++i) {
    const int64_t x = ii[i][0].item<int64_t>(), y = ii[i][1].item<int64_t>(), z = ii[i][2].item<int64_t>();
    grid.select(0, 0).select(1, z + P[2]).select(1, y + P[1]).select(1, x + P[0]).copy_(features[i]);
  }
  const at::Tensor weight = filters.permute({4, 3, 0, 1, 2}).contiguous();  // [Cout, Cin, kD, kH, kW]
  const at::Tensor dense = at::conv3d(grid, weight);                      // [1, Cout, Z', Y', X']
  // out[x_o] = dense[x_o + P - h].
  at::Tensor want = at::zeros({No, Cout}, opts);
  const at::Tensor oo = out.to(at::kLong);
  for (int64_t o = 0; o < No; ++o) {
    const int64_t x = oo[o][0].item<int64_t>(), y = oo[o][1].item<int64_t>(), z = oo[o][2].item<int64_t>();
    want[o].copy_(dense.select(0, 0).select(1, z + P[2] - h[2]).select(1, y + P[1] - h[1]).select(1, x + P[0] - h[0]));
  }
  DMCF_CHECK_CLOSE(got, want, T == at::kFloat ? 1e-5 : 1e-12);
  // The oracle must hold for the naive reference as well (it validates the reference itself).
  const at::Tensor ref = naive::naive_cconv(filters, out.to(T), extents, offset, inp.to(T), features,
                                            empty_importance(T), nb_index, empty_importance(T), nb_splits, false,
                                            "identity", false, "nearest_neighbor");
  DMCF_CHECK_CLOSE(ref, want, T == at::kFloat ? 1e-5 : 1e-12);
  // Every voxel of the window is used: the test really covers the kernel.
  CHECK(nb_index.numel() > No);
}

}  // namespace

TEST_CASE("cconv equals conv3d on a lattice - identity mapping and nearest neighbour", "[ops]") {
  const std::vector<at::ScalarType> types = {at::kFloat, at::kDouble};
  SECTION("kernel [3,3,3]") { for (auto T : types) conv3d_oracle({3, 3, 3}, T, 11); }
  SECTION("kernel [4,4,4]") { for (auto T : types) conv3d_oracle({4, 4, 4}, T, 12); }
  SECTION("kernel [2,3,4]") { for (auto T : types) conv3d_oracle({2, 3, 4}, T, 13); }
  SECTION("kernel [1,5,5] (2D)") { for (auto T : types) conv3d_oracle({1, 5, 5}, T, 14); }
  SECTION("kernel [1,4,4] (2D)") { for (auto T : types) conv3d_oracle({1, 4, 4}, T, 15); }
}

TEST_CASE("cconv - linear interpolation at integer grid coordinates equals nearest neighbour", "[ops]") {
  // Kernel 4^3, extent 4, offset 1/2: c = p + 2 exactly, an integer, so linear and linear_border weights are
  // one-hot and must reproduce the nearest-neighbour result (which the conv3d oracle checks).
  at::manual_seed(21);
  std::vector<double> all;
  for (int z = 0; z < 4; ++z)
    for (int y = 0; y < 4; ++y)
      for (int x = 0; x < 4; ++x) all.insert(all.end(), {double(x), double(y), double(z)});
  const at::Tensor pts = at::tensor(all, f64()).view({64, 3});
  EdgeList e = brute_force_neighbors(pts, pts, 1.0, false);  // face neighbours and self: p in [-1, 1]
  const at::Tensor filters = at::randn({4, 4, 4, 2, 2}, f64());
  const at::Tensor features = at::randn({64, 2}, f64());
  const at::Tensor ext = at::full({1, 1}, 4.0, f64());
  const at::Tensor off = at::full({3}, 0.5, f64());
  const at::Tensor nn = dmcf::ops::cconv(filters, pts, ext, off, pts, features, empty_importance(at::kDouble),
                                         e.index, empty_importance(at::kDouble), e.row_splits, false, "identity",
                                         false, "nearest_neighbor");
  for (const char* interp : {"linear", "linear_border"}) {
    INFO(interp);
    const at::Tensor lin = dmcf::ops::cconv(filters, pts, ext, off, pts, features, empty_importance(at::kDouble),
                                            e.index, empty_importance(at::kDouble), e.row_splits, false, "identity",
                                            false, interp);
    DMCF_CHECK_CLOSE(lin, nn, 1e-12);
  }
  const at::Tensor ref = naive::naive_cconv(filters, pts, ext, off, pts, features, empty_importance(at::kDouble),
                                            e.index, empty_importance(at::kDouble), e.row_splits, false, "identity",
                                            false, "nearest_neighbor");
  DMCF_CHECK_CLOSE(nn, ref, 1e-12);
}

TEST_CASE("cconv - empty outputs or inputs or edge lists give zeros of the right shape", "[ops]") {
  at::manual_seed(3);
  const at::Tensor filters = at::randn({3, 3, 3, 2, 5});
  const at::Tensor ext = at::full({1, 1}, 0.5);
  const at::Tensor off = at::zeros({3});
  const at::Tensor none = empty_importance();
  const at::Tensor idx0 = at::zeros({0}, at::TensorOptions().dtype(at::kInt));
  SECTION("no outputs") {
    const at::Tensor inp = at::rand({7, 3}), f = at::randn({7, 2});
    const at::Tensor out = dmcf::ops::cconv(filters, at::zeros({0, 3}), ext, off, inp, f, none, idx0, none,
                                            at::zeros({1}, i64()), false, "ball_to_cube_radial", false, "linear");
    CHECK(out.sizes() == at::IntArrayRef({0, 5}));
  }
  SECTION("no inputs") {
    const at::Tensor outp = at::rand({4, 3});
    const at::Tensor out = dmcf::ops::cconv(filters, outp, ext, off, at::zeros({0, 3}), at::zeros({0, 2}), none,
                                            idx0, none, at::zeros({5}, i64()), false, "ball_to_cube_radial", true,
                                            "linear");
    REQUIRE(out.sizes() == at::IntArrayRef({4, 5}));
    CHECK(out.abs().max().item<float>() == 0.0f);
  }
  SECTION("no edges") {
    const at::Tensor outp = at::rand({4, 3}), inp = at::rand({6, 3}), f = at::randn({6, 2});
    const at::Tensor out = dmcf::ops::cconv(filters, outp, ext, off, inp, f, at::ones({6}), idx0, none,
                                            at::zeros({5}, i64()), true, "identity", true, "linear_border");
    REQUIRE(out.sizes() == at::IntArrayRef({4, 5}));
    CHECK(out.abs().max().item<float>() == 0.0f);
  }
  SECTION("some rows without neighbours are zero, normalize leaves them zero") {
    const at::Tensor outp = at::rand({3, 3}), inp = at::rand({2, 3}), f = at::randn({2, 2});
    const at::Tensor idx = at::tensor(std::vector<int64_t>{0, 1}, i64()).to(at::kInt);
    const at::Tensor rs = at::tensor(std::vector<int64_t>{0, 0, 2, 2}, i64());
    const at::Tensor ext3 = at::full({1, 1}, 4.0);  // everything inside the filter
    const at::Tensor out = dmcf::ops::cconv(filters, outp, ext3, off, inp, f, none, idx, none, rs, true,
                                            "ball_to_cube_radial", true, "linear");
    REQUIRE(out.sizes() == at::IntArrayRef({3, 5}));
    CHECK(out[0].abs().max().item<float>() == 0.0f);
    CHECK(out[2].abs().max().item<float>() == 0.0f);
    CHECK(out[1].abs().max().item<float>() > 0.0f);
  }
}

TEST_CASE("cconv and ascc - bfloat16 products are opt-in, forward only (no double backward), close to float32, "
          "and refused where the build lacks them", "[ops]") {
  struct Float32Again {  // later tests run in float32 whatever happens here
    ~Float32Again() { dmcf::ops::set_matmul_precision("float32"); }
  } restore;
  CHECK(dmcf::ops::matmul_precision() == "float32");
  CHECK_THROWS_WITH(dmcf::ops::set_matmul_precision("float16"), Catch::Contains("expected \"float32\" or"));
  if (!dmcf::cpu::bf16_gemm_available()) {
    CHECK_THROWS_WITH(dmcf::ops::set_matmul_precision("bfloat16"), Catch::Contains("AVX512-BF16"));
    CHECK(dmcf::ops::matmul_precision() == "float32");
    return;
  }
  // Dense im2cols (~60 neighbours a point), whose products the precision governs: a 2D kernel (k = 16 * 8)
  // and a 3D one of odd k (27 * 7), cconv and ascc; 16 outputs, which the tiles take.
  at::manual_seed(21);
  const at::Tensor none = empty_importance(), ext = at::full({1, 1}, 0.5), zero = at::zeros({3});
  for (const int dims : {2, 3}) {
    const at::Tensor pts = random_points(300, dims).to(at::kFloat);
    EdgeList e = brute_force_neighbors(pts, pts, dims == 2 ? 0.25 : 0.4, false);
    const int64_t cin = dims == 2 ? 8 : 7, side = dims == 2 ? 4 : 3;
    const at::Tensor filters = at::randn({dims == 2 ? 1 : side, side, side, cin, 16}),
                     features = at::randn({300, cin}), grad = at::randn({300, 16});
    const std::string mapping = "ball_to_cube_volume_preserving";
    struct Results {
      at::Tensor cconv, ascc, cconv_grads[2], ascc_grads[2];
    };
    const auto run = [&] {
      Results r;
      r.cconv = dmcf::ops::cconv(filters, pts, ext, zero, pts, features, none, e.index, none, e.row_splits, true,
                                 mapping);
      r.ascc = dmcf::ops::ascc(filters, pts, ext, features, e.index, none, e.row_splits, true, mapping, "linear");
      std::tie(r.cconv_grads[0], r.cconv_grads[1]) =
          dmcf::ops::cconv_backward(grad, filters, pts, ext, zero, pts, features, none, e.index, none, e.row_splits,
                                    true, mapping, false, "linear", true, true);
      std::tie(r.ascc_grads[0], r.ascc_grads[1]) = dmcf::ops::ascc_backward(
          grad, filters, pts, ext, features, e.index, none, e.row_splits, true, mapping, "linear", true, true);
      return r;
    };
    const Results f32 = run();
    dmcf::ops::set_matmul_precision("bfloat16");
    CHECK(dmcf::ops::matmul_precision() == "bfloat16");
    const Results bf16 = run();
    {  // a second derivative would take one term from the bfloat16 products: refused
      const at::Tensor w = filters.clone().requires_grad_(true);
      const at::Tensor outs[2] = {
          dmcf::ops::cconv(w, pts, ext, zero, pts, features, none, e.index, none, e.row_splits, true, mapping),
          dmcf::ops::ascc(w, pts, ext, features, e.index, none, e.row_splits, true, mapping, "linear")};
      for (const at::Tensor& out : outs) {
        const at::Tensor G = at::randn(out.sizes()).requires_grad_(true);
        const at::Tensor dw = torch::autograd::grad({out}, {w}, {G}, true, true)[0];
        CHECK_THROWS_WITH(torch::autograd::grad({dw.sum()}, {G}),
                          Catch::Contains("double backward") && Catch::Contains("expected matmul precision"));
      }
    }
    dmcf::ops::set_matmul_precision("float32");
    for (const auto& [name, got, want] : {std::tuple<const char*, at::Tensor, at::Tensor>{"cconv", bf16.cconv, f32.cconv},
                                          {"ascc", bf16.ascc, f32.ascc}}) {
      const double err = rel_err(got, want);
      INFO(dims << "D " << name << ": relative difference " << err);
      CHECK(err > 1e-5);  // the bfloat16 products ran
      CHECK(err < 1e-2);
    }
    for (int i = 0; i < 2; ++i) {  // the gradients stay float32
      INFO(dims << "D gradient " << i);
      CHECK(at::equal(bf16.cconv_grads[i], f32.cconv_grads[i]));
      CHECK(at::equal(bf16.ascc_grads[i], f32.ascc_grads[i]));
    }
    const Results again = run();
    CHECK(at::equal(again.cconv, f32.cconv));  // and float32 is back
    CHECK(at::equal(again.ascc, f32.ascc));
  }
}
