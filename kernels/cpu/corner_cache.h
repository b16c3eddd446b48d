// The interpolation corners of recent calls, shared by every later call with the same point sets, neighbour
// list and filter geometry: in DMCF each (input scale, output scale) pair is convolved by every trunk layer
// with the same lists, and a backward pass needs the corners of its forward. The corners depend only on the
// geometry, the extents and these tensors, never on features or filters.
//
// Tensors are matched by identity and version counter, as autograd matches its saved tensors: any in-place
// change through ATen bumps the version, and an entry holds references to its tensors so that a freed
// tensor's address cannot be taken by a new one. Inference tensors have no version counter and are not
// cached; extents (usually one value, made afresh by each layer) are matched by value, empty tensors as absent.
#pragma once

#include <ATen/ATen.h>

#include <list>
#include <memory>
#include <mutex>
#include <vector>

#include "cpu/conv_engine.h"

namespace dmcf::cpu {

// What the corners of a call depend on, besides the extents' values.
struct CornerKeyTensors {
  std::vector<at::Tensor> tensors;  // positions, neighbour list, importances (undefined or empty allowed)
  at::Tensor extents;
};

namespace detail {

struct CornerEntry {
  std::vector<at::Tensor> tensors;
  std::vector<int64_t> versions;
  std::vector<double> extents;
  std::vector<double> geometry;  // FilterGeometry<T>'s fields and the normalize flag
  at::ScalarType dtype;
  std::shared_ptr<const void> corners;
  size_t bytes;
};

struct CornerCache {
  std::mutex mutex;
  std::list<CornerEntry> entries;  // most recently used first
  size_t bytes = 0;
};

// Never destroyed: entries release their corners into per-thread free lists, which are gone at exit.
inline CornerCache& corner_cache() {
  static CornerCache* cache = new CornerCache;
  return *cache;
}

// Entries beyond these limits are dropped, least recently used first.
// DMCF's largest config (4 scales) has 18 distinct corner sets per step.
constexpr size_t kCornerCacheEntries = 24;
constexpr size_t kCornerCacheBytes = size_t(256) << 20;

inline bool cacheable(const CornerKeyTensors& k) {
  if (k.extents.numel() > 3) return false;  // per-point extents: one more tensor to match, rare
  for (const auto& t : k.tensors)
    if (t.defined() && t.is_inference()) return false;
  return true;
}

inline std::vector<double> extent_values(const at::Tensor& extents) {
  const at::Tensor e = extents.to(at::kDouble).contiguous();
  return std::vector<double>(e.data_ptr<double>(), e.data_ptr<double>() + e.numel());
}

inline bool same_tensors(const CornerEntry& e, const std::vector<at::Tensor>& ts) {
  if (e.tensors.size() != ts.size()) return false;
  for (size_t i = 0; i < ts.size(); ++i) {
    const bool a = e.tensors[i].defined() && e.tensors[i].numel() > 0, b = ts[i].defined() && ts[i].numel() > 0;
    if (a != b) return false;
    if (!b) continue;  // empty stands for "not given" (made afresh by each call) and holds no values
    if (!e.tensors[i].is_same(ts[i]) || e.versions[i] != ts[i]._version()) return false;
  }
  return true;
}

template <typename T>
std::vector<double> geometry_key(const FilterGeometry<T>& g, bool normalize) {
  return {double(g.size[0]),         double(g.size[1]),     double(g.size[2]),      double(int(g.mapping)),
          double(int(g.interpolation)), double(g.align_corners), double(g.offset[0]), double(g.offset[1]),
          double(g.offset[2]),       double(normalize)};
}

}  // namespace detail

// The corners for this key: from the cache, or made by compute() and remembered.
template <typename T, typename F>
std::shared_ptr<const EdgeCorners<T>> shared_corners(const CornerKeyTensors& key, const FilterGeometry<T>& geometry,
                                                     bool normalize, F&& compute) {
  if (!detail::cacheable(key)) return std::make_shared<const EdgeCorners<T>>(compute());
  std::vector<double> geo = detail::geometry_key(geometry, normalize);
  const std::vector<double> ext = detail::extent_values(key.extents);
  const at::ScalarType dtype = c10::CppTypeToScalarType<T>::value;
  auto& cache = detail::corner_cache();
  {
    std::lock_guard<std::mutex> lock(cache.mutex);
    for (auto it = cache.entries.begin(); it != cache.entries.end(); ++it)
      if (it->dtype == dtype && it->geometry == geo && it->extents == ext && detail::same_tensors(*it, key.tensors)) {
        cache.entries.splice(cache.entries.begin(), cache.entries, it);
        return std::static_pointer_cast<const EdgeCorners<T>>(it->corners);
      }
  }
  auto corners = std::make_shared<const EdgeCorners<T>>(compute());
  detail::CornerEntry e{key.tensors, {}, ext, std::move(geo), dtype, corners,
                        size_t(corners->size) * (sizeof(int32_t) + sizeof(T))};
  for (const auto& t : key.tensors) e.versions.push_back(t.defined() ? t._version() : 0);
  std::lock_guard<std::mutex> lock(cache.mutex);
  cache.bytes += e.bytes;
  cache.entries.push_front(std::move(e));
  while (cache.entries.size() > detail::kCornerCacheEntries ||
         (cache.bytes > detail::kCornerCacheBytes && cache.entries.size() > 1)) {
    cache.bytes -= cache.entries.back().bytes;
    cache.entries.pop_back();
  }
  return corners;
}

}  // namespace dmcf::cpu
