// Sinkhorn divergence in the log domain (metrics.h): potentials f, g with P_ij = a_i b_j exp((f_i + g_j -
// C_ij) / eps), C_ij = |x_i - y_j|^2, uniform weights.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "metrics/checks.h"
#include "metrics/metrics.h"

namespace dmcf::metrics {
namespace {

// exp(x) for x <= 0 to ~1e-15 relative, branch-free so the log-sum-exp loops vectorise: x = k ln2 + r with
// |r| <= ln2 / 2, a degree-12 Taylor polynomial for exp(r), and 2^k built in the exponent bits. k is rounded
// by adding and subtracting 1.5 * 2^52 (std::floor would keep GCC from vectorising without
// -fno-trapping-math). Below -700 the result is clamped to exp(-700) (negligible next to the maximum term,
// which is exp(0) = 1).
inline double exp_nonpositive(double x) {
  x = x < -700.0 ? -700.0 : x;
  const double round = 6755399441055744.0;
  const double k = (x * 1.4426950408889634 + round) - round;
  const double r = (x - k * 0.6931471803691238) - k * 1.9082149292705877e-10;
  double p = 1.0 / 479001600;
  p = p * r + 1.0 / 39916800;
  p = p * r + 1.0 / 3628800;
  p = p * r + 1.0 / 362880;
  p = p * r + 1.0 / 40320;
  p = p * r + 1.0 / 5040;
  p = p * r + 1.0 / 720;
  p = p * r + 1.0 / 120;
  p = p * r + 1.0 / 24;
  p = p * r + 1.0 / 6;
  p = p * r + 0.5;
  p = p * r + 1.0;
  p = p * r + 1.0;
  const int64_t bits = (int64_t(k) + 1023) << 52;
  double scale;
  std::memcpy(&scale, &bits, sizeof scale);
  return p * scale;
}

// Points centred on a common origin, one array per axis (zero for a missing z).
struct Cloud {
  std::vector<double> x, y, z;
};

Cloud centred(Points p, const double* origin) {
  Cloud c;
  c.x.resize(size_t(p.n));
  c.y.resize(size_t(p.n));
  c.z.assign(size_t(p.n), 0.0);
  for (int64_t i = 0; i < p.n; ++i) {
    c.x[size_t(i)] = p.data[i * p.dim] - origin[0];
    c.y[size_t(i)] = p.data[i * p.dim + 1] - origin[1];
    if (p.dim == 3) c.z[size_t(i)] = p.data[i * p.dim + 2] - origin[2];
  }
  return c;
}

// out_i = -eps log sum_j exp(h_j - C(x_i, y_j) / eps), h_j = (potential_j + eps log w_j) / eps: the update of
// the potentials of `xs` from those of `ys` (two passes per row: the maximum, then the shifted sum).
void lse_update(const Cloud& xs, const Cloud& ys, const std::vector<double>& h, double eps, std::vector<double>& out) {
  const int64_t n = int64_t(xs.x.size()), m = int64_t(ys.x.size());
  const double inv_eps = 1.0 / eps;
  const double *yx = ys.x.data(), *yy = ys.y.data(), *yz = ys.z.data(), *hh = h.data();
#pragma omp parallel for schedule(static)
  for (int64_t i = 0; i < n; ++i) {
    const double px = xs.x[size_t(i)], py = xs.y[size_t(i)], pz = xs.z[size_t(i)];
    double top = -INFINITY;
#pragma omp simd reduction(max : top)
    for (int64_t j = 0; j < m; ++j) {
      const double dx = yx[j] - px, dy = yy[j] - py, dz = yz[j] - pz;
      top = std::max(top, hh[j] - (dx * dx + dy * dy + dz * dz) * inv_eps);
    }
    double sum = 0;
#pragma omp simd reduction(+ : sum)
    for (int64_t j = 0; j < m; ++j) {
      const double dx = yx[j] - px, dy = yy[j] - py, dz = yz[j] - pz;
      sum += exp_nonpositive(hh[j] - (dx * dx + dy * dy + dz * dz) * inv_eps - top);
    }
    out[size_t(i)] = -eps * (top + std::log(sum));
  }
}

// h_j = potential_j / eps + log(1 / count), the uniform weight folded in.
std::vector<double> scaled(const std::vector<double>& potential, double eps) {
  std::vector<double> h(potential.size());
  const double log_w = -std::log(double(potential.size()));
  for (size_t j = 0; j < h.size(); ++j) h[j] = potential[j] / eps + log_w;
  return h;
}

// Regularised OT cost (the dual objective at convergence) between uniform measures on a and b.
double reg_ot_cost(const Cloud& a, const Cloud& b, double eps, const SinkhornOptions& o) {
  std::vector<double> f(a.x.size(), 0.0), g(b.x.size(), 0.0), g_new(b.x.size());
  const double wb = 1.0 / double(b.x.size());
  for (int it = 0; it < o.max_iterations; ++it) {
    lse_update(b, a, scaled(f, eps), eps, g_new);
    if (it > 0) {
      // Column marginal of the current plan (rows exact after the f update): b_j exp((g_j - g_new_j) / eps).
      double err = 0;
      for (size_t j = 0; j < g.size(); ++j) err += wb * std::abs(std::exp((g[j] - g_new[j]) / eps) - 1);
      if (err < o.threshold) break;
    }
    g.swap(g_new);
    lse_update(a, b, scaled(g, eps), eps, f);
  }
  // After an f update every row sums to a_i, so sum P = 1 and the dual objective is <f, a> + <g, b>.
  double fa = 0, gb = 0;
  for (double v : f) fa += v;
  for (double v : g) gb += v;
  return fa / double(f.size()) + gb / double(g.size());
}

}  // namespace

double sinkhorn(Points pred, Points gt, const SinkhornOptions& options) {
  detail::check_pair("sinkhorn", pred, gt, false);
  detail::check_positive("sinkhorn", "epsilon_scale", options.epsilon_scale);
  detail::check_positive("sinkhorn", "threshold", options.threshold);
  if (options.max_iterations < 1)
    detail::fail("sinkhorn", "max_iterations must be >= 1, got " + std::to_string(options.max_iterations));
  // Centre both sets on gt's mean; mean_ij |x_i - y_j|^2 = mean |x|^2 + mean |y|^2 - 2 mean(x) . mean(y).
  double origin[3] = {0, 0, 0};
  for (int64_t i = 0; i < gt.n; ++i)
    for (int a = 0; a < gt.dim; ++a) origin[a] += gt.data[i * gt.dim + a];
  for (double& o : origin) o /= double(gt.n);
  const Cloud x = centred(pred, origin), y = centred(gt, origin);
  auto moments = [](const Cloud& c, double* mean) {
    double sq = 0;
    for (size_t i = 0; i < c.x.size(); ++i) {
      mean[0] += c.x[i], mean[1] += c.y[i], mean[2] += c.z[i];
      sq += c.x[i] * c.x[i] + c.y[i] * c.y[i] + c.z[i] * c.z[i];
    }
    for (int a = 0; a < 3; ++a) mean[a] /= double(c.x.size());
    return sq / double(c.x.size());
  };
  double mx[3] = {0, 0, 0}, my[3] = {0, 0, 0};
  const double sx = moments(x, mx), sy = moments(y, my);
  const double mean_cost = sx + sy - 2 * (mx[0] * my[0] + mx[1] * my[1] + mx[2] * my[2]);
  const double eps = options.epsilon_scale * mean_cost;
  if (!(eps > 0)) return 0.0;  // every point of both sets coincides
  const double xy = reg_ot_cost(x, y, eps, options);
  const double xx = reg_ot_cost(x, x, eps, options);
  const double yy = reg_ot_cost(y, y, eps, options);
  return xy - 0.5 * (xx + yy);
}

}  // namespace dmcf::metrics
