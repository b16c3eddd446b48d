// Scratch memory of the CPU conv engine, kept per thread between operator calls (ReusedArray, the im2col
// Block), and the amounts of work below which the engine stays on the calling thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <new>
#include <utility>
#include <vector>

#include "cpu/tiled_gemm.h"

namespace dmcf::cpu {

// An array whose memory goes back to a per-thread free list instead of the allocator: repeated operator
// calls then reuse pages that are already mapped (a fresh page costs a fault on first touch, which was
// ~10% of a forward). Contents are unspecified on acquisition.
template <typename T>
class ReusedArray {
 public:
  ReusedArray() = default;
  explicit ReusedArray(size_t n) {
    auto& pool = free_list();
    if (!pool.empty()) {
      data_ = std::move(pool.back());
      pool.pop_back();
    }
    if (data_.size() < n) data_.resize(n);
  }
  ReusedArray(ReusedArray&& o) noexcept : data_(std::exchange(o.data_, {})) {}
  ReusedArray& operator=(ReusedArray&& o) noexcept {
    if (this != &o) {
      release();
      data_ = std::exchange(o.data_, {});
    }
    return *this;
  }
  ~ReusedArray() { release(); }
  T& operator[](int64_t i) { return data_[i]; }
  const T& operator[](int64_t i) const { return data_[i]; }
  T* data() { return data_.data(); }
  const T* data() const { return data_.data(); }

 private:
  void release() {
    if (data_.capacity()) free_list().push_back(std::exchange(data_, {}));
  }
  static std::vector<std::vector<T>>& free_list() {
    thread_local std::vector<std::vector<T>> pool;
    return pool;
  }
  std::vector<T> data_;
};

namespace detail {

// Below this much work a parallel region costs more than it saves (and, on a loaded machine, waits for
// descheduled threads): such calls run on the calling thread. kSerialWork is in the multiply-adds of the
// cost models (cost_model.h: im2col_cost, direct_cost), kSerialEdges in edges mapped to corners. A call of the bench
// lattice's coarsest convolutions (2,304 points; 169 -> 79, 4 -> 4, 2,000 edges) took 0.114 ms on two threads
// with runtime widths, and takes 0.025 ms on one with apply_direct's fixed widths.
constexpr int64_t kSerialRows = 4096;
constexpr double kSerialWork = 1 << 18;
constexpr int64_t kSerialEdges = 4096;

// 64-byte aligned storage: the fill's vector updates then never straddle two cache lines.
template <typename T>
struct CacheLineAllocator {
  using value_type = T;
  CacheLineAllocator() = default;
  template <typename U>
  CacheLineAllocator(const CacheLineAllocator<U>&) {}
  T* allocate(size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), std::align_val_t(64))); }
  void deallocate(T* p, size_t) { ::operator delete(p, std::align_val_t(64)); }
  friend bool operator==(const CacheLineAllocator&, const CacheLineAllocator&) { return true; }
  friend bool operator!=(const CacheLineAllocator&, const CacheLineAllocator&) { return false; }
};

// The im2col matrix of one block of rows, dense or sparse (see the comment atop conv_engine.h).
template <typename T>
struct Block {
  int64_t first = 0, count = 0;
  bool dense = true;
  // sparse form: touched (row, cell) pairs grouped by cell; slot_of[r * cells + k] is their slot
  std::vector<int32_t> slot_of, touched, cell_start, cell_fill, slot_row;
  std::vector<T, CacheLineAllocator<T>> a;  // dense [count, cells * C] or sparse [slots, C]
  std::vector<uint64_t> cells_of;  // dense with at most 64 cells: each row's touched cells (RowSupport)
  // dense for bfloat16 products (build_block's rounded): each row of a also rounded, in to_bf16_pairs form
  bool bf16 = false;
  std::vector<uint32_t> words;
  RowSupport support(int C) const { return {cells_of.empty() ? nullptr : cells_of.data(), C}; }
};

// One scratch block per thread, kept between calls so that repeated operator calls reuse its memory.
template <typename T>
Block<T>& thread_block() {
  thread_local Block<T> block;
  return block;
}

}  // namespace detail

}  // namespace dmcf::cpu
