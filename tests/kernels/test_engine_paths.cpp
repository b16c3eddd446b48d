// The CPU engine picks, per call, between a dense im2col, a sparse per-cell im2col, transform-first
// (every source times every kernel cell, then a gather along the edges) and the direct products of each
// corner (narrow outputs; narrow inputs into wide outputs, by row or grouped by cell). Cross-scale pairs in both
// directions and ascc with narrow and wide outputs drive the choice to each strategy; all must agree with
// the naive reference, forward and gradients, in float64.
#include <ATen/ATen.h>
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include "kernels_test_util.h"

using namespace dmcf::test;

namespace {

// The operator (run(false, w, f)) against the naive reference (run(true, w, f)) in float64: outputs and the
// gradients of sum(out * probe) for the filters w and the features f.
template <typename Run>
void check_against_naive(const at::Tensor& filters, const at::Tensor& feats, const at::Tensor& probe, Run&& run,
                         double tolerance = 1e-12) {
  at::Tensor outs[2], grads[2][2];
  for (int naive = 0; naive < 2; ++naive) {
    const at::Tensor w = filters.clone().requires_grad_(true), f = feats.clone().requires_grad_(true);
    const at::Tensor out = run(naive == 1, w, f);
    (out * probe).sum().backward();
    outs[naive] = out.detach();
    grads[naive][0] = w.grad();
    grads[naive][1] = f.grad();
  }
  CHECK(rel_err(outs[0], outs[1]) < tolerance);
  CHECK(rel_err(grads[0][0], grads[1][0]) < tolerance);
  CHECK(rel_err(grads[0][1], grads[1][1]) < tolerance);
}

// zero_every > 0: every zero_every-th edge gets importance 0 (corners of weight zero). float32: the operator
// runs in float32 (the register tiles, the fill's vector widths), the naive reference in float64.
void check_pair(const at::Tensor& out_pos, const at::Tensor& inp_pos, double radius, const std::vector<int64_t>& ks,
                int64_t cin = 3, int64_t cout = 4, int64_t zero_every = 0, bool float32 = false) {
  const auto nb = dmcf::ops::radius_search(inp_pos, out_pos, radius, false, true);
  INFO(out_pos.size(0) << " outputs from " << inp_pos.size(0) << " inputs, " << nb.index.numel() << " edges");
  REQUIRE(nb.index.numel() > 0);
  at::Tensor importance = dmcf::naive::window_poly6(nb.distances / (radius * radius));
  if (zero_every > 0)
    importance = importance * (at::arange(importance.size(0), f64()).remainder(zero_every) != 0).to(at::kDouble);
  const at::Tensor extents = at::full({1, 1}, 2 * radius, f64()), offset = at::zeros({3}, f64());
  const at::Tensor imp = at::rand({inp_pos.size(0)}, f64());
  at::manual_seed(3);
  const at::Tensor filters = at::randn({ks[0], ks[1], ks[2], cin, cout}, f64());
  const at::Tensor feats = at::randn({inp_pos.size(0), cin}, f64());
  const at::Tensor probe = at::randn({out_pos.size(0), cout}, f64());
  const auto as = [&](const at::Tensor& t) { return float32 ? t.to(at::kFloat) : t; };
  check_against_naive(
      filters, feats, probe,
      [&](bool naive, const at::Tensor& w, const at::Tensor& f) {
        return naive ? dmcf::naive::naive_cconv(w, out_pos, extents, offset, inp_pos, f, imp, nb.index, importance,
                                                nb.row_splits, true, "ball_to_cube_volume_preserving", false, "linear")
                     : dmcf::ops::cconv(as(w), as(out_pos), as(extents), as(offset), as(inp_pos), as(f), as(imp),
                                        nb.index, as(importance), nb.row_splits, true,
                                        "ball_to_cube_volume_preserving", false, "linear")
                           .to(at::kDouble);
      },
      float32 ? 2e-5 : 1e-12);
}

// ascc (pair features f_i + f_j).
void check_ascc(const at::Tensor& pos, double radius, const std::vector<int64_t>& ks, int64_t cin, int64_t cout) {
  const auto nb = dmcf::ops::radius_search(pos, pos, radius, true, true);
  INFO(pos.size(0) << " points, " << nb.index.numel() << " edges, " << cin << " -> " << cout);
  REQUIRE(nb.index.numel() > 0);
  const at::Tensor window = dmcf::naive::window_peak(nb.distances / (radius * radius));
  const at::Tensor extents = at::full({1, 1}, 2 * radius, f64());
  at::manual_seed(4);
  const at::Tensor filters = at::randn({ks[0], ks[1], ks[2], cin, cout}, f64());
  const at::Tensor feats = at::randn({pos.size(0), cin}, f64());
  const at::Tensor probe = at::randn({pos.size(0), cout}, f64());
  check_against_naive(filters, feats, probe, [&](bool naive, const at::Tensor& w, const at::Tensor& f) {
    const auto op = naive ? dmcf::naive::naive_ascc : dmcf::ops::ascc;
    return op(w, pos, extents, f, nb.index, window, nb.row_splits, true, "ball_to_cube_volume_preserving", "linear");
  });
}

}  // namespace

TEST_CASE("engine strategies: ascc with narrow outputs (direct, transform-first) and wide ones (im2col)", "[ops]") {
  at::manual_seed(62);
  const at::Tensor pos2 = random_points(2000, 2), pos3 = random_points(800, 3);
  check_ascc(pos2, 0.06, {1, 8, 8}, 16, 2);
  check_ascc(pos2, 0.06, {1, 8, 8}, 32, 2);  // DMCF's widths: direct, fixed-size loops
  check_ascc(pos2, 0.06, {1, 8, 8}, 8, 16);
  check_ascc(pos2, 0.06, {1, 8, 8}, 5, 16);  // a width the fill has no fixed-size loop for
  check_ascc(pos3, 0.25, {4, 4, 4}, 8, 3);
  check_ascc(pos3, 0.25, {4, 4, 4}, 4, 16);
  // Feature gradients that add into the sources' part (ascc's backward): 4 -> 16 direct into wide outputs,
  // 8 -> 32 grouped by cell.
  check_ascc(pos2, 0.06, {1, 8, 8}, 16, 4);
  check_ascc(pos2, 0.06, {1, 8, 8}, 32, 8);
}

TEST_CASE("engine strategies: coarse-to-fine and fine-to-coarse convolutions match the naive reference", "[ops]") {
  at::manual_seed(61);
  const at::Tensor fine2 = random_points(3000, 2), coarse2 = random_points(40, 2);
  // Many rows, few sources, wide filters: transform-first forward (narrow ones: the direct products).
  check_pair(fine2, coarse2, 0.3, {1, 8, 8}, 16, 16);
  check_pair(fine2, coarse2, 0.3, {1, 8, 8});
  // Few rows, many sources: dense forward; transform-first feature gradient, by-source filter gradient.
  check_pair(coarse2, fine2, 0.3, {1, 8, 8}, 16, 16);
  check_pair(coarse2, fine2, 0.3, {1, 8, 8}, 7, 8);  // dense, DMCF's fluid features (a fixed-size fill of 7)
  // Fine-to-coarse with DMCF's widths: the fill sums runs of edges in registers (the dense im2col, narrow
  // outputs too: few rows of many edges).
  check_pair(coarse2, fine2, 0.3, {1, 8, 8}, 32, 16);
  check_pair(coarse2, fine2, 0.3, {1, 8, 8}, 24, 4);
  check_pair(coarse2, fine2, 0.3, {1, 8, 8}, 8, 4);
  check_pair(fine2, fine2, 0.02, {1, 8, 8}, 11, 16);  // DMCF's preprocessing: fluid and boundary features side by side
  check_pair(fine2, fine2, 0.02, {1, 8, 8});   // scale 0, narrow: the direct products
  check_pair(fine2, fine2, 0.02, {1, 8, 8}, 16, 8);  // the same with widths the fill has fixed-size loops for
  check_pair(fine2, fine2, 0.02, {1, 8, 8}, 16, 16, 3);  // sparse, with corners of weight zero
  check_pair(coarse2, fine2, 0.3, {1, 8, 8}, 16, 16, 3);  // dense, the same
  const at::Tensor mid2 = random_points(700, 2);
  check_pair(fine2, mid2, 0.07, {1, 8, 8}, 4, 16);  // the direct products into wide outputs (32 KB of filters)
  check_pair(fine2, mid2, 0.07, {1, 8, 8}, 8, 32);  // the corners grouped by cell
  const at::Tensor fine3 = random_points(1500, 3), coarse3 = random_points(30, 3);
  check_pair(fine3, coarse3, 0.45, {3, 4, 4});
  check_pair(coarse3, fine3, 0.45, {3, 4, 4});
  check_pair(coarse3, fine3, 0.45, {3, 4, 4}, 8, 16);  // runs of 8 corners per edge
}

TEST_CASE("engine strategies in float32 (register tiles, cell masks, fill widths) match the naive reference", "[ops]") {
  at::manual_seed(67);
  const at::Tensor fine2 = random_points(3000, 2), coarse2 = random_points(40, 2), mid2 = random_points(700, 2);
  check_pair(coarse2, fine2, 0.3, {1, 8, 8}, 32, 16, 0, true);     // fine-to-coarse: runs, dense, 16-wide tiles
  check_pair(coarse2, fine2, 0.3, {1, 8, 8}, 24, 32, 3, true);     // the same, 32 wide, zero weights
  check_pair(mid2, mid2, 0.08, {1, 8, 8}, 32, 32, 0, true);        // one scale: a corner at a time, dense
  check_pair(mid2, mid2, 0.08, {1, 8, 8}, 24, 16, 0, true);
  check_pair(fine2, coarse2, 0.3, {1, 8, 8}, 8, 32, 0, true);      // coarse-to-fine
  check_pair(fine2, fine2, 0.02, {1, 8, 8}, 16, 16, 0, true);      // sparse im2col
  // Coarse-to-fine with narrow inputs, a dozen sources a row: the direct products into wide outputs (filters
  // in L1), forward; the fine-to-coarse ones' feature gradient (4 -> 32 over the inverted lists).
  check_pair(fine2, mid2, 0.07, {1, 8, 8}, 4, 32, 0, true);
  check_pair(fine2, mid2, 0.07, {1, 8, 8}, 8, 16, 3, true);  // zero weights
  check_pair(mid2, fine2, 0.07, {1, 8, 8}, 32, 4, 0, true);
  check_pair(mid2, fine2, 0.07, {1, 8, 8}, 24, 4, 0, true);  // the gradient 4 -> 24 (DMCF's layer 1)
  // 8 -> 32 (64 KB of filters): the corners grouped by cell, forward, with zero weights, and as the gradient
  // of fine-to-coarse 32 -> 8.
  check_pair(fine2, mid2, 0.07, {1, 8, 8}, 8, 32, 0, true);
  check_pair(fine2, mid2, 0.07, {1, 8, 8}, 8, 32, 5, true);
  check_pair(mid2, fine2, 0.07, {1, 8, 8}, 32, 8, 0, true);
  const at::Tensor fine3 = random_points(1500, 3), coarse3 = random_points(30, 3), mid3 = random_points(300, 3);
  check_pair(coarse3, fine3, 0.45, {3, 4, 4}, 8, 16, 0, true);     // 3D, 8 corners an edge
  check_pair(fine3, mid3, 0.16, {3, 4, 4}, 4, 16, 0, true);        // 3D, the direct products into wide outputs
}

TEST_CASE("engine strategies: with given corners, each refuses a bad neighbour index or corner cell", "[ops]") {
  // The engine checks these values itself when corners are given (in the im2col's fill as it reads them, before
  // the direct and transform-first products): corrupt the last edge, a middle one, or the last corner.
  at::manual_seed(68);
  const at::Tensor fine2 = random_points(3000, 2), coarse2 = random_points(40, 2), mid2 = random_points(700, 2);
  struct Case {
    const char* path;
    at::Tensor out, inp;
    double radius;
    int64_t cin, cout;
  };
  // The strategies these shapes take (seen with a temporary print in apply()).
  const std::vector<Case> cases = {{"transform-first", fine2, coarse2, 0.3, 16, 16},
                                   {"dense im2col", coarse2, fine2, 0.3, 16, 16},
                                   {"dense im2col, a corner at a time (3 channels)", coarse2, fine2, 0.3, 3, 16},
                                   {"direct", fine2, fine2, 0.02, 3, 4},
                                   {"direct into wide outputs", fine2, mid2, 0.07, 4, 16},
                                   {"grouped by cell", fine2, mid2, 0.07, 8, 32},
                                   {"sparse im2col", fine2, fine2, 0.02, 16, 8}};
  for (const auto dtype : {at::kDouble, at::kFloat})
    for (const Case& c : cases) {
      INFO(c.path << (dtype == at::kFloat ? " float32" : " float64"));
      const auto opts = at::TensorOptions().dtype(dtype);
      const at::Tensor out = c.out.to(dtype), inp = c.inp.to(dtype);
      const auto nb = dmcf::ops::radius_search(inp, out, c.radius, false, true);
      const at::Tensor importance = dmcf::naive::window_poly6(nb.distances / (c.radius * c.radius));
      const at::Tensor extents = at::full({1, 1}, 2 * c.radius, opts), offset = at::zeros({3}, opts);
      const at::Tensor none = at::empty({0}, opts);
      const auto corners = dmcf::ops::conv_corners({1, 8, 8}, out, extents, offset, inp, none, nb.index, importance,
                                                   nb.row_splits, true, "ball_to_cube_volume_preserving", false,
                                                   "linear");
      const at::Tensor filters = at::randn({1, 8, 8, c.cin, c.cout}, opts);
      const at::Tensor feats = at::randn({inp.size(0), c.cin}, opts);
      const auto call = [&](const at::Tensor& index, const at::Tensor& cells) {
        return dmcf::ops::cconv(filters, out, extents, offset, inp, feats, none, index, importance, nb.row_splits,
                                true, "ball_to_cube_volume_preserving", false, "linear",
                                dmcf::ops::Corners{cells, corners.weights});
      };
      const int64_t edges = nb.index.size(0);
      REQUIRE(edges > 100);
      CHECK(call(nb.index, corners.cells).size(0) == out.size(0));
      for (const int64_t e : {edges - 1, edges / 2})
        for (const int64_t bad : {inp.size(0), int64_t(-1)}) {
          at::Tensor index = nb.index.clone();
          index[e] = bad;
          CHECK_THROWS_WITH(call(index, corners.cells),
                            Catch::Contains("neighbors_index") && Catch::Contains("values in [0, "));
        }
      at::Tensor cells = corners.cells.clone();
      cells.view({-1})[cells.numel() - 1] = 64;
      CHECK_THROWS_WITH(call(nb.index, cells), Catch::Contains("corner_cells") && Catch::Contains("values in [0, 64)"));
      // No output channels: the engine reads nothing, the argument checks still read the values.
      at::Tensor index = nb.index.clone();
      index[edges - 1] = inp.size(0);
      CHECK_THROWS_WITH(dmcf::ops::cconv(at::randn({1, 8, 8, c.cin, 0}, opts), out, extents, offset, inp, feats, none,
                                         index, importance, nb.row_splits, true, "ball_to_cube_volume_preserving",
                                         false, "linear", dmcf::ops::Corners{corners.cells, corners.weights}),
                        Catch::Contains("neighbors_index") && Catch::Contains("values in [0, "));
    }
}
