#include "scene/source.h"

#include <algorithm>
#include <stdexcept>

#include "data/hdf5_frames.h"

namespace dmcf::scene {

std::shared_ptr<const FrameCache::Frame> FrameCache::find(uint64_t source, uint64_t trajectory, int64_t frame) {
  const std::lock_guard<std::mutex> lock(mutex_);
  const auto it = where_.find({source, trajectory, frame});
  if (it == where_.end()) {
    ++stats_.misses;
    return nullptr;
  }
  ++stats_.hits;
  order_.splice(order_.begin(), order_, it->second);
  return it->second->second;
}

void FrameCache::insert(uint64_t source, uint64_t trajectory, int64_t frame, std::shared_ptr<const Frame> f) {
  const std::lock_guard<std::mutex> lock(mutex_);
  const Key key{source, trajectory, frame};
  if (f->bytes() > budget_ || where_.count(key)) return;
  while (stats_.bytes + f->bytes() > budget_) {
    stats_.bytes -= order_.back().second->bytes();
    where_.erase(order_.back().first);
    order_.pop_back();
    ++stats_.evictions;
  }
  stats_.bytes += f->bytes();
  order_.emplace_front(key, std::move(f));
  where_[key] = order_.begin();
}

FrameCache::Stats FrameCache::stats() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

namespace {

class MemorySource final : public SceneSource {
 public:
  MemorySource(const data::DataSet& ds, const std::string& split, const SceneOptions& options, double fraction) {
    for (Scene& s : load_split(ds, split, options, fraction)) {
      info_.push_back(info_of(s));
      scenes_.push_back(std::make_shared<const Scene>(std::move(s)));
    }
  }
  Clip clip(std::size_t k, int64_t, int64_t) const override { return {scenes_.at(k), 0}; }

 private:
  std::vector<std::shared_ptr<const Scene>> scenes_;
};

// Frames read from one HDF5 file on demand. A clip is built as make_scene builds a whole trajectory, from the
// clip's frames, so that it equals the same frames of the scene in memory.
class DiskSource final : public SceneSource {
 public:
  DiskSource(const data::DataSet& ds, const std::string& split, const SceneOptions& options, double fraction,
             std::shared_ptr<FrameCache> cache)
      : md_(ds.metadata), options_(options), frames_(ds.split(split).files.at(0), ds.metadata),
        cache_(std::move(cache)), id_(cache_->new_source()) {
    if (frames_.size() == 0) throw std::runtime_error(ds.path + ": split '" + split + "' has no trajectories");
    for (std::size_t k = 0; k < kept_trajectories(frames_.size(), fraction); ++k) {
      const std::string name = trajectory_name(split, k);
      const data::Trajectory& h = frames_.header(k);
      if (h.frames < 2) throw std::runtime_error(name + ": expected at least 2 frames, found " + std::to_string(h.frames));
      info_.push_back({name, 0, 0, h.frames, 0, 0});
      TrajectoryInfo i = info_of(*read(k, 0, 2));
      i.frames = h.frames;
      info_.back() = i;
    }
  }

  Clip clip(std::size_t k, int64_t first, int64_t end) const override {
    // A backward-difference velocity at `first` needs the frame before it.
    const int64_t from = info_.at(k).first_frame == 1 && first > 0 ? first - 1 : first;
    return {read(k, from, end), from};
  }

 private:
  std::shared_ptr<const Scene> read(std::size_t k, int64_t first, int64_t end) const {
    std::vector<std::shared_ptr<const FrameCache::Frame>> held(std::size_t(end - first));
    int64_t lo = end, hi = first;  // the range of frames not in the cache
    for (int64_t f = first; f < end; ++f)
      if (!(held[std::size_t(f - first)] = cache_->find(id_, k, f))) lo = std::min(lo, f), hi = std::max(hi, f + 1);
    if (lo < hi) {
      // A read decodes whole chunks: all their frames go into the cache, unless a chunk is a large part of it.
      const int64_t chunk = frames_.chunk_frames(k);
      const data::Trajectory& h = frames_.header(k);
      const uint64_t frame_bytes = uint64_t(h.particles * h.dim) * sizeof(float) * (info_[k].first_frame ? 1 : 2);
      if (chunk > 1 && uint64_t(chunk) * frame_bytes <= cache_->budget() / 8) {
        lo -= lo % chunk;
        hi = std::min(h.frames, (hi + chunk - 1) / chunk * chunk);
      }
      data::Trajectory part;
      frames_.read(k, lo, hi - lo, part);
      const std::size_t row = std::size_t(part.particles) * std::size_t(part.dim);
      for (int64_t f = lo; f < hi; ++f) {
        auto frame = std::make_shared<FrameCache::Frame>();
        const auto slice = [&](const std::vector<float>& v, std::vector<float>& out) {
          if (!v.empty()) out.assign(v.begin() + std::ptrdiff_t(std::size_t(f - lo) * row),
                                     v.begin() + std::ptrdiff_t(std::size_t(f - lo + 1) * row));
        };
        slice(part.position, frame->position);
        slice(part.velocity, frame->velocity);
        if (f < first || f >= end) cache_->insert(id_, k, f, frame);
        else if (!held[std::size_t(f - first)]) cache_->insert(id_, k, f, frame), held[std::size_t(f - first)] = frame;
      }
    }
    data::Trajectory t = frames_.header(k);
    t.frames = end - first;
    const bool velocity = !held.front()->velocity.empty();
    for (const auto& f : held) {
      t.position.insert(t.position.end(), f->position.begin(), f->position.end());
      if (velocity) t.velocity.insert(t.velocity.end(), f->velocity.begin(), f->velocity.end());
    }
    const std::string& name = info_[k].name;
    auto s = std::make_shared<Scene>(make_scene(t, md_, name + " from frame " + std::to_string(first), options_));
    s->name = name;
    return s;
  }

  data::Metadata md_;
  SceneOptions options_;
  data::Hdf5Frames frames_;
  std::shared_ptr<FrameCache> cache_;
  uint64_t id_;
};

}  // namespace

std::unique_ptr<SceneSource> open_source(const data::DataSet& ds, const std::string& split,
                                         const SceneOptions& options, double fraction,
                                         std::shared_ptr<FrameCache> cache) {
  if (!cache) return std::make_unique<MemorySource>(ds, split, options, fraction);
  if (ds.format != data::Format::hdf5)
    throw std::logic_error("open_source: frames on demand need HDF5 data (data::hdf5_copy)");
  return std::make_unique<DiskSource>(ds, split, options, fraction, std::move(cache));
}

}  // namespace dmcf::scene
