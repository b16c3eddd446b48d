// Reads one trajectory of a rollout.h5 (the layout `dmcf rollout` writes): root attributes dt, dim, model and
// groups "00000", ... with position [T, N, dim], optional ground_truth [T, N, dim], optional fluid [N] (absent:
// all particles are fluid) and optional boundary [Nb, dim]. Frames are read one at a time, so long 3D rollouts
// do not have to fit in memory.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace dmcf::render {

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

}  // namespace dmcf::render
