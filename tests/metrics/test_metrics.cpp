// The evaluation metrics (src/metrics) against hand-computed values, brute force and identities; the hidden
// "[.bench]" case prints per-metric timings at WaterRamps and WBC-SPH sizes and the EMD approximation error.
#include <catch2/catch.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <random>
#include <vector>

#include "metrics/metrics.h"

using namespace dmcf::metrics;
using Catch::Matchers::Contains;

namespace {

Points view(const std::vector<float>& x, int dim) { return {x.data(), int64_t(x.size()) / dim, dim}; }

std::vector<float> uniform_points(int64_t n, int dim, std::mt19937& rng, float lo = 0, float hi = 1) {
  std::uniform_real_distribution<float> u(lo, hi);
  std::vector<float> x(size_t(n * dim));
  for (float& v : x) v = u(rng);
  return x;
}

// A fluid-like 2D block: a square lattice of spacing h with a little jitter, n points.
std::vector<float> fluid_block(int64_t n, double h, std::mt19937& rng) {
  const int64_t side = int64_t(std::ceil(std::sqrt(double(n))));
  std::normal_distribution<double> jitter(0, 0.05 * h);
  std::vector<float> x;
  for (int64_t k = 0; k < n; ++k) {
    x.push_back(float(double(k % side) * h + jitter(rng)));
    x.push_back(float(double(k / side) * h + jitter(rng)));
  }
  return x;
}

std::vector<float> plus_noise(std::vector<float> x, double sigma, std::mt19937& rng) {
  std::normal_distribution<double> noise(0, sigma);
  for (float& v : x) v = float(v + noise(rng));
  return x;
}

// min over all permutations of the mean matched distance.
double brute_force_emd(const std::vector<float>& a, const std::vector<float>& b, int dim) {
  const int n = int(a.size()) / dim;
  std::vector<int> perm(static_cast<size_t>(n));
  std::iota(perm.begin(), perm.end(), 0);
  double best = std::numeric_limits<double>::infinity();
  do {
    double sum = 0;
    for (int i = 0; i < n; ++i) {
      double d2 = 0;
      for (int k = 0; k < dim; ++k) {
        const double d = double(a[size_t(i * dim + k)]) - b[size_t(perm[size_t(i)] * dim + k)];
        d2 += d * d;
      }
      sum += std::sqrt(d2);
    }
    best = std::min(best, sum / n);
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

}  // namespace

TEST_CASE("mean_distance and mse on a hand case", "[eval]") {
  const std::vector<float> pred = {0, 0, 1, 1}, gt = {3, 4, 1, 2};
  CHECK(mean_distance(view(pred, 2), view(gt, 2)) == Approx(3.0));  // (5 + 1) / 2
  CHECK(mse(view(pred, 2), view(gt, 2)) == Approx(6.5));            // (9 + 16 + 0 + 1) / 4
  const std::vector<float> p3 = {1, 2, 3}, g3 = {1, 2, 5};
  CHECK(mean_distance(view(p3, 3), view(g3, 3)) == Approx(2.0));
  CHECK(mse(view(p3, 3), view(g3, 3)) == Approx(4.0 / 3));
}

TEST_CASE("exact EMD: permutations, uniform shifts, brute force", "[eval]") {
  std::mt19937 rng(7);
  SECTION("a permuted copy is at distance 0") {
    for (int dim : {2, 3}) {
      const std::vector<float> gt = uniform_points(300, dim, rng);
      std::vector<int> perm(300);
      std::iota(perm.begin(), perm.end(), 0);
      std::shuffle(perm.begin(), perm.end(), rng);
      std::vector<float> pred(gt.size());
      for (int i = 0; i < 300; ++i)
        for (int k = 0; k < dim; ++k) pred[size_t(i * dim + k)] = gt[size_t(perm[size_t(i)] * dim + k)];
      const EmdResult r = emd(view(pred, dim), view(gt, dim));
      CHECK(r.exact);
      CHECK(r.value == Approx(0.0).margin(1e-12));
      CHECK(mean_distance(view(pred, dim), view(gt, dim)) > 0.1);  // the identity correspondence is not the optimum
    }
  }
  SECTION("a uniform shift s costs |s|") {
    const std::vector<float> gt = uniform_points(400, 2, rng);
    std::vector<float> pred = gt;
    for (size_t i = 0; i < pred.size(); i += 2) pred[i] += 0.3f, pred[i + 1] -= 0.4f;
    CHECK(emd(view(pred, 2), view(gt, 2)).value == Approx(0.5).epsilon(1e-6));
    const std::vector<float> g3 = uniform_points(200, 3, rng);
    std::vector<float> p3 = g3;
    for (size_t i = 0; i < p3.size(); i += 3) p3[i] += 0.2f, p3[i + 1] += 0.3f, p3[i + 2] -= 0.6f;
    CHECK(emd(view(p3, 3), view(g3, 3)).value == Approx(0.7).epsilon(1e-6));
  }
  SECTION("random sets of n <= 7 equal brute force over all permutations") {
    for (int dim : {2, 3})
      for (int n = 1; n <= 7; ++n)
        for (int trial = 0; trial < 3; ++trial) {
          const std::vector<float> a = uniform_points(n, dim, rng), b = uniform_points(n, dim, rng);
          CHECK(emd(view(a, dim), view(b, dim)).value == Approx(brute_force_emd(a, b, dim)).epsilon(1e-9));
        }
  }
}

// Smaller blocks cut the optimal matching in more places: 2 % holds for the default 1024, 5 % for 512.
TEST_CASE("EMD approximation: an upper bound close to the exact value", "[eval]") {
  std::mt19937 rng(11);
  const double h = 0.01;
  const std::vector<float> gt = fluid_block(2000, h, rng);
  struct Case {
    const char* name;
    std::vector<float> pred;
  };
  // (Unrelated sets are in the [.bench] case: their exact assignment takes seconds.)
  const std::vector<Case> cases = {{"noise 0.3 h", plus_noise(gt, 0.3 * h, rng)},
                                   {"noise 1 h", plus_noise(gt, 1 * h, rng)}};
  for (const Case& c : cases) {
    const double exact = emd(view(c.pred, 2), view(gt, 2)).value;
    for (auto [block, bound] : {std::pair<int64_t, double>{1024, 0.02}, {512, 0.05}}) {
      INFO(c.name << ", block " << block);
      EmdOptions o;
      o.exact_max_n = 0;
      o.block_size = block;
      const EmdResult approx = emd(view(c.pred, 2), view(gt, 2), o);
      CHECK_FALSE(approx.exact);
      CHECK(approx.value >= exact * (1 - 1e-12));
      CHECK(approx.value <= exact * (1 + bound));
    }
  }
}

TEST_CASE("chamfer on a tiny case by hand", "[eval]") {
  const std::vector<float> pred = {0, 0, 2, 0}, gt = {0, 1};
  const ChamferResult c = chamfer(view(pred, 2), view(gt, 2));
  CHECK(c.pred_to_gt == Approx((1 + std::sqrt(5.0)) / 2));
  CHECK(c.gt_to_pred == Approx(1.0));
  CHECK(c.value == Approx(c.pred_to_gt + c.gt_to_pred));
  const std::vector<float> p3 = {0, 0, 0, 1, 1, 1}, g3 = {0, 0, 0.5f};
  const ChamferResult c3 = chamfer(view(p3, 3), view(g3, 3));
  CHECK(c3.pred_to_gt == Approx((0.5 + std::sqrt(1 + 1 + 0.25)) / 2));
  CHECK(c3.gt_to_pred == Approx(0.5));
}

TEST_CASE("sinkhorn divergence: zero, grows with a shift, symmetric, |s|^2 for a translation", "[eval]") {
  std::mt19937 rng(3);
  const std::vector<float> x = uniform_points(150, 2, rng);
  CHECK(std::abs(sinkhorn(view(x, 2), view(x, 2))) < 1e-6);
  // For the squared cost a translation by s adds exactly |s|^2 to OT_eps(x, x), so S = |s|^2.
  auto shifted = [&](float s) {
    std::vector<float> y = x;
    for (size_t i = 0; i < y.size(); i += 2) y[i] += s;
    return y;
  };
  const double s1 = sinkhorn(view(shifted(0.05f), 2), view(x, 2));
  const double s2 = sinkhorn(view(shifted(0.2f), 2), view(x, 2));
  CHECK(s1 == Approx(0.05 * 0.05).epsilon(2e-3));
  CHECK(s2 == Approx(0.2 * 0.2).epsilon(2e-3));
  CHECK(s2 > s1);
  const std::vector<float> y = uniform_points(120, 2, rng, 0.2f, 1.3f);
  const double xy = sinkhorn(view(x, 2), view(y, 2)), yx = sinkhorn(view(y, 2), view(x, 2));
  CHECK(xy > 0);
  CHECK(xy == Approx(yx).epsilon(1e-3));
  // One point each: the only plan costs |x - y|^2 and OT_eps(x, x) = 0.
  const std::vector<float> a = {0, 0, 0}, b = {1, 2, 2};
  CHECK(sinkhorn(view(a, 3), view(b, 3)) == Approx(9.0).epsilon(1e-9));
}

TEST_CASE("vel_kl: zero for identical sets, positive otherwise, a hand value", "[eval]") {
  std::mt19937 rng(5);
  const std::vector<float> v = uniform_points(2000, 3, rng, -1, 1);
  CHECK(vel_kl(view(v, 3), view(v, 3)) == Approx(0.0).margin(1e-12));
  std::vector<float> w = v;
  for (float& c : w) c *= 0.5f;
  CHECK(vel_kl(view(w, 3), view(v, 3)) > 0.05);
  // N = 200 gives floor(8^(1/3)) = 2 bins per axis; range [-1, 1] (5th-95th percentile); 4 cells in 2D.
  std::vector<float> gt, pred;
  for (int i = 0; i < 200; ++i) {
    const float g = i < 150 ? -1.f : 1.f, p = i < 100 ? -1.f : 1.f;
    gt.insert(gt.end(), {g, g});
    pred.insert(pred.end(), {p, p});
  }
  const double e = 1e-5, tp = 200 + 4 * e, tq = 200 + 4 * e;
  const double p[4] = {(150 + e) / tp, e / tp, e / tp, (50 + e) / tp};
  const double q[4] = {(100 + e) / tq, e / tq, e / tq, (100 + e) / tq};
  double kl = 0;
  for (int c = 0; c < 4; ++c) kl += p[c] * std::log(p[c] / q[c]);
  CHECK(vel_kl(view(pred, 2), view(gt, 2)) == Approx(kl).epsilon(1e-9));
}

TEST_CASE("max_density_error: zero for identical frames, hand values with a boundary", "[eval]") {
  const std::vector<float> none;
  const Points no_boundary{nullptr, 0, 2};
  std::mt19937 rng(9);
  const std::vector<float> x = uniform_points(500, 2, rng);
  CHECK(max_density_error(view(x, 2), view(x, 2), no_boundary, 0.1) == 0.0);
  // pred: (0,0), (3,0); gt: (0,0), (0.5,0); boundary (0,0.5); r0 = 1; poly6(q) = (1 - q)^3.
  const std::vector<float> pred = {0, 0, 3, 0}, gt = {0, 0, 0.5f, 0}, bnd = {0, 0.5f};
  const double w = std::pow(1 - 0.25, 3);            // |r|^2 = 0.25
  const double rho_pred = 1 + w;                     // (0,0): self + boundary
  const double rho_gt = std::max(1 + w + w,          // (0,0): self + (0.5,0) + boundary
                                 1 + w + std::pow(1 - 0.5, 3));  // (0.5,0): self + (0,0) + boundary at |r|^2 = 0.5
  CHECK(max_density_error(view(pred, 2), view(gt, 2), view(bnd, 2), 1.0) ==
        Approx(std::abs(rho_gt - rho_pred) / rho_pred));
  CHECK(max_density_error(view(pred, 2), view(gt, 2), no_boundary, 1.0) == Approx(w));  // (1 + w - 1) / 1
}

namespace {

// Free fall x(t) = x0 + v0 t + g t^2 / 2 sampled at t = k dt, [frames, n, 2].
std::vector<float> free_fall(int frames, int n, double dt, const std::vector<double>& g, std::mt19937& rng) {
  const std::vector<float> x0 = uniform_points(n, 2, rng), v0 = uniform_points(n, 2, rng, -1, 1);
  std::vector<float> x;
  for (int k = 0; k < frames; ++k) {
    const double t = k * dt;
    for (int i = 0; i < 2 * n; ++i) x.push_back(float(x0[size_t(i)] + v0[size_t(i)] * t + 0.5 * g[size_t(i % 2)] * t * t));
  }
  return x;
}

}  // namespace

TEST_CASE("momentum_drift: zero in free fall, the kick when one particle is kicked", "[eval]") {
  std::mt19937 rng(13);
  const int frames = 12, n = 5;
  const double dt = 0.01;
  const std::vector<double> g = {0, -9.81};
  std::vector<float> x = free_fall(frames, n, dt, g, rng);
  const Trajectory traj{x.data(), frames, n, 2};
  const std::vector<double> drift = momentum_drift(traj, dt, g);
  REQUIRE(drift.size() == size_t(frames - 2));
  for (double d : drift) CHECK(d < 2e-4);  // float positions: rounding / dt^2 is the floor
  // Particle 2 gains velocity (1, 0) between frames 4 and 5: the step at frame 5 shows |dv| / n.
  for (int t = 5; t < frames; ++t) x[size_t((t * n + 2) * 2)] += float(dt * (t - 4));
  const std::vector<double> kicked = momentum_drift(traj, dt, g);
  for (int k = 0; k < frames - 2; ++k) {
    INFO("frame " << k + 2);
    if (k + 2 == 5)
      CHECK(kicked[size_t(k)] == Approx(1.0 / n).epsilon(1e-3));
    else
      CHECK(kicked[size_t(k)] < 2e-4);
  }
}

TEST_CASE("kinetic energy and ekin_error by hand", "[eval]") {
  const double dt = 0.1;
  const std::vector<float> pred = {0, 0, 0.1f, 0, 0.3f, 0}, gt = {0, 0, 0.2f, 0, 0.2f, 0};  // [3 frames, 1, 2]
  const Trajectory p{pred.data(), 3, 1, 2}, q{gt.data(), 3, 1, 2};
  const std::vector<double> ep = kinetic_energy(p, dt);
  REQUIRE(ep.size() == 2);
  CHECK(ep[0] == Approx(0.5));  // v = 1
  CHECK(ep[1] == Approx(2.0));  // v = 2
  const std::vector<double> err = ekin_error(p, q, dt);
  CHECK(err[0] == Approx((0.5 - 2.0) * (0.5 - 2.0)));
  CHECK(err[1] == Approx(4.0).epsilon(1e-5));  // gt at rest: E = 0
  const std::vector<float> v = finite_difference_velocities(p, dt);
  CHECK(v == std::vector<float>{1, 0, 2, 0});
}

TEST_CASE("bad inputs throw std::invalid_argument naming the metric", "[eval]") {
  const std::vector<float> a = {0, 0, 1, 1}, b = {0, 1, 1, 0, 2, 2};
  std::vector<float> nan = a;
  nan[3] = std::numeric_limits<float>::quiet_NaN();
  std::vector<float> inf = a;
  inf[0] = std::numeric_limits<float>::infinity();
  const Points pa = view(a, 2), pn = view(nan, 2), pi = view(inf, 2), empty{nullptr, 0, 2}, dim4{a.data(), 1, 4};
  CHECK_THROWS_WITH(mean_distance(pn, pa), Contains("dmcf::metrics::mean_distance") && Contains("NaN"));
  CHECK_THROWS_WITH(mse(pa, view(b, 2)), Contains("dmcf::metrics::mse") && Contains("same number"));
  CHECK_THROWS_WITH(emd(pa, view(b, 2)), Contains("dmcf::metrics::emd") && Contains("2 and 3"));
  CHECK_THROWS_WITH(emd(pi, pa), Contains("dmcf::metrics::emd") && Contains("pred"));
  CHECK_THROWS_WITH(sinkhorn(pa, dim4), Contains("dmcf::metrics::sinkhorn") && Contains("dim 2 or 3, got 4"));
  CHECK_THROWS_WITH(chamfer(empty, pa), Contains("dmcf::metrics::chamfer") && Contains("n = 0"));
  CHECK_THROWS_WITH(vel_kl(pa, pn), Contains("dmcf::metrics::vel_kl") && Contains("gt"));
  CHECK_THROWS_WITH(max_density_error(pa, pa, pn, 0.1), Contains("dmcf::metrics::max_density_error") && Contains("boundary"));
  CHECK_THROWS_WITH(max_density_error(pa, pa, empty, 0.0), Contains("dmcf::metrics::max_density_error") && Contains("r0"));
  CHECK_THROWS_WITH(max_density_error(pa, view(b, 3), empty, 0.1), Contains("max_density_error") && Contains("same dim"));
  const Trajectory t2{a.data(), 2, 1, 2}, tn{nan.data(), 2, 1, 2};
  CHECK_THROWS_WITH(momentum_drift(t2, 0.1, {0, -1}), Contains("dmcf::metrics::momentum_drift") && Contains("3 frames"));
  CHECK_THROWS_WITH(momentum_drift(Trajectory{b.data(), 3, 1, 2}, 0.1, {0, 0, -1}),
                    Contains("dmcf::metrics::momentum_drift") && Contains("gravity"));
  CHECK_THROWS_WITH(ekin_error(tn, t2, 0.1), Contains("dmcf::metrics::ekin_error") && Contains("NaN"));
  CHECK_THROWS_WITH(ekin_error(t2, t2, -1), Contains("dmcf::metrics::ekin_error") && Contains("dt"));
  CHECK_THROWS_WITH(ekin_error(t2, Trajectory{b.data(), 3, 1, 2}, 0.1), Contains("ekin_error") && Contains("same shape"));
}

namespace {

template <class F>
double seconds(F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

// Figures for src/metrics/metrics.h: `test_metrics "[.bench]"` (one run per metric, 2D).
TEST_CASE("metric timings and EMD approximation error", "[.bench]") {
  std::mt19937 rng(1);
  const double h = 0.01;
  for (int64_t n : {2300, 15000}) {
    const std::vector<float> gt = fluid_block(n, h, rng), pred = plus_noise(gt, 0.5 * h, rng);
    const Points p = view(pred, 2), g = view(gt, 2);
    const std::vector<float> bnd = uniform_points(n / 4, 2, rng, 0, float(std::sqrt(double(n)) * h));
    std::vector<float> traj_p = gt, traj_g = gt;  // two frames each for the trajectory metrics
    traj_p.insert(traj_p.end(), pred.begin(), pred.end());
    traj_g.insert(traj_g.end(), gt.begin(), gt.end());
    const Trajectory tp{traj_p.data(), 2, n, 2}, tg{traj_g.data(), 2, n, 2};
    std::printf("n = %lld\n", static_cast<long long>(n));
    double v = 0;
    std::printf("  mean_distance %9.4f s\n", seconds([&] { v = mean_distance(p, g); }));
    std::printf("  mse           %9.4f s\n", seconds([&] { v = mse(p, g); }));
    EmdResult e;
    const double t_emd = seconds([&] { e = emd(p, g); });
    std::printf("  emd (default) %9.4f s  exact=%d value=%.6g\n", t_emd, int(e.exact), e.value);
    const double t_sinkhorn = seconds([&] { v = sinkhorn(p, g); });
    std::printf("  sinkhorn      %9.4f s  value=%.6g\n", t_sinkhorn, v);
    std::printf("  chamfer       %9.4f s\n", seconds([&] { v = chamfer(p, g).value; }));
    std::printf("  vel_kl        %9.4f s\n", seconds([&] { v = vel_kl(p, g); }));
    std::printf("  max_density   %9.4f s\n", seconds([&] { v = max_density_error(p, g, view(bnd, 2), 2.5 * h); }));
    std::printf("  ekin_error    %9.4f s\n", seconds([&] { v = ekin_error(tp, tg, 0.01)[0]; }));
  }
  std::printf("EMD approximation (defaults but exact_max_n = 0) against the exact value, 2D:\n");
  for (int64_t n : {2500, 6000}) {
    const std::vector<float> gt = fluid_block(n, h, rng);
    const float side = float(std::sqrt(double(n)) * h);
    const std::vector<std::pair<const char*, std::vector<float>>> cases = {
        {"noise 0.1 h", plus_noise(gt, 0.1 * h, rng)}, {"noise 0.5 h", plus_noise(gt, 0.5 * h, rng)},
        {"noise 1 h", plus_noise(gt, 1 * h, rng)},     {"noise 3 h", plus_noise(gt, 3 * h, rng)},
        {"unrelated", uniform_points(n, 2, rng, 0, side)}};
    for (const auto& [name, pred] : cases) {
      EmdResult exact, approx;
      EmdOptions o;
      o.exact_max_n = 0;
      EmdOptions exact_options;
      exact_options.exact_max_n = n;
      const double te = seconds([&] { exact = emd(view(pred, 2), view(gt, 2), exact_options); });
      const double ta = seconds([&] { approx = emd(view(pred, 2), view(gt, 2), o); });
      std::printf("  n = %lld %-18s exact %.6g (%.3f s)  approx %.6g (%.3f s)  rel. error %.2e\n",
                  static_cast<long long>(n), name, exact.value, te, approx.value, ta,
                  approx.value / exact.value - 1);
    }
  }
}
