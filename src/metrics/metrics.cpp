// The pointwise, nearest-neighbour, histogram, density and trajectory metrics (EMD and Sinkhorn have their
// own files).
#include "metrics/metrics.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "metrics/checks.h"
#include "metrics/kdtree.h"

namespace dmcf::metrics {

using detail::check_pair;
using detail::check_points;
using detail::check_positive;
using detail::fail;

double mean_distance(Points pred, Points gt) {
  check_pair("mean_distance", pred, gt, true);
  double sum = 0;
  for (int64_t i = 0; i < pred.n; ++i) {
    double d2 = 0;
    for (int a = 0; a < pred.dim; ++a) {
      const double d = double(pred.data[i * pred.dim + a]) - gt.data[i * gt.dim + a];
      d2 += d * d;
    }
    sum += std::sqrt(d2);
  }
  return sum / double(pred.n);
}

double mse(Points pred, Points gt) {
  check_pair("mse", pred, gt, true);
  double sum = 0;
  for (int64_t k = 0; k < pred.n * pred.dim; ++k) {
    const double d = double(pred.data[k]) - gt.data[k];
    sum += d * d;
  }
  return sum / double(pred.n * pred.dim);
}

namespace {

// Mean Euclidean distance from each point of `from` to its nearest point of `to`.
double mean_nearest_distance(Points from, Points to) {
  detail::PointCloud cloud;
  detail::append(cloud, to.data, to.n, to.dim);
  const detail::KDTree tree(to.dim, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  double sum = 0;
#pragma omp parallel for reduction(+ : sum) schedule(static)
  for (int64_t i = 0; i < from.n; ++i) {
    double q[3];
    for (int a = 0; a < from.dim; ++a) q[a] = from.data[i * from.dim + a];
    size_t index = 0;
    double d2 = 0;
    tree.knnSearch(q, 1, &index, &d2);
    sum += std::sqrt(d2);
  }
  return sum / double(from.n);
}

}  // namespace

ChamferResult chamfer(Points pred, Points gt) {
  check_pair("chamfer", pred, gt, false);
  ChamferResult r;
  r.pred_to_gt = mean_nearest_distance(pred, gt);
  r.gt_to_pred = mean_nearest_distance(gt, pred);
  r.value = r.pred_to_gt + r.gt_to_pred;
  return r;
}

namespace {

// numpy.percentile's default (linear interpolation between order statistics) of unsorted values.
double percentile(std::vector<double> v, double p) {
  const double pos = p / 100.0 * double(v.size() - 1);
  const size_t lo = size_t(std::floor(pos));
  std::nth_element(v.begin(), v.begin() + lo, v.end());
  const double a = v[lo];
  if (lo + 1 >= v.size()) return a;
  const double b = *std::min_element(v.begin() + lo + 1, v.end());
  return a + (pos - double(lo)) * (b - a);
}

// Bin of value x in [lo, hi] split into `bins` equal bins; values outside go to the edge bins.
int64_t bin_of(double x, double lo, double hi, int64_t bins) {
  if (!(hi > lo)) return x <= lo ? 0 : bins - 1;
  const double t = std::floor((x - lo) / (hi - lo) * double(bins));
  return int64_t(std::clamp(t, 0.0, double(bins - 1)));
}

}  // namespace

double vel_kl(Points vel_pred, Points vel_gt) {
  check_pair("vel_kl", vel_pred, vel_gt, false);
  const int dim = vel_gt.dim;
  const int64_t bins = std::max<int64_t>(1, int64_t(std::floor(std::cbrt(double(vel_gt.n) / 25.0) + 1e-9)));
  std::vector<double> lo(dim), hi(dim);
  for (int a = 0; a < dim; ++a) {
    std::vector<double> both;
    both.reserve(size_t(vel_pred.n + vel_gt.n));
    for (int64_t i = 0; i < vel_pred.n; ++i) both.push_back(vel_pred.data[i * dim + a]);
    for (int64_t i = 0; i < vel_gt.n; ++i) both.push_back(vel_gt.data[i * dim + a]);
    lo[a] = percentile(both, 5);
    hi[a] = percentile(std::move(both), 95);
  }
  int64_t cells = 1;
  for (int a = 0; a < dim; ++a) cells *= bins;
  auto histogram = [&](Points v) {
    std::vector<double> h(size_t(cells), 1e-5);
    for (int64_t i = 0; i < v.n; ++i) {
      int64_t cell = 0;
      for (int a = 0; a < dim; ++a) cell = cell * bins + bin_of(v.data[i * dim + a], lo[a], hi[a], bins);
      h[size_t(cell)] += 1;
    }
    double total = 0;
    for (double c : h) total += c;
    for (double& c : h) c /= total;
    return h;
  };
  const std::vector<double> p = histogram(vel_gt), q = histogram(vel_pred);
  double kl = 0;
  for (size_t c = 0; c < p.size(); ++c) kl += p[c] * std::log(p[c] / q[c]);
  return std::max(kl, 0.0);
}

namespace {

// max_i rho(i) over the fluid points with the poly6 window of radius r0 over fluid + boundary.
double max_density(Points fluid, Points boundary, double r0) {
  detail::PointCloud cloud;
  detail::append(cloud, fluid.data, fluid.n, fluid.dim);
  if (boundary.n > 0) detail::append(cloud, boundary.data, boundary.n, boundary.dim);
  const detail::KDTree tree(fluid.dim, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  const double r2 = r0 * r0;
  double best = 0;
#pragma omp parallel reduction(max : best)
  {
    std::vector<std::pair<size_t, double>> hits;
    nanoflann::SearchParams params;
    params.sorted = false;
#pragma omp for schedule(static)
    for (int64_t i = 0; i < fluid.n; ++i) {
      // The tree's radius test is strict; poly6 vanishes at |r| = r0, so the sum is the inclusive one.
      tree.radiusSearch(&cloud.x[size_t(i * fluid.dim)], r2, hits, params);
      double rho = 0;
      for (const auto& h : hits) {
        const double q = h.second / r2;
        rho += (1 - q) * (1 - q) * (1 - q);
      }
      best = std::max(best, rho);
    }
  }
  return best;
}

}  // namespace

double max_density_error(Points pred, Points gt, Points boundary, double r0) {
  const char* metric = "max_density_error";
  check_pair(metric, pred, gt, false);
  check_points(metric, "boundary", boundary, true);
  if (boundary.n > 0 && boundary.dim != gt.dim)
    fail(metric, "boundary must have the dim of the fluid (" + std::to_string(gt.dim) + "), got " +
                     std::to_string(boundary.dim));
  check_positive(metric, "r0", r0);
  const double rho_pred = max_density(pred, boundary, r0), rho_gt = max_density(gt, boundary, r0);
  return std::abs(rho_gt - rho_pred) / rho_pred;
}

namespace {

void check_trajectory(const char* metric, const char* name, Trajectory t, int64_t min_frames) {
  if (t.frames < min_frames)
    fail(metric, std::string(name) + " needs at least " + std::to_string(min_frames) + " frames, got " +
                     std::to_string(t.frames));
  check_points(metric, name, Points{t.data, t.frames * t.n, t.dim});
}

// Backward-difference velocity of particle i, axis a, at frame t >= 1.
inline double velocity(Trajectory x, int64_t t, int64_t i, int a, double dt) {
  const int64_t k = (t * x.n + i) * x.dim + a;
  return (double(x.data[k]) - double(x.data[k - x.n * x.dim])) / dt;
}

}  // namespace

std::vector<float> finite_difference_velocities(Trajectory positions, double dt) {
  const char* metric = "finite_difference_velocities";
  check_trajectory(metric, "positions", positions, 2);
  check_positive(metric, "dt", dt);
  std::vector<float> v(size_t((positions.frames - 1) * positions.n * positions.dim));
  size_t o = 0;
  for (int64_t t = 1; t < positions.frames; ++t)
    for (int64_t i = 0; i < positions.n; ++i)
      for (int a = 0; a < positions.dim; ++a) v[o++] = float(velocity(positions, t, i, a, dt));
  return v;
}

std::vector<double> momentum_drift(Trajectory positions, double dt, const std::vector<double>& gravity) {
  const char* metric = "momentum_drift";
  check_trajectory(metric, "positions", positions, 3);
  check_positive(metric, "dt", dt);
  if (gravity.size() != size_t(positions.dim))
    fail(metric, "gravity must have " + std::to_string(positions.dim) + " components, got " +
                     std::to_string(gravity.size()));
  for (double g : gravity)
    if (!std::isfinite(g)) fail(metric, "gravity has a non-finite component");
  const double n = double(positions.n);
  std::vector<double> drift;
  for (int64_t t = 2; t < positions.frames; ++t) {
    double d2 = 0;
    for (int a = 0; a < positions.dim; ++a) {
      double dp = 0;
      for (int64_t i = 0; i < positions.n; ++i)
        dp += velocity(positions, t, i, a, dt) - velocity(positions, t - 1, i, a, dt);
      const double excess = dp - n * gravity[size_t(a)] * dt;
      d2 += excess * excess;
    }
    drift.push_back(std::sqrt(d2) / n);
  }
  return drift;
}

std::vector<double> kinetic_energy(Trajectory positions, double dt) {
  const char* metric = "kinetic_energy";
  check_trajectory(metric, "positions", positions, 2);
  check_positive(metric, "dt", dt);
  std::vector<double> e;
  for (int64_t t = 1; t < positions.frames; ++t) {
    double sum = 0;
    for (int64_t i = 0; i < positions.n; ++i)
      for (int a = 0; a < positions.dim; ++a) {
        const double v = velocity(positions, t, i, a, dt);
        sum += v * v;
      }
    e.push_back(0.5 * sum);
  }
  return e;
}

std::vector<double> ekin_error(Trajectory pred, Trajectory gt, double dt) {
  const char* metric = "ekin_error";
  check_trajectory(metric, "pred", pred, 2);
  check_trajectory(metric, "gt", gt, 2);
  check_positive(metric, "dt", dt);
  if (pred.frames != gt.frames || pred.n != gt.n || pred.dim != gt.dim)
    fail(metric, "pred and gt must have the same shape, got [" + std::to_string(pred.frames) + ", " +
                     std::to_string(pred.n) + ", " + std::to_string(pred.dim) + "] and [" + std::to_string(gt.frames) +
                     ", " + std::to_string(gt.n) + ", " + std::to_string(gt.dim) + "]");
  const std::vector<double> ep = kinetic_energy(pred, dt), eg = kinetic_energy(gt, dt);
  std::vector<double> err(ep.size());
  for (size_t t = 0; t < ep.size(); ++t) err[t] = (ep[t] - eg[t]) * (ep[t] - eg[t]);
  return err;
}

}  // namespace dmcf::metrics
