// Random access to the frames of HDF5 data (what the trainer reads on demand). No torch here.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "data/dataset.h"

namespace dmcf::data {

// Random access to the trajectories of one HDF5 split file: their headers, read when it is opened, and any range
// of frames, read through hyperslabs of the chunked datasets (our writer's chunks hold whole frames). Safe to use
// from several threads (the reads of all instances are serialised: HDF5 is not thread-safe).
class Hdf5Frames {
 public:
  Hdf5Frames(const std::string& file, const Metadata& md);  // throws naming the file and the group
  ~Hdf5Frames();
  Hdf5Frames(const Hdf5Frames&) = delete;
  Hdf5Frames& operator=(const Hdf5Frames&) = delete;
  std::size_t size() const;
  // Trajectory k as hdf5_reader gives it with bulk = false (no position or velocity).
  const Trajectory& header(std::size_t k) const;
  // Frames per chunk of trajectory k's positions (1 when they are not chunked): a read decodes whole chunks.
  std::int64_t chunk_frames(std::size_t k) const;
  // Frames [first, first + count) of trajectory k into `out`: the header with those frames' positions and
  // velocities, as the whole trajectory has them (velocities computed from positions included), checked to be
  // finite. Throws std::runtime_error naming the file, the trajectory and the frames when they cannot be read or
  // when the file has changed (size or modification time) since it was opened.
  void read(std::size_t k, std::int64_t first, std::int64_t count, Trajectory& out) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dmcf::data
