// Trajectories of a split as the trainer reads them: an index of what each trajectory is (known before any of
// its frames is read) and clips of consecutive frames, read either from memory (the whole split loaded at the
// start) or from disk on demand through a frame cache bounded in bytes.
#pragma once

#include <cstdint>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

#include "data/dataset.h"
#include "scene/scene.h"

namespace dmcf::scene {

// Frame i of `scene` is frame offset + i of the trajectory.
struct Clip {
  std::shared_ptr<const Scene> scene;
  int64_t offset = 0;
};

// The frames read from disk, whole (every particle, as the file has them), least recently used first out once
// they hold more than `budget` bytes. Shared by the sources of one run; safe to use from several threads.
class FrameCache {
 public:
  struct Frame {
    std::vector<float> position, velocity;  // [particles, dim]; velocity empty where the data has none
    std::size_t bytes() const { return (position.size() + velocity.size()) * sizeof(float); }
  };
  struct Stats {
    uint64_t hits = 0, misses = 0, evictions = 0, bytes = 0;
  };
  explicit FrameCache(uint64_t budget) : budget_(budget) {}
  uint64_t budget() const { return budget_; }
  // Null when the frame is not held (a miss); a hit becomes the most recently used.
  std::shared_ptr<const Frame> find(uint64_t source, uint64_t trajectory, int64_t frame);
  // Holds the frame (evicting the least recently used) unless it is larger than the whole budget.
  void insert(uint64_t source, uint64_t trajectory, int64_t frame, std::shared_ptr<const Frame> f);
  Stats stats() const;
  // An id for a source's keys, distinct from every other source of this cache.
  uint64_t new_source() { return next_source_++; }

 private:
  struct Key {
    uint64_t source, trajectory;
    int64_t frame;
    bool operator==(const Key& o) const {
      return source == o.source && trajectory == o.trajectory && frame == o.frame;
    }
  };
  struct KeyHash {
    std::size_t operator()(const Key& k) const {
      return std::hash<uint64_t>()((k.source * 1000003u + k.trajectory) * 2654435761u + uint64_t(k.frame));
    }
  };
  using Entry = std::pair<Key, std::shared_ptr<const Frame>>;
  uint64_t budget_;
  uint64_t next_source_ = 0;
  mutable std::mutex mutex_;
  std::list<Entry> order_;  // most recently used first
  std::unordered_map<Key, std::list<Entry>::iterator, KeyHash> where_;
  Stats stats_;
};

class SceneSource {
 public:
  virtual ~SceneSource() = default;
  const std::vector<TrajectoryInfo>& trajectories() const { return info_; }
  // At least frames [first, end) of trajectory k (a source in memory hands out the whole trajectory). Safe to
  // call from several threads. Throws std::runtime_error naming the file and the frames that cannot be read.
  virtual Clip clip(std::size_t k, int64_t first, int64_t end) const = 0;

 protected:
  std::vector<TrajectoryInfo> info_;
};

// The first `fraction` of the split's trajectories (at least one), as load_split reads them. With `cache` null
// every trajectory is read into memory now; otherwise `ds` must be HDF5 (data::hdf5_copy) and frames are read
// on demand through `cache`. Each trajectory is checked now as a scene of its first two frames (make_scene).
std::unique_ptr<SceneSource> open_source(const data::DataSet& ds, const std::string& split,
                                         const SceneOptions& options, double fraction,
                                         std::shared_ptr<FrameCache> cache);

}  // namespace dmcf::scene
