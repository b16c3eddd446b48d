// The views models take of a trajectory, shared by the DMCF writer and the scenes models read: its fluid
// particles with the static rest as boundary samples, and planar 3D data as 2D. No torch here.
#pragma once

#include <string>

#include "data/dataset.h"

namespace dmcf::data {

// The fluid particles of `t` (by md's particle roles), and its non-fluid particles, which must be static, as
// boundary samples with estimated normals (estimate_normals; options.normal_sigma, else half a cell of a 65-cell
// grid over the domain). Trajectories without boundary samples get walls sampled from the bounds when
// options.walls is set; missing velocities become forward differences (forward_difference_velocity), as in the
// reference conversion. Throws std::runtime_error naming the trajectory and the particle that moves.
Trajectory fluid_and_boundary(const Trajectory& t, const Metadata& md, const WriteOptions& options);

// "" when z is 0 in every position, velocity, gravity, boundary sample and normal of a 3D trajectory, else where
// it is not ("position z = 0.5 at frame 3, particle 2"); 3D only.
std::string first_nonzero_z(const Trajectory& t);

// A planar 3D trajectory as 2D; when it is not planar, throws std::runtime_error "<expected>, but <where z is
// not 0>" (first_nonzero_z).
void drop_z(Trajectory& t, const std::string& expected);

}  // namespace dmcf::data
