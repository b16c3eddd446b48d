// Evaluation metrics of rollouts against ground truth (shared/reference/dmcf.md 4, formats.md 3): the DMCF
// paper's metrics and LagrangeBench's, on plain float arrays (no torch), one frame at a time, plus the
// per-step helpers over a trajectory. All sums are in double precision.
//
// Input checks: every function throws std::invalid_argument "dmcf::metrics::<metric>: ..." when an array has
// NaN/Inf (naming the argument and the particle), the dimensions differ or are not 2/3, a set is empty
// (boundary points may be empty), sizes that must match do not, or a parameter is not positive and finite.
#pragma once

#include <cstdint>
#include <vector>

namespace dmcf::metrics {

// A view of n points, row-major [n, dim] (dim 2 or 3).
struct Points {
  const float* data = nullptr;
  int64_t n = 0;
  int dim = 0;
};

// A view of a trajectory, row-major [frames, n, dim].
struct Trajectory {
  const float* data = nullptr;
  int64_t frames = 0;
  int64_t n = 0;
  int dim = 0;
  Points frame(int64_t t) const { return {data + t * n * dim, n, dim}; }
};

// mean_i |x_gt_i - x_pred_i| with identity correspondence: the DMCF reference's "mse" (the paper's RMSE).
double mean_distance(Points pred, Points gt);

// GNS / LagrangeBench MSE: mean over particles and axes of (x_pred - x_gt)^2.
double mse(Points pred, Points gt);

// Earth mover's distance: (1/n) min over one-to-one assignments sigma of sum_i |pred_i - gt_sigma(i)|
// (Euclidean, not squared); pred and gt have the same n.
// - n <= exact_max_n: exact, a shortest-augmenting-path assignment with dual potentials (Hungarian /
//   Jonker-Volgenant family) in double precision, O(n^3) worst case. Its time depends on how far pred is
//   from gt (measured, 2D, one thread, loaded 2-core machine): n = 2,000: 0.06 s for noise of 0.3 particle
//   spacings h, 0.9 s for 2 h, 5.6 s for unrelated sets; n = 8,000: 2.6 s (0.5 h), 5.6 s (2 h). The default
//   threshold keeps WaterRamps-size frames (~2.3k) exact, ~0.1 s when the prediction is within about a
//   particle spacing of the truth; predictions far off take seconds per frame.
// - larger n: an approximation by exact assignments within spatial blocks. Both sets are bisected
//   recursively at the median of the widest axis with equal counts on both sides, down to <= block_size
//   points, and each block is solved exactly; then `refine_passes` passes regroup the matched pairs into new
//   blocks (the bisection on pair midpoints in rotated frames) and re-solve each block exactly. The result is
//   the cost of a valid assignment, so never below the exact value, and it does not grow from pass to pass.
//   Measured relative error against the exact value with the defaults (2D, fluid-like lattice gt with
//   spacing h, pred = gt + Gaussian noise; `test_metrics "[.bench]"`): n = 2,500: 0 (0.1 h), 0.07 % (0.5 h),
//   0.8 % (1 h), 0.2 % (3 h), 0.5 % (unrelated sets); n = 6,000: 1.3 % (0.5 h), 0.7 % (1 h), 0.6 % (3 h),
//   2.7 % (unrelated) and 12 % for noise 0.1 h, where the exact value is tiny (absolute excess 0.015 h: the
//   block cuts force a few mismatches of about one spacing). The [eval] test asserts <= 2 % with the defaults
//   and <= 5 % with block_size 512 at n = 2,000 (noise 0.3 h and 1 h).
struct EmdOptions {
  int64_t exact_max_n = 2500;
  int64_t block_size = 1024;
  int refine_passes = 6;
};
struct EmdResult {
  double value = 0;
  bool exact = false;  // true when the exact assignment was used (n <= exact_max_n)
};
EmdResult emd(Points pred, Points gt, const EmdOptions& options = {});

// Sinkhorn divergence, LagrangeBench / ott-jax 0.4.6 convention: squared Euclidean cost, uniform weights,
// one epsilon shared by the three problems, epsilon = epsilon_scale * mean_ij |pred_i - gt_j|^2 (the cost
// matrix of the pair; ott-jax's default 0.05), S = OT_eps(pred, gt) - (OT_eps(pred, pred) + OT_eps(gt, gt))/2.
// OT_eps is ott-jax's reg_ot_cost, the dual objective at the Sinkhorn potentials:
//   OT_eps(a, b) = <f, a> + <g, b> - eps (sum_ij P_ij - 1),  P_ij = a_i b_j exp((f_i + g_j - C_ij) / eps),
// which at convergence equals min_P <P, C> + eps KL(P | a b^T). Log-domain (log-sum-exp) alternating updates
// of g then f; stops when the L1 error of the column marginal after an f update is below `threshold`
// (ott-jax's balanced error with norm 1; 1e-4) or after max_iterations (2000, ott-jax's default).
// pred and gt may have different n.
struct SinkhornOptions {
  double epsilon_scale = 0.05;
  double threshold = 1e-4;
  int max_iterations = 2000;
};
double sinkhorn(Points pred, Points gt, const SinkhornOptions& options = {});

// Chamfer distance with nearest neighbours from a KD-tree: the mean over pred of the distance to the nearest
// gt point, the same from gt to pred, and `value` = their sum (the metric reported as "chamfer").
// Distances are Euclidean (not squared). pred and gt may have different n.
struct ChamferResult {
  double pred_to_gt = 0;
  double gt_to_pred = 0;
  double value = 0;
};
ChamferResult chamfer(Points pred, Points gt);

// KL(gt || pred) of velocity histograms (DMCF reference): B = max(1, floor((N / 25)^(1/3))) bins per axis with
// N = gt.n, in every dimension (a 3D histogram in 3D, a 2D one with B x B bins in 2D); per axis the range is
// the 5th to 95th percentile (linear interpolation, as numpy) of both sets together, and values outside it are
// clipped into the edge bins; each bin gets +1e-5 pseudo counts, then both histograms are normalised.
// Inputs are velocities (e.g. finite differences of positions / dt); pred and gt may have different n.
double vel_kl(Points vel_pred, Points vel_gt);

// |max_i rho_gt(i) - max_i rho_pred(i)| / max_i rho_pred(i) over fluid particles i, with
// rho(i) = sum_{j in fluid + boundary, |x_j - x_i| <= r0} poly6(|x_j - x_i|^2 / r0^2), poly6(q) = (1 - q)^3
// (cconv.md 2; self included, unit weights). `boundary` may be empty (n = 0) and is used for both frames.
double max_density_error(Points pred, Points gt, Points boundary, double r0);

// Velocities by backward differences: v^t = (x^t - x^{t-1}) / dt for t = 1..frames-1, as [frames-1, n, dim].
std::vector<float> finite_difference_velocities(Trajectory positions, double dt);

// Momentum drift per step of a rollout with unit-mass fluid particles: for t = 2..frames-1,
//   drift_t = | sum_i (v_i^t - v_i^{t-1}) - n g dt | / n,  v^t = (x^t - x^{t-1}) / dt,
// the change of total momentum per particle and step beyond what gravity g ([dim] values) explains.
// Returns frames-2 values; element k belongs to frame k+2. Needs frames >= 3.
std::vector<double> momentum_drift(Trajectory positions, double dt, const std::vector<double>& gravity);

// Kinetic energy per frame, E^t = 0.5 sum_i |v_i^t|^2 (unit masses, v^t as above) for t = 1..frames-1.
std::vector<double> kinetic_energy(Trajectory positions, double dt);

// LagrangeBench's kinetic-energy error per frame: (E_pred^t - E_gt^t)^2 for t = 1..frames-1 (element k belongs
// to frame k+1); its mean over time is LagrangeBench's "e_kin" MSE. pred and gt have the same shape.
std::vector<double> ekin_error(Trajectory pred, Trajectory gt, double dt);

}  // namespace dmcf::metrics
