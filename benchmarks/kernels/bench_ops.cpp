// Operator benchmark: forward and backward of cconv / ascc on the four reference workloads, side
// by side in one run with (1) the naive LibTorch composition (im2col filled by index_add, then mm) and (2)
// torch::mm of the equivalent dense GEMM [No, K*Cin] x [K*Cin, Cout]; and the radius search, uniform grid
// against the nanoflann KD-tree. Prints a Markdown table of medians and ratios.
//
//   build/bin/bench_ops [--threads N] [--reps R]
#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <omp.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "cpu/neighbor_search.h"
#include "dmcf/ops.h"
#include "median_ms.h"
#include "support/naive_ops.h"

namespace {

int g_reps = 10;

double time_ms(const std::function<void()>& fn) { return dmcf::bench::median_ms(fn, g_reps); }

// An nx x ny x nz lattice at `spacing` with uniform jitter of +-jitter*spacing per axis.
at::Tensor jittered_lattice(int64_t nx, int64_t ny, int64_t nz, double spacing, double jitter) {
  const at::Tensor g =
      at::stack(at::meshgrid({at::arange(nx), at::arange(ny), at::arange(nz)}, "ij"), -1).reshape({-1, 3}).to(at::kFloat);
  return g * spacing + (at::rand(g.sizes()) * 2 - 1) * (jitter * spacing);
}

// n points uniform in [0,1]^2 on the plane z = 0.
at::Tensor uniform_square(int64_t n) {
  at::Tensor p = at::rand({n, 3});
  p.select(1, 2).zero_();
  return p;
}

struct Workload {
  std::string name;
  at::Tensor out_pos, inp_pos;
  double radius;
  std::vector<int64_t> kernel;  // D, H, W
  int64_t cin, cout;
  bool ascc;
};

struct Row {
  std::string name;
  double edges_per_row, fwd, bwd, naive_fwd, gemm;
};

Row run(const Workload& w) {
  const auto fopt = at::TensorOptions().dtype(at::kFloat);
  const auto nb = dmcf::ops::radius_search(w.inp_pos, w.out_pos, w.radius, /*ignore_query_point=*/w.ascc, true);
  const at::Tensor q = nb.distances / (w.radius * w.radius);
  const at::Tensor importance = w.ascc ? dmcf::naive::window_peak(q) : dmcf::naive::window_poly6(q);
  const at::Tensor filters = at::rand({w.kernel[0], w.kernel[1], w.kernel[2], w.cin, w.cout}, fopt) * 0.1 - 0.05;
  const at::Tensor feat = at::randn({w.inp_pos.size(0), w.cin}, fopt);
  const at::Tensor extents = at::full({1, 1}, 2 * w.radius, fopt);
  const at::Tensor offset = at::zeros({3}, fopt), none = at::empty({0}, fopt);
  const int64_t no = w.out_pos.size(0), kc = w.kernel[0] * w.kernel[1] * w.kernel[2] * w.cin;
  const at::Tensor grad = at::randn({no, w.cout}, fopt);
  const std::string mapping = "ball_to_cube_volume_preserving";

  Row r;
  r.name = w.name;
  r.edges_per_row = double(nb.index.numel()) / double(no);
  if (w.ascc) {
    r.fwd = time_ms([&] {
      dmcf::ops::ascc(filters, w.out_pos, extents, feat, nb.index, importance, nb.row_splits, true, mapping, "linear");
    });
    r.bwd = time_ms([&] {
      dmcf::ops::ascc_backward(grad, filters, w.out_pos, extents, feat, nb.index, importance, nb.row_splits, true,
                               mapping, "linear", true, true);
    });
    r.naive_fwd = time_ms([&] {
      dmcf::naive::naive_ascc(filters, w.out_pos, extents, feat, nb.index, importance, nb.row_splits, true, mapping,
                              "linear");
    });
  } else {
    r.fwd = time_ms([&] {
      dmcf::ops::cconv(filters, w.out_pos, extents, offset, w.inp_pos, feat, none, nb.index, importance, nb.row_splits,
                       true, mapping, false, "linear");
    });
    r.bwd = time_ms([&] {
      dmcf::ops::cconv_backward(grad, filters, w.out_pos, extents, offset, w.inp_pos, feat, none, nb.index, importance,
                                nb.row_splits, true, mapping, false, "linear", true, true);
    });
    r.naive_fwd = time_ms([&] {
      dmcf::naive::naive_cconv(filters, w.out_pos, extents, offset, w.inp_pos, feat, none, nb.index, importance,
                               nb.row_splits, true, mapping, false, "linear");
    });
  }
  const at::Tensor a = at::randn({no, kc}, fopt), b = at::randn({kc, w.cout}, fopt);
  r.gemm = time_ms([&] { at::mm(a, b); });
  return r;
}

void bench_radius_search(const at::Tensor& pts, double radius) {
  const float* p = pts.data_ptr<float>();
  const int64_t n = pts.size(0);
  std::vector<int64_t> splits(n + 1);
  std::vector<int32_t> index;
  std::vector<float> dist;
  auto alloc = [&](int64_t e) {
    index.resize(e);
    dist.resize(e);
    return std::make_pair(index.data(), dist.data());
  };
  const double grid = time_ms([&] {
    dmcf::cpu::radius_search<float>(p, n, p, n, float(radius), false, splits.data(), alloc,
                                    dmcf::cpu::SearchMethod::Grid);
  });
  const double tree = time_ms([&] {
    dmcf::cpu::radius_search<float>(p, n, p, n, float(radius), false, splits.data(), alloc,
                                    dmcf::cpu::SearchMethod::KDTree);
  });
  const double op = time_ms([&] { dmcf::ops::radius_search(pts, pts, radius, false, true); });
  std::printf("\nradius search, workload (a) (%lld points, radius %g, %lld edges):\n\n", (long long)n, radius,
              (long long)index.size());
  std::printf("| method | ms | target |\n|---|---|---|\n");
  std::printf("| uniform grid | %.3f | < 3 ms |\n| nanoflann KD-tree | %.3f | |\n| dmcf::radius_search (auto) | %.3f | < 3 ms |\n",
              grid, tree, op);
}

}  // namespace

int main(int argc, char** argv) {
  int threads = 2;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--threads") && i + 1 < argc)
      threads = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--reps") && i + 1 < argc)
      g_reps = std::max(1, std::atoi(argv[++i]));
    else {
      std::fprintf(stderr, "usage: bench_ops [--threads N] [--reps R]\n");
      return 2;
    }
  }
  at::set_num_threads(threads);
  omp_set_num_threads(threads);
  at::manual_seed(0);

  // (a) 15k points uniform in [0,1]^2 (mean spacing ~0.008), radius 0.01: ~5.7 neighbours per point.
  const at::Tensor fine = uniform_square(15000);
  // (b) 1k outputs uniform over the same square.
  const at::Tensor coarse = uniform_square(1000);
  // (c) 6k points at spacing 0.05 (20 x 20 x 15), radius 0.1.
  const at::Tensor cube = jittered_lattice(20, 20, 15, 0.05, 0.1);
  const std::vector<Workload> workloads = {
      {"(a) 2D scale-0, 32->32", fine, fine, 0.01, {1, 8, 8}, 32, 32, false},
      {"(b) 2D cross-scale, 16->32", coarse, fine, 0.08, {1, 8, 8}, 16, 32, false},
      {"(c) 3D, 32->32", cube, cube, 0.1, {4, 4, 4}, 32, 32, false},
      {"(d) ascc on (a), 32->2", fine, fine, 0.01, {1, 8, 8}, 32, 2, true},
  };
  std::printf("dmcf operator benchmark: float32, %d threads, median of %d runs (ms)\n\n", threads, g_reps);
  std::printf("| workload | edges/row | forward | backward | naive fwd | dense GEMM | naive/ours (>= 10) | fwd/GEMM | bwd/fwd (<= 3) |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  for (const auto& w : workloads) {
    const Row r = run(w);
    std::printf("| %s | %.1f | %.3f | %.3f | %.3f | %.3f | %.1f | %.2f | %.2f |\n", r.name.c_str(), r.edges_per_row,
                r.fwd, r.bwd, r.naive_fwd, r.gemm, r.naive_fwd / r.fwd, r.fwd / r.gemm, r.bwd / r.fwd);
    std::fflush(stdout);
  }
  bench_radius_search(fine, 0.01);
  return 0;
}
