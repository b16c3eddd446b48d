// The solver behind Simulation: a core per dimension that composes the particle arrays (particles.h), the
// neighbour grid and lists (neighbour_grid.h), the equations (equations.h), the walls (walls.h), the time
// stepping (integrator.h) and the diagnostics (diagnostics.h).
#include "sph/solver.h"

#include <cmath>
#include <cstdint>
#include <stdexcept>

#include "sph/diagnostics.h"
#include "sph/equations.h"
#include "sph/integrator.h"
#include "sph/neighbour_grid.h"
#include "sph/particles.h"

namespace dmcf::sph {

double tait_pressure(double rho, const SolverParams& p) { return eos::pressure(rho, p); }

double tait_density(double pressure, const SolverParams& p) { return eos::density(pressure, p); }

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

// The fluid and walls of a scene at rest density, in the order of the setup.
template <int D>
Particles<D> particles(const ParticleSetup& setup, const SolverParams& prm) {
  Particles<D> ps;
  ps.nf = setup.fluid.size() / D;
  ps.nw = setup.wall.size() / D;
  ps.n = ps.nf + ps.nw;
  ps.parallel = ps.n >= 2048;
  ps.mass = prm.rho0 * std::pow(prm.dx, D);
  ps.x = setup.fluid;
  ps.x.insert(ps.x.end(), setup.wall.begin(), setup.wall.end());
  ps.v = setup.fluid_velocity;
  ps.v.resize(ps.n * D, 0.0);
  ps.rho.assign(ps.n, prm.rho0);
  ps.p.assign(ps.n, 0.0);
  ps.vol.assign(ps.n, ps.mass / prm.rho0);
  ps.a.assign(ps.nf * D, 0.0);
  ps.drho.assign(ps.nf, 0.0);
  ps.id.resize(ps.nf);
  for (std::size_t i = 0; i < ps.nf; ++i) ps.id[i] = i;
  return ps;
}

template <int D>
class Core final : public Simulation::Core {
 public:
  Core(const Scene& scene, const SolverParams& prm)
      : prm_(prm),
        scene_(scene),
        kernel_(prm.kernel, D, prm.h_ratio * prm.dx),
        solids_(scene_, prm.dx, prm.wall_layers),
        setup_(sample_scene(scene_, prm.dx, prm.wall_layers)),
        ps_(particles<D>(setup_, prm)),
        grid_(scene_, prm, kernel_.support()),
        nb_(kernel_.support(), prm.dx),
        integrator_(scene_, prm_, kernel_, ps_, grid_, nb_) {
    grid_.sort_walls(ps_);
    grid_.sort_fluid(ps_);
    nb_.build(grid_, ps_, kernel_, kernel_.support() * kernel_.support());
    integrator_.accelerations(0);
  }
  Core(const Core&) = delete;
  Core& operator=(const Core&) = delete;

  int dim() const override { return D; }
  std::size_t fluid_count() const override { return ps_.nf; }
  double time() const override { return integrator_.time(); }
  const ParticleSetup& setup() const override { return setup_; }
  double particle_mass() const override { return ps_.mass; }
  bool advance(double frame_dt) override { return integrator_.advance(frame_dt); }
  Diagnostics diagnostics() const override { return sph::diagnostics(ps_, integrator_, prm_, kernel_, solids_); }
  std::vector<double> by_id(int what) const override { return sph::by_id(ps_, prm_, what); }
  void write_frame(float* position, float* velocity) const override { sph::write_frame(ps_, position, velocity); }

 private:
  SolverParams prm_;
  Scene scene_;
  Kernel kernel_;
  SolidMap solids_;
  ParticleSetup setup_;
  Particles<D> ps_;
  NeighbourGrid<D> grid_;
  NeighbourLists<D> nb_;
  Integrator<D> integrator_;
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
