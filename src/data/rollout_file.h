// rollout.h5, what `dmcf rollout` and `dmcf evaluate` write and `dmcf render` reads: root attributes dt, dim,
// model and groups "00000", ... with position [T, N, dim], optional ground_truth [T, N, dim], particle_type [N],
// optional fluid [N] (absent: all particles are fluid) and optional boundary [Nb, dim]. The reader reads frames
// one at a time, so long 3D rollouts do not have to fit in memory. No torch here.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace dmcf::data {

class RolloutFile {
 public:
  // Validates everything up front; throws std::runtime_error naming the file, the group and the dataset.
  RolloutFile(const std::string& path, std::size_t trajectory);
  ~RolloutFile();
  RolloutFile(const RolloutFile&) = delete;
  RolloutFile& operator=(const RolloutFile&) = delete;

  enum class Source { prediction, ground_truth };

  std::size_t frames() const { return frames_; }
  std::size_t particles() const { return particles_; }
  int dim() const { return dim_; }
  double dt() const { return dt_; }
  const std::string& model() const { return model_; }
  bool has_ground_truth() const { return has_ground_truth_; }
  const std::vector<std::uint8_t>& fluid() const { return fluid_; }
  const std::vector<float>& boundary() const { return boundary_; }  // [Nb * dim]

  // Frame t of one source as [N * dim].
  void read_frame(Source source, std::size_t t, std::vector<float>& out) const;

 private:
  struct Handles;
  std::unique_ptr<Handles> h_;
  std::string where_;  // "FILE: trajectory 00003" for messages
  std::size_t frames_ = 0, particles_ = 0;
  int dim_ = 0;
  double dt_ = 0;
  std::string model_;
  bool has_ground_truth_ = false;
  std::vector<std::uint8_t> fluid_;
  std::vector<float> boundary_;
};

// One trajectory for write_rollout_file: row-major arrays that outlive the call.
struct RolloutRecord {
  std::string group;  // "%05d": the trajectory's index within its split
  std::size_t frames = 0, particles = 0, boundary_points = 0;
  const float* position = nullptr;              // [T, N, dim]
  const float* ground_truth = nullptr;          // [T, N, dim], or null when there is none
  const std::int64_t* particle_type = nullptr;  // [N]
  const std::uint8_t* fluid = nullptr;          // [N]
  const float* boundary = nullptr;              // [Nb, dim]
};

// Writes the file (output::write_file: complete or not at all). Throws std::runtime_error naming the file.
void write_rollout_file(const std::string& path, const std::vector<RolloutRecord>& rollouts, double dt, int dim,
                        const std::string& model);

}  // namespace dmcf::data
