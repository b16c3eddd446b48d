#include "sph/generate.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "output/output.h"

namespace dmcf::sph {

namespace fs = std::filesystem;

namespace {

std::string fmt(const char* f, double a, double b) {
  char buf[160];
  std::snprintf(buf, sizeof buf, f, a, b);
  return buf;
}

// The energy a scene's motion is measured against: falling across the domain plus the initial kinetic energy.
double energy_scale(const Simulation& sim, const Scene& s, const SolverParams& p) {
  double g2 = 0, extent = 0, v2max = 0;
  for (int k = 0; k < s.dim; ++k) {
    g2 += s.gravity[k] * s.gravity[k];
    extent = std::max(extent, s.domain[k][1] - s.domain[k][0]);
  }
  const auto v = sim.velocities();
  for (std::size_t i = 0; i < v.size(); i += std::size_t(s.dim)) {
    double v2 = 0;
    for (int k = 0; k < s.dim; ++k) v2 += v[i + std::size_t(k)] * v[i + std::size_t(k)];
    v2max = std::max(v2max, v2);
  }
  const double m_total = double(sim.fluid_count()) * p.rho0 * std::pow(p.dx, s.dim);
  return m_total * (std::sqrt(g2) * extent + 0.5 * v2max) + 1e-300;
}

void write_json(const std::string& file, const nlohmann::json& j) {
  std::ofstream f(file);
  f << j.dump(2) << "\n";
  if (!f.flush()) throw std::runtime_error(file + ": cannot write");
}

}  // namespace

std::string check_frame(const Diagnostics& d, const GeneratorConfig& c, double energy_min, double scale,
                        bool after_ramp) {
  const Limits& l = c.limits;
  if (!d.finite) return "NaN or infinity in the fluid state";
  if (d.step_limit) return "CFL or force limit still violated at " + std::to_string(d.substeps) + " substeps per frame";
  if (d.max_density_error > l.max_density_error)
    return fmt("density error %.4g above the limit %.4g", d.max_density_error, l.max_density_error);
  if (d.mean_density_error > l.max_mean_density_error)
    return fmt("mean density error %.4g above the limit %.4g", d.mean_density_error, l.max_mean_density_error);
  if (d.max_speed > l.max_mach * c.solver.c0)
    return fmt("speed %.4g m/s above max_mach x c0 = %.4g m/s", d.max_speed, l.max_mach * c.solver.c0);
  if (d.in_solid) return std::to_string(d.in_solid) + " fluid particles inside solids";
  if (d.outside) return std::to_string(d.outside) + " fluid particles outside the box";
  if (after_ramp && d.energy - energy_min > l.energy_rise * scale)
    return fmt("total energy rose by %.4g of the scene's scale (limit %.4g)", (d.energy - energy_min) / scale,
               l.energy_rise);
  return "";
}

SceneOutcome run_scene(const Scene& scene, const GeneratorConfig& c, std::int64_t fluid_type, data::Trajectory& out,
                       const FrameFn& on_frame) {
  SceneOutcome res;
  Simulation sim(scene, c.solver);
  const std::size_t n = sim.fluid_count(), dim = std::size_t(c.dim), T = std::size_t(c.frames);
  if (!n) {
    res.reason = "no fluid particles";
    res.failed_frame = 0;
    return res;
  }
  const ParticleSetup& setup = sim.setup();
  out.dim = c.dim;
  out.frames = c.frames;
  out.particles = std::int64_t(n);
  out.position.assign(T * n * dim, 0.0f);
  out.velocity.assign(T * n * dim, 0.0f);
  out.particle_type.assign(n, fluid_type);
  out.gravity.assign(scene.gravity.begin(), scene.gravity.begin() + c.dim);
  out.dt = c.frame_dt;
  out.boundary_position.assign(setup.boundary.begin(), setup.boundary.end());
  out.boundary_normal.assign(setup.boundary_normal.begin(), setup.boundary_normal.end());
  out.mass.assign(n, float(c.solver.rho0 * std::pow(c.solver.dx, c.dim)));
  out.viscosity.clear();
  out.step_context.clear();
  out.scene_id = scene.name;
  sim.write_frame(out.position.data(), out.velocity.data());
  const double scale = energy_scale(sim, scene, c.solver);
  double energy_min = INFINITY;
  for (std::size_t f = 1; f < T; ++f) {
    sim.advance(c.frame_dt);
    const Diagnostics d = sim.diagnostics();
    const bool after_ramp = d.time >= c.solver.gravity_ramp;
    res.max_density_error = std::max(res.max_density_error, d.max_density_error);
    res.substeps = d.substeps;
    const std::string why = check_frame(d, c, energy_min, scale, after_ramp);
    if (!why.empty()) {
      res.reason = why;
      res.failed_frame = long(f);
      return res;
    }
    if (after_ramp) energy_min = std::min(energy_min, d.energy);
    sim.write_frame(&out.position[f * n * dim], &out.velocity[f * n * dim]);
    if (on_frame) on_frame(long(f), long(T), sim);
  }
  res.ok = true;
  return res;
}

GenerateSummary generate_dataset(const GeneratorConfig& c, const std::string& out_dir, const GenerateOptions& o) {
  const fs::path out(out_dir);
  output::check_target(out_dir, o.overwrite);
  const std::uint64_t seed = o.seed ? *o.seed : c.seed;
  const std::int64_t fluid_type = o.format == data::Format::gns ? 5 : 0;  // GNS water, LagrangeBench fluid

  data::Metadata md;
  md.dim = c.dim;
  md.dt = c.frame_dt;
  for (int k = 0; k < c.dim; ++k) md.bounds.push_back(c.domain[k]);
  md.connectivity_radius = c.connectivity_radius;
  md.roles = {{fluid_type, data::Role::fluid}};
  const SolverParams& s = c.solver;
  md.extra["dx"] = s.dx;
  md.extra["generator"] = {{"program", "dmcf generate"},
                           {"config", c.file},
                           {"name", c.name},
                           {"seed", seed},
                           {"solver",
                            {{"method", "WCSPH, Adami 2012 generalized wall boundary"},
                             {"kernel", kernel_name(s.kernel)},
                             {"smoothing_length", s.h_ratio * s.dx},
                             {"density", s.rho0},
                             {"sound_speed", s.c0},
                             {"gamma", s.gamma},
                             {"viscosity", s.nu},
                             {"artificial_viscosity", s.alpha},
                             {"gravity_ramp", s.gravity_ramp},
                             {"wall_layers", s.wall_layers}}}};

  const std::vector<std::string> splits = split_names(c);
  long total = 0;
  for (const auto& sp : splits) {
    if (c.random)
      for (const auto& [name, count] : c.random->splits)
        if (name == sp) total += count;
    for (const auto& f : c.scenes)
      if (f.split == sp) ++total;
  }

  GenerateSummary sum;
  nlohmann::json scenes_log = nlohmann::json::array();
  output::write_directory(out, [&](const fs::path& tmp) {
    // GNS holds positions (its velocities are position differences, its walls the bounds): the simulator's
    // velocities, wall samples, masses, scene names and a gravity that varies between scenes are left out.
    data::WriteOptions gns_holds;
    gns_holds.allow_loss = {data::Field::velocity, data::Field::boundary, data::Field::mass, data::Field::scene_id,
                            data::Field::gravity};
    auto writer = data::make_writer(o.format, tmp.string(), md, gns_holds);
    data::Trajectory t;
    long done = 0;
    for (const auto& sp : splits) {
      writer->begin_split(sp);
      std::int64_t key = 0;
      const auto emit = [&](const Scene& scene, const SceneOutcome& res, int attempts, std::uint64_t scene_seed) {
        t.key = key++;
        writer->write(t);
        ++sum.scenes;
        scenes_log.push_back({{"split", sp}, {"name", scene.name}, {"attempts", attempts}, {"seed", scene_seed},
                              {"particles", t.particles}, {"substeps_per_frame", res.substeps},
                              {"max_density_error", res.max_density_error}});
      };
      const auto frame_fn = [&](const std::string& name) {
        return [&, name](long f, long frames, const Simulation&) {
          if (o.progress) o.progress(name, done, total, f, frames);
        };
      };
      long count = 0;
      if (c.random)
        for (const auto& [name, n] : c.random->splits)
          if (name == sp) count += n;
      for (long i = 0; i < count; ++i, ++done) {
        for (int attempt = 0;; ++attempt) {
          if (attempt == c.limits.max_attempts)
            throw std::runtime_error(c.file + ": split " + sp + " scene " + std::to_string(i) + ": all " +
                                     std::to_string(attempt) + " attempts failed (limits.max_attempts)");
          const std::uint64_t ss = scene_seed(seed, sp, i, attempt);
          Scene scene = sample_random_scene(c, ss);
          char name[64];
          std::snprintf(name, sizeof name, "%s_%04ld", sp.c_str(), i);
          scene.name = name;
          const SceneOutcome res = run_scene(scene, c, fluid_type, t, frame_fn(scene.name));
          sum.frames += res.ok ? c.frames : res.failed_frame;
          if (res.ok) {
            emit(scene, res, attempt + 1, ss);
            break;
          }
          ++sum.discarded;
          if (o.log)
            o.log("discarded " + scene.name + " (attempt " + std::to_string(attempt + 1) + ", seed " +
                  std::to_string(ss) + ") at frame " + std::to_string(res.failed_frame) + ": " + res.reason);
        }
      }
      for (const auto& f : c.scenes) {
        if (f.split != sp) continue;
        const SceneOutcome res = run_scene(f.scene, c, fluid_type, t, frame_fn(f.scene.name));
        if (!res.ok)
          throw std::runtime_error(c.file + ": scene '" + f.scene.name + "' failed at frame " +
                                   std::to_string(res.failed_frame) + ": " + res.reason);
        sum.frames += c.frames;
        emit(f.scene, res, 1, 0);
        ++done;
      }
      writer->end_split();
    }
    writer->finish();
    writer.reset();
    // The writers take the metadata before the first scene; what the run found goes into its own file.
    write_json((tmp / "generation.json").string(),
               {{"seed", seed}, {"config", c.file}, {"scenes", sum.scenes}, {"discarded", sum.discarded},
                {"simulated_frames", sum.frames}, {"scene_log", scenes_log}});
  });
  return sum;
}

}  // namespace dmcf::sph
