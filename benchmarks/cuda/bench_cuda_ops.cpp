// GPU figures for the operators, on the current CUDA device, float32 and float64, median of repeated runs after
// warm-up, each run ended by a device synchronisation: cconv / ascc forward and backward on the operator
// benchmark's workloads (benchmarks/ops/bench_ops.cpp) beside the cuBLAS GEMM of the matching dense size and
// dtype (at::mm [No, K*Cin] x [K*Cin, Cout]; the target for the dense 3D workload (c) is forward <= 2x GEMM), and
// the radius search of each workload. Needs only the operator library (tests/kernels/cuda/standalone builds it alone).
//
//   build/bin/bench_cuda_ops [--reps R]
// Exits 2 without a CUDA device.
#include <ATen/ATen.h>
#include <torch/cuda.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "cuda/gpu_timing.h"
#include "dmcf/ops.h"
#include "support/naive_ops.h"

namespace {

using dmcf::bench::cuda;
using dmcf::bench::gpu_ms;

// The operator benchmark's workloads (benchmarks/ops/bench_ops.cpp), float32 on the GPU.
at::Tensor jittered_lattice(int64_t nx, int64_t ny, int64_t nz, double spacing, double jitter) {
  const at::Tensor g =
      at::stack(at::meshgrid({at::arange(nx), at::arange(ny), at::arange(nz)}, "ij"), -1).reshape({-1, 3}).to(at::kFloat);
  return g * spacing + (at::rand(g.sizes()) * 2 - 1) * (jitter * spacing);
}

at::Tensor uniform_square(int64_t n) {
  at::Tensor p = at::rand({n, 3});
  p.select(1, 2).zero_();
  return p;
}

struct Workload {
  const char* name;
  at::Tensor out_pos, inp_pos;
  double radius;
  std::vector<int64_t> kernel;  // D, H, W
  int64_t cin, cout;
  bool ascc;
};

void bench_operator(const Workload& w, at::ScalarType dtype, int reps) {
  const auto fopt = at::TensorOptions().dtype(dtype).device(at::kCUDA);
  const at::Tensor out_pos = cuda(w.out_pos).to(dtype), inp_pos = cuda(w.inp_pos).to(dtype);
  const auto nb = dmcf::ops::radius_search(inp_pos, out_pos, w.radius, w.ascc, true);
  const at::Tensor q = nb.distances / (w.radius * w.radius);
  const at::Tensor importance = w.ascc ? dmcf::naive::window_peak(q) : dmcf::naive::window_poly6(q);
  const at::Tensor filters = at::rand({w.kernel[0], w.kernel[1], w.kernel[2], w.cin, w.cout}, fopt) * 0.1 - 0.05;
  const at::Tensor feat = at::randn({inp_pos.size(0), w.cin}, fopt);
  const at::Tensor extents = at::full({1, 1}, 2 * w.radius, fopt);
  const at::Tensor offset = at::zeros({3}, fopt), none = at::empty({0}, fopt);
  const int64_t no = out_pos.size(0), kc = w.kernel[0] * w.kernel[1] * w.kernel[2] * w.cin;
  const at::Tensor grad = at::randn({no, w.cout}, fopt);
  const std::string mapping = "ball_to_cube_volume_preserving";
  double fwd, bwd;
  if (w.ascc) {
    fwd = gpu_ms([&] {
      dmcf::ops::ascc(filters, out_pos, extents, feat, nb.index, importance, nb.row_splits, true, mapping, "linear");
    }, reps);
    bwd = gpu_ms([&] {
      dmcf::ops::ascc_backward(grad, filters, out_pos, extents, feat, nb.index, importance, nb.row_splits, true,
                               mapping, "linear", true, true);
    }, reps);
  } else {
    fwd = gpu_ms([&] {
      dmcf::ops::cconv(filters, out_pos, extents, offset, inp_pos, feat, none, nb.index, importance, nb.row_splits,
                       true, mapping, false, "linear");
    }, reps);
    bwd = gpu_ms([&] {
      dmcf::ops::cconv_backward(grad, filters, out_pos, extents, offset, inp_pos, feat, none, nb.index, importance,
                                nb.row_splits, true, mapping, false, "linear", true, true);
    }, reps);
  }
  const at::Tensor a = at::randn({no, kc}, fopt), b = at::randn({kc, w.cout}, fopt);
  const double gemm = gpu_ms([&] { at::mm(a, b); }, reps);
  const double search = gpu_ms([&] { dmcf::ops::radius_search(inp_pos, out_pos, w.radius, w.ascc, true); }, reps);
  std::printf("| %s | %s | %.1f | %.3f | %.3f | %.3f | %.2f | %.2f | %.3f |\n", w.name,
              dtype == at::kDouble ? "float64" : "float32", double(nb.index.numel()) / double(no), fwd, bwd, gemm,
              fwd / gemm, bwd / fwd, search);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  int reps = 20;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--reps") && i + 1 < argc)
      reps = std::max(1, std::atoi(argv[++i]));
    else {
      std::fprintf(stderr, "usage: bench_cuda_ops [--reps R]\n");
      return 2;
    }
  }
  if (!torch::cuda::is_available()) {
    std::fprintf(stderr, "bench_cuda_ops: no CUDA device\n");
    return 2;
  }
  at::manual_seed(0);
  std::printf("operators on the GPU (benchmarks/ops workloads), ms, median of %d runs after warm-up\n\n", reps);
  std::printf("| workload | dtype | edges/row | forward | backward | cuBLAS GEMM | fwd/GEMM | bwd/fwd | radius search |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  const at::Tensor square = uniform_square(15000);
  const at::Tensor coarse = uniform_square(1000);
  const at::Tensor cube = jittered_lattice(20, 20, 15, 0.05, 0.1);
  for (const Workload& w : {Workload{"(a) 2D scale-0, 32->32", square, square, 0.01, {1, 8, 8}, 32, 32, false},
                            Workload{"(b) 2D cross-scale, 16->32", coarse, square, 0.08, {1, 8, 8}, 16, 32, false},
                            Workload{"(c) 3D, 32->32", cube, cube, 0.1, {4, 4, 4}, 32, 32, false},
                            Workload{"(d) ascc on (a), 32->2", square, square, 0.01, {1, 8, 8}, 32, 2, true}})
    for (const at::ScalarType dtype : {at::kFloat, at::kDouble}) bench_operator(w, dtype, reps);
  return 0;
}
