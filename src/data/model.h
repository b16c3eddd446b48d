// The in-memory data-set model every format reads into and writes from. Plain vectors, no torch: a data set is
// streamed trajectory by trajectory (data/dataset.h), so only one trajectory is held at a time.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "data/boundary.h"

namespace dmcf::data {

// What a particle type id means. Ids stay as the source has them (a GNS water particle is 5, a LagrangeBench
// fluid particle 0); the data set's role table says what each id is.
enum class Role { fluid, static_boundary, kinematic, rigid };

const char* role_name(Role r);
Role role_from_name(const std::string& name);  // throws std::invalid_argument for an unknown name

struct Trajectory {
  std::int64_t key = 0;  // GNS context "key", the HDF5 group number, or the index within a DMCF split
  int dim = 0;
  std::int64_t frames = 0;
  std::int64_t particles = 0;
  std::vector<float> position;              // [frames, particles, dim]; empty after a header-only read
  std::vector<std::int64_t> particle_type;  // [particles]
  std::vector<float> velocity;              // [frames, particles, dim] or empty
  std::vector<float> step_context;          // [frames, context width] (GNS step_context) or empty
  std::vector<float> gravity;               // [dim] or empty when the source has none
  double dt = 0;                            // 0 when unknown
  std::vector<float> boundary_position;     // [boundary points, dim]: static wall samples, or empty
  std::vector<float> boundary_normal;       // [boundary points, dim], unit normals into the fluid
  std::vector<float> mass;                  // [particles] or empty (DMCF "m")
  std::vector<float> viscosity;             // [particles] or empty (DMCF "viscosity")
  std::string scene_id;                     // DMCF "scene_id", or empty

  std::int64_t boundary_points() const { return dim ? std::int64_t(boundary_position.size()) / dim : 0; }
};

// Data-set metadata. The typed fields are those the formats share; every other key a source carries stays in
// `extra` and is written back unchanged.
struct Metadata {
  int dim = 0;
  double dt = 0;                                 // 0 when unknown
  std::vector<std::array<double, 2>> bounds;     // [dim] of {min, max}, or empty
  double connectivity_radius = 0;                // 0 when unknown
  std::int64_t frames = 0;                       // frames per trajectory when all agree, else 0
  std::vector<double> vel_mean, vel_std;         // per dim, position units per step; empty when unknown
  std::vector<double> acc_mean, acc_std;
  std::vector<double> context_mean, context_std; // GNS step_context statistics, or empty
  std::map<std::int64_t, Role> roles;            // type id -> role
  // What the data set's trajectories share beyond the formats' own keys (ours, in every metadata.json), so that
  // a format without room for them per trajectory (GNS) keeps them; every reader gives them to trajectories that
  // lack them:
  std::vector<double> gravity;                   // [dim]: the gravity of every trajectory, or empty
  std::optional<WallSampling> sampled_walls;     // the boundary samples are this lattice around the bounds
  bool forward_difference_velocity = false;      // the velocities are (x[t+1] - x[t]) / dt, the last repeated
  nlohmann::json extra = nlohmann::json::object();
};

// Completes `t` from what the data set's metadata says every trajectory has (dt, gravity, walls sampled from the
// bounds, forward-difference velocities), where the trajectory has none of its own.
void complete_from_metadata(Trajectory& t, const Metadata& md);

// v_t = (x_{t+1} - x_t) / dt in float32 from float64 differences, the last frame repeating the one before (the
// reference DMCF conversion); `row` floats per frame. Empty for fewer than 2 frames.
std::vector<float> forward_difference_velocity(const std::vector<float>& position, std::size_t frames,
                                               std::size_t row, double dt);

// The role tables of the formats that have fixed conventions.
std::map<std::int64_t, Role> gns_roles();           // 3 kinematic, everything else simulated material
std::map<std::int64_t, Role> lagrangebench_roles(); // 0 fluid, 1 static wall, 2 moving wall, 3 rigid body

// Throws std::runtime_error naming the first non-finite value of the trajectory's arrays, with the frame and the
// particle for positions and velocities ("frame 3, particle 2: velocity[3, 2, 0] is Inf"); the frames are counted
// from `first_frame` (that of the trajectory's first frame, for a part of a trajectory).
void check_finite(const Trajectory& t, std::int64_t first_frame = 0);

// Throws std::runtime_error when the array sizes disagree with frames/particles/dim.
void check_shapes(const Trajectory& t);

// JSON helpers for metadata files: each throws std::runtime_error "FILE: key 'K': expected E, found F".
namespace json_field {
bool has(const nlohmann::json& j, const char* key);
double number(const nlohmann::json& j, const char* key, const std::string& file);
std::int64_t integer(const nlohmann::json& j, const char* key, const std::string& file);
std::vector<double> numbers(const nlohmann::json& j, const char* key, std::size_t count, const std::string& file);
std::vector<std::array<double, 2>> bounds(const nlohmann::json& j, const char* key, std::size_t dim,
                                          const std::string& file);
}  // namespace json_field

// The role table as metadata.json stores it: {"5": "fluid", "3": "kinematic"}.
nlohmann::json roles_to_json(const std::map<std::int64_t, Role>& roles);
std::map<std::int64_t, Role> roles_from_json(const nlohmann::json& j, const std::string& file);

}  // namespace dmcf::data
