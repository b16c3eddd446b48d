#include "sph/solver.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <stdexcept>

namespace dmcf::sph {

double tait_pressure(double rho, const SolverParams& p) {
  const double p0 = p.rho0 * p.c0 * p.c0 / p.gamma, r = rho / p.rho0;
  // The common exponents without pow(), which costs as much as a particle's pair terms.
  const double r2 = r * r;
  const double rg = p.gamma == 7 ? r2 * r2 * r2 * r : p.gamma == 1 ? r : std::pow(r, p.gamma);
  return p0 * (rg - 1);
}

double tait_density(double pressure, const SolverParams& p) {
  const double p0 = p.rho0 * p.c0 * p.c0 / p.gamma;
  // Below -p0 the EOS has no inverse; the floor keeps a wall that pulls hard finite (the diagnostics catch it).
  return p.rho0 * std::pow(std::max(pressure / p0 + 1, 1e-6), 1 / p.gamma);
}

namespace {

constexpr double kPi = 3.14159265358979323846;

// Elastic energy per unit mass, integral of p / rho^2 from rho0 to rho (0 at rest density).
double elastic_energy(double rho, const SolverParams& p) {
  const double p0 = p.rho0 * p.c0 * p.c0 / p.gamma;
  if (p.gamma == 1) return p0 * (std::log(rho / p.rho0) / p.rho0 + 1 / rho - 1 / p.rho0);
  const double g1 = p.gamma - 1;
  return p0 * ((std::pow(rho / p.rho0, g1) - 1) / (g1 * p.rho0) + 1 / rho - 1 / p.rho0);
}

}  // namespace

// The dimension-independent interface of the solver core.
struct Simulation::Core {
  virtual ~Core() = default;
  virtual bool advance(double frame_dt) = 0;
  virtual Diagnostics diagnostics() const = 0;
  virtual int dim() const = 0;
  virtual std::size_t fluid_count() const = 0;
  virtual double time() const = 0;
  virtual const ParticleSetup& setup() const = 0;
  virtual std::vector<double> by_id(int what) const = 0;  // 0 positions, 1 velocities, 2 densities, 3 pressures
  virtual void write_frame(float* position, float* velocity) const = 0;
  virtual double particle_mass() const = 0;
};

namespace {

template <int D>
class Core final : public Simulation::Core {
 public:
  Core(const Scene& scene, const SolverParams& prm)
      : prm_(prm), scene_(scene), kernel_(prm.kernel, D, prm.h_ratio * prm.dx), solids_(scene_, prm.dx, prm.wall_layers) {
    setup_ = sample_scene(scene_, prm.dx, prm.wall_layers);
    nf_ = setup_.fluid.size() / D;
    nw_ = setup_.wall.size() / D;
    n_ = nf_ + nw_;
    parallel_ = n_ >= 2048;
    mass_ = prm.rho0 * std::pow(prm.dx, D);
    x_ = setup_.fluid;
    x_.insert(x_.end(), setup_.wall.begin(), setup_.wall.end());
    v_ = setup_.fluid_velocity;
    v_.resize(n_ * D, 0.0);
    rho_.assign(n_, prm.rho0);
    p_.assign(n_, 0.0);
    vol_.assign(n_, mass_ / prm.rho0);
    a_.assign(nf_ * D, 0.0);
    drho_.assign(nf_, 0.0);
    id_.resize(nf_);
    for (std::size_t i = 0; i < nf_; ++i) id_[i] = i;
    for (int k = 0; k < D; ++k) g_full_[k] = scene.gravity[k];
    init_grid();
    dt_limit_ = step_limit();
    substeps_ = prm.substeps;
    // Lists for about 1.5 times the neighbours of a particle in the lattice; they grow when needed.
    cap_ = std::size_t(1.5 * std::pow(2 * kernel_.support() / prm.dx, D)) + 8;
    sort_walls();
    sort_fluid();
    neighbour_lists(kernel_.support() * kernel_.support());
    accelerations(0);
  }

  int dim() const override { return D; }
  std::size_t fluid_count() const override { return nf_; }
  double time() const override { return t_; }
  const ParticleSetup& setup() const override { return setup_; }
  double particle_mass() const override { return mass_; }

  bool advance(double frame_dt) override {
    if (substeps_ <= 0)
      for (substeps_ = 1; frame_dt / substeps_ > dt_limit_;) substeps_ *= 2;
    const State start = save();
    for (int refinement = 0;; ++refinement) {
      const double dt = frame_dt / substeps_;
      bool ok = true;
      for (int s = 0; s < substeps_ && ok; ++s) ok = substep(dt, frame_dt);
      if (ok) break;
      restore(start);
      if (refinement == prm_.max_refinements) {
        step_limit_ = true;
        return false;
      }
      substeps_ *= 2;
    }
    return true;
  }

  Diagnostics diagnostics() const override {
    Diagnostics d;
    d.time = t_;
    d.substeps = substeps_;
    d.step_limit = step_limit_;
    d.cfl_speed = 0.25 * kernel_.h() / last_dt() - prm_.c0;
    double err_sum = 0, energy = 0;
    for (std::size_t i = 0; i < nf_; ++i) {
      const double* x = &x_[i * D];
      const double* v = &v_[i * D];
      double v2 = 0, gx = 0;
      for (int k = 0; k < D; ++k) {
        d.finite = d.finite && std::isfinite(x[k]) && std::isfinite(v[k]);
        v2 += v[k] * v[k];
        gx += g_full_[k] * x[k];
      }
      d.finite = d.finite && std::isfinite(rho_[i]);
      const double err = std::abs(rho_[i] / prm_.rho0 - 1);
      d.max_density_error = std::max(d.max_density_error, err);
      err_sum += err;
      d.max_speed = std::max(d.max_speed, std::sqrt(v2));
      energy += mass_ * (0.5 * v2 - gx + elastic_energy(rho_[i], prm_));
      if (solids_.depth(x) > prm_.dx) ++d.in_solid;
      if (solids_.outside(x)) ++d.outside;
    }
    d.mean_density_error = nf_ ? err_sum / double(nf_) : 0;
    d.energy = energy;
    return d;
  }

  std::vector<double> by_id(int what) const override {
    const std::size_t w = what < 2 ? D : 1;
    std::vector<double> out(nf_ * w);
    for (std::size_t i = 0; i < nf_; ++i)
      for (std::size_t k = 0; k < w; ++k) {
        const double value = what == 0   ? x_[i * D + k]
                             : what == 1 ? v_[i * D + k]
                             : what == 2 ? rho_[i]
                                         : tait_pressure(rho_[i], prm_);
        out[id_[i] * w + k] = value;
      }
    return out;
  }

  void write_frame(float* position, float* velocity) const override {
    for (std::size_t i = 0; i < nf_; ++i)
      for (int k = 0; k < D; ++k) {
        position[id_[i] * D + k] = float(x_[i * D + k]);
        velocity[id_[i] * D + k] = float(v_[i * D + k]);
      }
  }

 private:
  // What a frame restarts from when it is redone with more substeps (the walls' extrapolated state included:
  // the first continuity pass reads it).
  struct State {
    std::vector<double> x, v, rho, vol, a;
    std::vector<std::size_t> id;
    double t;
  };

  State save() const {
    return {std::vector<double>(x_.begin(), x_.begin() + long(nf_ * D)), v_, rho_, vol_, a_, id_, t_};
  }

  void restore(const State& s) {
    std::copy(s.x.begin(), s.x.end(), x_.begin());
    v_ = s.v;
    rho_ = s.rho;
    vol_ = s.vol;
    a_ = s.a;
    id_ = s.id;
    t_ = s.t;
  }

  double last_dt() const { return frame_dt_ > 0 ? frame_dt_ / substeps_ : std::numeric_limits<double>::infinity(); }

  // The time-step limits of sph.md 1 for the start: CFL with the speed of a fall across the domain (or the
  // initial speed), force with gravity, viscosity. The first advance picks the smallest power of two of
  // substeps per frame that satisfies them.
  double step_limit() const {
    double gmag = 0, vmax = 0, extent = 0;
    for (int k = 0; k < D; ++k) {
      gmag += g_full_[k] * g_full_[k];
      extent = std::max(extent, scene_.domain[k][1] - scene_.domain[k][0]);
    }
    gmag = std::sqrt(gmag);
    for (std::size_t i = 0; i < nf_; ++i) {
      double v2 = 0;
      for (int k = 0; k < D; ++k) v2 += v_[i * D + k] * v_[i * D + k];
      vmax = std::max(vmax, std::sqrt(v2));
    }
    const double h = kernel_.h();
    const double u_ref = std::max(vmax, std::sqrt(2 * gmag * extent));
    double dt = 0.25 * h / (prm_.c0 + u_ref);
    if (gmag > 0) dt = std::min(dt, 0.25 * std::sqrt(h / gmag));
    if (prm_.nu > 0) dt = std::min(dt, 0.125 * h * h / prm_.nu);
    return dt;
  }

  // One symplectic Euler substep: kick with the rates of the last state, drift, then the density from the new
  // positions and velocities, and the accelerations from the new density. Evaluating the continuity equation
  // with the kicked velocities is what keeps the acoustic modes stable (rates from one state for both would be
  // forward Euler for them). False when the new state violates the CFL or force limit for dt.
  bool substep(double dt, double frame_dt) {
    frame_dt_ = frame_dt;
    const long nf = long(nf_);
#pragma omp parallel for schedule(static) if (parallel_)
    for (long i = 0; i < nf; ++i)
      for (int k = 0; k < D; ++k) {
        v_[i * D + k] += dt * a_[i * D + k];
        x_[i * D + k] += dt * v_[i * D + k];
      }
    t_ += dt;
    sort_fluid();
    neighbour_lists(kernel_.support() * kernel_.support());
#pragma omp parallel for schedule(static) if (parallel_)
    for (long i = 0; i < nf; ++i) drho_[i] = density_rate(std::size_t(i));
    const auto [vmax2, amax2] = accelerations(dt);
    const double h = kernel_.h();
    // Written so that NaN fails too.
    return dt <= 0.25 * h / (prm_.c0 + std::sqrt(vmax2)) && dt <= 0.25 * std::sqrt(h / std::sqrt(amax2));
  }

  std::array<double, D> gravity_now() const {
    std::array<double, D> g;
    double f = 1;
    if (prm_.gravity_ramp > 0 && t_ < prm_.gravity_ramp)
      f = 0.5 * (std::sin((-0.5 + t_ / prm_.gravity_ramp) * kPi) + 1);
    for (int k = 0; k < D; ++k) g[k] = f * g_full_[k];
    return g;
  }

  // ---- neighbour grid: cells of half the kernel support over the walls' extent (5^d cells around a particle
  // cover its support with 30% fewer candidates in 2D than 3^d cells of the full support). The fluid is put into cell order
  // by a counting sort every substep, so that a cell's particles are contiguous and neighbours are close in
  // memory; the static walls are sorted once.
  void init_grid() {
    cell_ = 0.5 * kernel_.support();
    ncells_ = 1;
    for (int k = 0; k < D; ++k) {
      const double margin = (prm_.wall_layers + 1) * prm_.dx;
      lo_[k] = scene_.domain[k][0] - margin;
      dims_[k] = std::max(1L, long(std::ceil((scene_.domain[k][1] + margin - lo_[k]) / cell_)));
      stride_[k] = ncells_;
      ncells_ *= dims_[k];
    }
  }

  long cell_coord(double x, int k) const {
    // Particles beyond the grid (escaping ones) share its edge cells: still correct, only slower.
    const double c = std::floor((x - lo_[k]) / cell_);
    return c < 0 ? 0 : c >= double(dims_[k]) ? dims_[k] - 1 : long(c);
  }

  // Counting sort of particles [first, first + count) by cell (histogram, prefix sum, scatter): `start` gets
  // the cell offsets relative to `first`, perm_ the old index of each new slot.
  void sort_cells(std::size_t first, std::size_t count, std::vector<long>& start) {
    start.assign(std::size_t(ncells_) + 1, 0);
    cell_of_.resize(count);
    for (std::size_t i = 0; i < count; ++i) {
      long c = 0;
      for (int k = 0; k < D; ++k) c += cell_coord(x_[(first + i) * D + k], k) * stride_[k];
      cell_of_[i] = c;
      ++start[std::size_t(c) + 1];
    }
    for (long c = 0; c < ncells_; ++c) start[std::size_t(c) + 1] += start[std::size_t(c)];
    fill_.assign(start.begin(), start.end() - 1);
    perm_.resize(count);
    for (std::size_t i = 0; i < count; ++i) perm_[std::size_t(fill_[std::size_t(cell_of_[i])]++)] = i;
  }

  // Applies perm_ to w values per particle of `a` from particle `first` on.
  template <class T>
  void permute(std::vector<T>& a, std::size_t first, std::size_t w) {
    std::vector<T> b(perm_.size() * w);
    for (std::size_t i = 0; i < perm_.size(); ++i)
      for (std::size_t k = 0; k < w; ++k) b[i * w + k] = a[(first + perm_[i]) * w + k];
    std::copy(b.begin(), b.end(), a.begin() + long(first * w));
  }

  void sort_walls() {
    sort_cells(nf_, nw_, wall_start_);
    permute(x_, nf_, D);
  }

  void sort_fluid() {
    sort_cells(0, nf_, fluid_start_);
    permute(x_, 0, D);
    permute(v_, 0, D);
    permute(rho_, 0, 1);
    permute(vol_, 0, 1);
    permute(a_, 0, D);
    permute(id_, 0, 1);
  }

  // Calls f(j) for every particle j in the cells around particle i (i itself included), fluid then walls per
  // row of cells, in a fixed order.
  template <class F>
  void for_candidates(std::size_t i, bool walls, F&& f) const {
    long c[3] = {0, 0, 0};
    for (int k = 0; k < D; ++k) c[k] = cell_coord(x_[i * D + k], k);
    const long x0 = std::max(0L, c[0] - 2), x1 = std::min(dims_[0] - 1, c[0] + 2);
    const int rows = D == 1 ? 1 : D == 2 ? 5 : 25;
    for (int r = 0; r < rows; ++r) {
      long base = 0;
      bool inside = true;
      if (D >= 2) {
        const long cy = c[1] + r % 5 - 2;
        inside = cy >= 0 && cy < dims_[1];
        base += cy * stride_[1];
      }
      if (D == 3) {
        const long cz = c[2] + r / 5 - 2;
        inside = inside && cz >= 0 && cz < dims_[2];
        base += cz * stride_[2];
      }
      if (!inside) continue;
      const std::size_t lo = std::size_t(base + x0), hi = std::size_t(base + x1 + 1);
      for (long s = fluid_start_[lo]; s < fluid_start_[hi]; ++s) f(std::size_t(s));
      if (walls)
        for (long s = wall_start_[lo]; s < wall_start_[hi]; ++s) f(nf_ + std::size_t(s));
    }
  }

  // ---- rates on the current grid: pressure, wall extrapolation, then momentum for every fluid particle.
  // The density first advances by dt with the continuity rates; returns the max |v|^2 and |a|^2.
  std::pair<double, double> accelerations(double dt) {
    const long nf = long(nf_), n = long(n_);
#pragma omp parallel for schedule(static) if (parallel_)
    for (long i = 0; i < nf; ++i) {
      rho_[i] += dt * drho_[i];
      p_[i] = tait_pressure(rho_[i], prm_);
      vol_[i] = mass_ / rho_[i];
    }
    const std::array<double, D> g = gravity_now();
    const double support2 = kernel_.support() * kernel_.support();
#pragma omp parallel for schedule(static) if (parallel_)
    for (long w = nf; w < n; ++w) wall_state(std::size_t(w), g, support2);
    double vmax2 = 0, amax2 = 0;
#pragma omp parallel for schedule(static) if (parallel_) reduction(max : vmax2, amax2)
    for (long i = 0; i < nf; ++i) {
      momentum_rate(std::size_t(i), g);
      double v2 = 0, a2 = 0;
      for (int k = 0; k < D; ++k) {
        v2 += v_[i * D + k] * v_[i * D + k];
        a2 += a_[i * D + k] * a_[i * D + k];
      }
      vmax2 = std::max(vmax2, v2);
      amax2 = std::max(amax2, a2);
    }
    return {vmax2, amax2};
  }

  // The neighbour lists of one substep: for every fluid particle its fluid and wall neighbours j within the
  // support and fw = (dW/dr)/r (grad_i W_ij = fw r_ij), in grid order, for the continuity and momentum passes.
  void neighbour_lists(double support2) {
    for (;;) {
      nb_j_.resize(nf_ * cap_);
      nb_fw_.resize(nf_ * cap_);
      nb_count_.resize(nf_);
      const long nf = long(nf_);
#pragma omp parallel for schedule(static) if (parallel_)
      for (long i = 0; i < nf; ++i) list_neighbours(std::size_t(i), support2);
      // A list that outgrew its capacity was only counted: grow to the largest and redo.
      std::size_t most = 0;
      for (std::size_t i = 0; i < nf_; ++i) most = std::max(most, nb_count_[i]);
      if (most <= cap_) return;
      cap_ = most + most / 4;
    }
  }

  void list_neighbours(std::size_t i, double support2) {
    const double* xi = &x_[i * D];
    std::uint32_t* js = &nb_j_[i * cap_];
    double* fws = &nb_fw_[i * cap_];
    std::size_t count = 0;
    for_candidates(i, true, [&](std::size_t j) {
      double r2 = 0;
      for (int k = 0; k < D; ++k) {
        const double r = xi[k] - x_[j * D + k];
        r2 += r * r;
      }
      if (r2 >= support2 || r2 == 0) return;
      if (count < cap_) {
        const double rr = std::sqrt(r2);
        js[count] = std::uint32_t(j);
        fws[count] = kernel_.dw(rr) / rr;
      }
      ++count;
    });
    nb_count_[i] = count;
  }

  // Continuity: d rho_i / dt = rho_i sum_j V_j (v_i - v_j) . grad_i W_ij, walls with their own velocity (0)
  // and the volume of their last extrapolated density.
  double density_rate(std::size_t i) const {
    const double* xi = &x_[i * D];
    const double* vi = &v_[i * D];
    double div = 0;
    for (std::size_t n = 0; n < nb_count_[i]; ++n) {
      const std::size_t j = nb_j_[i * cap_ + n];
      double vg = 0;
      for (int k = 0; k < D; ++k) vg += (j >= nf_ ? vi[k] : vi[k] - v_[j * D + k]) * (xi[k] - x_[j * D + k]);
      div += vol_[j] * nb_fw_[i * cap_ + n] * vg;
    }
    return rho_[i] * div;
  }

  // Adami 2012: the wall's pressure extrapolated from the fluid around it (hydrostatic correction with the
  // wall's acceleration, 0 for static walls), its density by the inverse EOS, and the ghost velocity
  // 2 v_wall - u~ (v_wall = 0) for the viscous terms.
  void wall_state(std::size_t w, const std::array<double, D>& g, double support2) {
    double sw = 0, sp = 0, sv[D] = {}, sr[D] = {};
    const double* xw = &x_[w * D];
    for_candidates(w, false, [&](std::size_t f) {
      double r[D], r2 = 0;
      for (int k = 0; k < D; ++k) {
        r[k] = xw[k] - x_[f * D + k];
        r2 += r[k] * r[k];
      }
      if (r2 >= support2) return;
      const double W = kernel_.w(std::sqrt(r2));
      sw += W;
      sp += p_[f] * W;
      for (int k = 0; k < D; ++k) {
        sv[k] += v_[f * D + k] * W;
        sr[k] += rho_[f] * r[k] * W;
      }
    });
    if (sw <= 0) {
      p_[w] = 0;
      rho_[w] = prm_.rho0;
      vol_[w] = mass_ / prm_.rho0;
      for (int k = 0; k < D; ++k) v_[w * D + k] = 0;
      return;
    }
    double gr = 0;
    for (int k = 0; k < D; ++k) gr += g[k] * sr[k];
    p_[w] = (sp + gr) / sw;
    rho_[w] = tait_density(p_[w], prm_);
    vol_[w] = mass_ / rho_[w];
    for (int k = 0; k < D; ++k) v_[w * D + k] = -sv[k] / sw;
  }

  // Momentum (Adami 2012): pressure and viscous pair terms weighted by V_i^2 + V_j^2, plus artificial viscosity,
  // each pair term the exact negation of its (j, i) counterpart.
  void momentum_rate(std::size_t i, const std::array<double, D>& g) {
    const double* xi = &x_[i * D];
    const double* vi = &v_[i * D];
    const double rhoi = rho_[i], pi = p_[i], Vi = vol_[i];
    const double h = kernel_.h();
    const double eta = prm_.nu * prm_.rho0;
    const double av = mass_ * mass_ * prm_.alpha * h * prm_.c0;
    double force[D] = {};
    for (std::size_t n = 0; n < nb_count_[i]; ++n) {
      const std::size_t j = nb_j_[i * cap_ + n];
      const double fw = nb_fw_[i * cap_ + n];
      double r[D], r2 = 0;
      for (int k = 0; k < D; ++k) {
        r[k] = xi[k] - x_[j * D + k];
        r2 += r[k] * r[k];
      }
      const double rhoj = rho_[j], pj = p_[j], Vj = vol_[j];
      // For a wall, v_j is its ghost velocity.
      double vij[D], vr = 0;
      for (int k = 0; k < D; ++k) {
        vij[k] = vi[k] - v_[j * D + k];
        vr += vij[k] * r[k];
      }
      const double pt = (rhoj * pi + rhoi * pj) / (rhoi + rhoj);
      const double vv = Vi * Vi + Vj * Vj;
      const double press = -vv * pt * fw;
      const double visc = vv * eta * fw;
      const double art = vr < 0 ? av * vr / (0.5 * (rhoi + rhoj) * (r2 + 0.01 * h * h)) * fw : 0.0;
      for (int k = 0; k < D; ++k) force[k] += (press + art) * r[k] + visc * vij[k];
    }
    for (int k = 0; k < D; ++k) a_[i * D + k] = force[k] / mass_ + g[k];
  }

  SolverParams prm_;
  Scene scene_;
  Kernel kernel_;
  SolidMap solids_;
  ParticleSetup setup_;
  std::size_t nf_ = 0, nw_ = 0, n_ = 0;
  double mass_ = 0;
  std::vector<double> x_, v_, rho_, p_, vol_;  // fluid first, then walls (ghost velocity, extrapolated state)
  std::vector<double> a_, drho_;         // fluid only
  std::vector<std::size_t> id_;                   // initial index of the fluid particle in each slot
  std::array<double, D> g_full_{};
  double t_ = 0, frame_dt_ = 0, dt_limit_ = 0;
  int substeps_ = 0;
  bool step_limit_ = false;
  bool parallel_ = false;  // threads only pay off above a few thousand particles
  // grid
  double cell_ = 0;
  std::array<double, D> lo_{};
  std::array<long, D> dims_{}, stride_{};
  long ncells_ = 0;
  std::vector<long> fluid_start_, wall_start_, fill_, cell_of_;  // cell offsets into the fluid and the walls
  std::vector<std::size_t> perm_;
  // neighbour lists, cap_ entries per fluid particle
  std::size_t cap_ = 0;
  std::vector<std::uint32_t> nb_j_;
  std::vector<double> nb_fw_;
  std::vector<std::size_t> nb_count_;
};

}  // namespace

Simulation::Simulation(const Scene& scene, const SolverParams& params) {
  switch (scene.dim) {
    case 1: core_ = std::make_unique<sph::Core<1>>(scene, params); break;
    case 2: core_ = std::make_unique<sph::Core<2>>(scene, params); break;
    case 3: core_ = std::make_unique<sph::Core<3>>(scene, params); break;
    default: throw std::invalid_argument("dimension must be 1, 2 or 3, found " + std::to_string(scene.dim));
  }
}

Simulation::~Simulation() = default;
bool Simulation::advance(double frame_dt) { return core_->advance(frame_dt); }
Diagnostics Simulation::diagnostics() const { return core_->diagnostics(); }
int Simulation::dim() const { return core_->dim(); }
std::size_t Simulation::fluid_count() const { return core_->fluid_count(); }
double Simulation::time() const { return core_->time(); }
const ParticleSetup& Simulation::setup() const { return core_->setup(); }
std::vector<double> Simulation::positions() const { return core_->by_id(0); }
std::vector<double> Simulation::velocities() const { return core_->by_id(1); }
std::vector<double> Simulation::densities() const { return core_->by_id(2); }
std::vector<double> Simulation::pressures() const { return core_->by_id(3); }
void Simulation::write_frame(float* position, float* velocity) const { core_->write_frame(position, velocity); }

Vec3 Simulation::momentum() const {
  const auto v = velocities();
  const std::size_t d = std::size_t(dim());
  const double m = core_->particle_mass();
  Vec3 p{};
  for (std::size_t i = 0; i < v.size(); ++i) p[i % d] += m * v[i];
  return p;
}

}  // namespace dmcf::sph
