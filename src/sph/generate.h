// The data-set driver behind `dmcf generate`: simulates every scene of a config, checks each frame's
// diagnostics, discards and re-seeds failed scenes, and writes the trajectories with the data library's writers.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "data/dataset.h"
#include "data/model.h"
#include "sph/config.h"

namespace dmcf::sph {

// Why frame diagnostics fail a scene; empty when they pass. `energy_min` and `energy_scale` come from the
// run so far (see SceneRun).
std::string check_frame(const Diagnostics& d, const GeneratorConfig& c, double energy_min, double energy_scale,
                        bool after_ramp);

struct SceneOutcome {
  bool ok = false;
  std::string reason;  // when !ok: what failed, at which frame
  long failed_frame = -1;
  double max_density_error = 0;
  int substeps = 0;
};

// Called after every simulated frame that passed the checks (frame index, frames, the simulation in that frame's
// state).
using FrameFn = std::function<void(long frame, long frames, const Simulation& sim)>;

// Simulates one scene for c.frames frames into `out` (positions, velocities, boundary samples, gravity, dt,
// mass), checking every frame. `fluid_type` is the particle type id written.
SceneOutcome run_scene(const Scene& scene, const GeneratorConfig& c, std::int64_t fluid_type, data::Trajectory& out,
                       const FrameFn& on_frame = {});

struct GenerateOptions {
  data::Format format = data::Format::hdf5;
  std::optional<std::uint64_t> seed;  // overrides the config's
  bool overwrite = false;             // replace an existing output whole (else it is refused)
  // Progress: (split, scene index over all splits, scenes in all, frame, frames).
  std::function<void(const std::string&, long, long, long, long)> progress;
  std::function<void(const std::string&)> log;  // one line per discarded scene
};

struct GenerateSummary {
  long scenes = 0;
  long discarded = 0;
  long frames = 0;  // simulated, discarded runs included
};

// Writes the data set into `out_dir` (output::write_directory: complete or not at all; an existing non-empty
// out_dir is refused unless o.overwrite). Throws std::runtime_error.
GenerateSummary generate_dataset(const GeneratorConfig& c, const std::string& out_dir, const GenerateOptions& o);

}  // namespace dmcf::sph
