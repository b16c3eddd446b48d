// Fixed-radius neighbour search on the CPU, free of torch types (cconv.md 3): inclusive L2 radius, squared
// distances, rows sorted by point index so that results and the float sums built on them are deterministic.
// Two methods: a uniform grid of cell = radius built by counting sort (bounded, dense point sets: the usual
// case), and a nanoflann KD-tree for sets whose bounding box would need too many cells.
#pragma once

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <nanoflann.hpp>
#include <utility>
#include <vector>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

namespace dmcf::cpu {

enum class SearchMethod { Auto, Grid, KDTree };

template <typename T>
class UniformGrid {
 public:
  // False when the points' bounding box needs more than max_cells cells (then use the KD-tree).
  bool build(const T* points, int64_t n, T cell, int64_t max_cells) {
    inv_cell_ = T(1) / cell;
    for (int a = 0; a < 3; ++a) {
      T lo = n ? points[a] : T(0), hi = lo;
      for (int64_t i = 1; i < n; ++i) {
        lo = std::min(lo, points[3 * i + a]);
        hi = std::max(hi, points[3 * i + a]);
      }
      lo_[a] = lo;
      const double cells = std::floor(double(hi - lo) * inv_cell_) + 1;
      if (!(cells <= double(max_cells))) return false;
      dims_[a] = static_cast<int64_t>(cells);
    }
    if (double(dims_[0]) * double(dims_[1]) * double(dims_[2]) > double(max_cells)) return false;
    // Counting sort by cell, stable: ids within a cell ascend.
    const int64_t num_cells = dims_[0] * dims_[1] * dims_[2];
    std::vector<int64_t> cell_of(n);
    start_.assign(num_cells + 1, 0);
    for (int64_t i = 0; i < n; ++i) {
      cell_of[i] = cell_index(points + 3 * i);
      ++start_[cell_of[i] + 1];
    }
    occupied_ = 0;
    for (int64_t c = 0; c < num_cells; ++c) {
      occupied_ += start_[c + 1] > 0;
      start_[c + 1] += start_[c];
    }
    std::vector<int64_t> fill(start_.begin(), start_.end() - 1);
    ids_.resize(n);
    for (auto& axis : sorted_) axis.resize(n);
    for (int64_t i = 0; i < n; ++i) {
      const int64_t s = fill[cell_of[i]]++;
      ids_[s] = i;
      for (int a = 0; a < 3; ++a) sorted_[a][s] = points[3 * i + a];
    }
    return true;
  }

  // Calls f(first, count) for every row of cells (along x) overlapping the box q +- r: its cells are
  // [first, first + count), their points [cell_start(first), cell_start(first + count)) in the grid's order
  // (ids(), coordinates(axis)), ids ascending within each cell.
  template <typename F>
  void for_each_candidate_row(const T q[3], T r, F&& f) const {
    int64_t lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::max<int64_t>(0, static_cast<int64_t>(std::floor((q[a] - r - lo_[a]) * inv_cell_)));
      hi[a] = std::min<int64_t>(dims_[a] - 1, static_cast<int64_t>(std::floor((q[a] + r - lo_[a]) * inv_cell_)));
      if (lo[a] > hi[a]) return;
    }
    for (int64_t z = lo[2]; z <= hi[2]; ++z)
      for (int64_t y = lo[1]; y <= hi[1]; ++y) f((z * dims_[1] + y) * dims_[0] + lo[0], hi[0] - lo[0] + 1);
  }
  // About how many candidates a query inside the point set visits: the points of an occupied cell times the
  // cells of a box (3 along each axis the grid spans).
  double candidates_per_query() const {
    double cells = 1;
    for (int a = 0; a < 3; ++a) cells *= double(std::min<int64_t>(dims_[a], 3));
    return cells * double(ids_.size()) / double(std::max<int64_t>(occupied_, 1));
  }
  // About how many of them are hits: the ball of the radius over the box of 3 cells a side, in the grid's
  // dimensions (the axes it spans with more than one cell; 2D data: a disk in 3 x 3 cells, 0.35).
  double hits_per_query() const {
    int spanned = 0;
    for (int a = 0; a < 3; ++a) spanned += dims_[a] > 1;
    constexpr double kBallOverBox[4] = {1.0, 2.0 / 3.0, 3.14159265358979 / 9.0, 4.0 * 3.14159265358979 / 81.0};
    return candidates_per_query() * kBallOverBox[spanned];
  }
  int64_t cell_start(int64_t cell) const { return start_[cell]; }
  const int64_t* ids() const { return ids_.data(); }
  const T* coordinates(int axis) const { return sorted_[axis].data(); }  // one array per axis, in the grid's order

 private:
  int64_t cell_index(const T* p) const {
    int64_t c[3];
    for (int a = 0; a < 3; ++a)
      c[a] = std::clamp<int64_t>(static_cast<int64_t>(std::floor((p[a] - lo_[a]) * inv_cell_)), 0, dims_[a] - 1);
    return (c[2] * dims_[1] + c[1]) * dims_[0] + c[0];
  }

  T lo_[3] = {0, 0, 0};
  T inv_cell_ = 1;
  int64_t dims_[3] = {1, 1, 1};
  int64_t occupied_ = 0;  // cells holding points
  std::vector<int64_t> start_, ids_;
  std::vector<T> sorted_[3];
};

namespace detail {

template <typename T>
struct PointCloud {
  const T* p;
  size_t n;
  size_t kdtree_get_point_count() const { return n; }
  T kdtree_get_pt(size_t i, size_t d) const { return p[3 * i + d]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

// |d|^2 in one order of operations for every path (the grid's vectors, the KD-tree's candidates): with FMA
// the compiler would otherwise contract the scalar sum in an order of its choosing.
template <typename T>
inline T squared_norm(T dx, T dy, T dz) {
#if defined(__FMA__) || defined(__AVX512F__)
  return std::fma(dz, dz, std::fma(dy, dy, dx * dx));
#else
  return dx * dx + dy * dy + dz * dz;
#endif
}

template <typename T>
inline T squared_distance(const T* a, const T* b) {
  return squared_norm(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
}

#if defined(__AVX512F__)
// One register of float or double lanes and the operations the candidate test needs.
template <typename T>
struct Lanes;
template <>
struct Lanes<float> {
  using Reg = __m512;
  using Mask = __mmask16;
  static constexpr int kCount = 16;
  static Reg set1(float x) { return _mm512_set1_ps(x); }
  static Reg load(Mask m, const float* p) { return _mm512_maskz_loadu_ps(m, p); }
  static Reg sub(Reg a, Reg b) { return _mm512_sub_ps(a, b); }
  static Reg mul(Reg a, Reg b) { return _mm512_mul_ps(a, b); }
  static Reg fmadd(Reg a, Reg b, Reg c) { return _mm512_fmadd_ps(a, b, c); }
  static Mask not_above(Mask m, Reg a, Reg b) { return _mm512_mask_cmp_ps_mask(m, a, b, _CMP_NGT_UQ); }
  static Mask eq(Mask m, Reg a, Reg b) { return _mm512_mask_cmp_ps_mask(m, a, b, _CMP_EQ_OQ); }
  static void store(float* p, Reg v) { _mm512_storeu_ps(p, v); }
};
template <>
struct Lanes<double> {
  using Reg = __m512d;
  using Mask = __mmask8;
  static constexpr int kCount = 8;
  static Reg set1(double x) { return _mm512_set1_pd(x); }
  static Reg load(Mask m, const double* p) { return _mm512_maskz_loadu_pd(m, p); }
  static Reg sub(Reg a, Reg b) { return _mm512_sub_pd(a, b); }
  static Reg mul(Reg a, Reg b) { return _mm512_mul_pd(a, b); }
  static Reg fmadd(Reg a, Reg b, Reg c) { return _mm512_fmadd_pd(a, b, c); }
  static Mask not_above(Mask m, Reg a, Reg b) { return _mm512_mask_cmp_pd_mask(m, a, b, _CMP_NGT_UQ); }
  static Mask eq(Mask m, Reg a, Reg b) { return _mm512_mask_cmp_pd_mask(m, a, b, _CMP_EQ_OQ); }
  static void store(double* p, Reg v) { _mm512_storeu_pd(p, v); }
};
#endif

// Calls hit(i, d2) in ascending i for the candidates i in [s, e) (coordinates xyz[axis][i]) within r2 of q;
// skip_equal: not for those at q's exact coordinates. With AVX-512 a register of candidates at a time,
// then a loop over the hits' bits: the branch per candidate, taken for about a third of them (a disk in
// 3 x 3 cells), had missed often enough to bound the search.
template <typename T, typename Hit>
void for_each_within(const T* const xyz[3], int64_t s, int64_t e, const T q[3], T r2, bool skip_equal, Hit&& hit) {
#if defined(__AVX512F__)
  using L = Lanes<T>;
  const typename L::Reg qx = L::set1(q[0]), qy = L::set1(q[1]), qz = L::set1(q[2]), r = L::set1(r2);
  for (; s < e; s += L::kCount) {
    const typename L::Mask live =
        e - s >= L::kCount ? typename L::Mask(~0u) : typename L::Mask((1u << (e - s)) - 1);
    const typename L::Reg x = L::load(live, xyz[0] + s), y = L::load(live, xyz[1] + s), z = L::load(live, xyz[2] + s);
    const typename L::Reg dx = L::sub(x, qx), dy = L::sub(y, qy), dz = L::sub(z, qz);
    const typename L::Reg d2 = L::fmadd(dz, dz, L::fmadd(dy, dy, L::mul(dx, dx)));  // squared_norm's order
    unsigned within = L::not_above(live, d2, r);  // !(d2 > r2), as the scalar test: a NaN distance is a hit
    if (skip_equal) within &= ~unsigned(L::eq(L::eq(L::eq(within, x, qx), y, qy), z, qz));
    if (within == 0) continue;
    alignas(64) T d[L::kCount];
    L::store(d, d2);
    for (; within != 0; within &= within - 1) {
      const int i = __builtin_ctz(within);
      hit(s + i, d[i]);
    }
  }
#else
  for (; s < e; ++s) {
    const T x = xyz[0][s], y = xyz[1][s], z = xyz[2][s];
    const T d2 = squared_norm(x - q[0], y - q[1], z - q[2]);
    if (d2 > r2 || (skip_equal && x == q[0] && y == q[1] && z == q[2])) continue;
    hit(s, d2);
  }
#endif
}

// Sorts hits [0, ends.back()) that are ascending runs ending at ends[0], ends[1], ... by merging neighbouring
// runs until one is left (ends is consumed; scratch: a buffer of the same length).
template <typename Hit, typename Less>
void merge_sorted_runs(Hit* hits, std::vector<size_t>& ends, std::vector<Hit>& scratch, Less less) {
  if (ends.size() < 2) return;
  scratch.resize(ends.back());
  Hit *from = hits, *to = scratch.data();
  while (ends.size() > 1) {
    size_t kept = 0, lo = 0;
    for (size_t i = 0; i < ends.size(); i += 2) {
      const size_t mid = ends[i], hi = i + 1 < ends.size() ? ends[i + 1] : mid;
      std::merge(from + lo, from + mid, from + mid, from + hi, to + lo, less);
      ends[kept++] = hi;
      lo = hi;
    }
    ends.resize(kept);
    std::swap(from, to);
  }
  if (from != hits) std::copy(from, from + ends.back(), hits);
}

}  // namespace detail

// Neighbours of each query among points. splits: [num_queries + 1]. alloc(E) returns (int32 index [E],
// squared distances [E] or null) for the caller's output buffers.
template <typename T, typename Alloc>
void radius_search(const T* points, int64_t n, const T* queries, int64_t m, T radius, bool ignore_query_point,
                   int64_t* splits, Alloc&& alloc, SearchMethod method = SearchMethod::Auto) {
  using Hit = std::pair<int32_t, T>;
  const auto by_index = [](const Hit& a, const Hit& b) { return a.first < b.first; };
  const T r2 = radius * radius;
  UniformGrid<T> grid;
  const int64_t max_cells =
      method == SearchMethod::Grid ? std::numeric_limits<int64_t>::max() / 4 : std::max<int64_t>(8 * n, 1 << 12);
  const bool use_grid = method != SearchMethod::KDTree && grid.build(points, n, radius, max_cells);
  const bool merge = use_grid && grid.candidates_per_query() > 128;
  detail::PointCloud<T> cloud{points, size_t(n)};
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<T, detail::PointCloud<T>>,
                                                   detail::PointCloud<T>, 3, size_t>;
  std::unique_ptr<Tree> tree;
  if (!use_grid) {
    tree = std::make_unique<Tree>(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
    tree->buildIndex();
  }
  // The KD-tree's radius test is strict: search slightly wider, then apply the inclusive test ourselves.
  const T tree_r2 = std::nextafter(r2, T(INFINITY)) * T(1 + 1e-5);

  // Threads by the candidates to test (about 8k each), not by the queries: a coarse scale's 79 queries visit
  // ~800 candidates each (DMCF's 2,304 -> 79 search, r 0.08, ran on one thread: 0.22 -> 0.12 ms).
  const double per_query = use_grid ? grid.candidates_per_query() : 32.0;
  const double hits_per_query = use_grid ? grid.hits_per_query() : 16.0;  // sizes each chunk's hit buffer
  const int threads = static_cast<int>(std::clamp(double(m) * per_query / 8192, 1.0, double(omp_get_max_threads())));
  // Queries in chunks of about 16k candidates, up to 16 a thread, taken dynamically: queries differ in their
  // hits (DMCF's points are fluid, then the sparser walls; a coarse lattice has empty borders), and halves of
  // the queries left one of two threads idle for a third of the search (DMCF's 15k step: 4.5 ms of one
  // thread's time a step). Small searches keep one chunk a thread (32 of them cost a 4k-point search 15%).
  const int64_t most_chunks = std::max<int64_t>(threads, std::min<int64_t>(m, 16 * int64_t(threads)));
  const int64_t chunks = std::clamp<int64_t>(int64_t(double(m) * per_query / 16384), threads, most_chunks);
  std::vector<std::vector<Hit>> hits(chunks);
  splits[0] = 0;
#pragma omp parallel num_threads(threads)
  {
    std::vector<size_t> runs;  // ends of the sorted runs of a query's hits, from its first hit
    std::vector<Hit> merged;
    std::vector<std::pair<size_t, T>> matches;
    const T* const sorted[3] = {grid.coordinates(0), grid.coordinates(1), grid.coordinates(2)};  // empty: KD-tree
#pragma omp for schedule(dynamic, 1)
    for (int64_t chunk = 0; chunk < chunks; ++chunk) {
      const int64_t q0 = m * chunk / chunks, q1 = m * (chunk + 1) / chunks;
      // The hits are gathered in a local vector and moved to hits[chunk] at the end: growing hits[chunk] in place
      // updated vector headers that share a cache line with other threads' on every hit (DMCF's 2,304-point
      // search ran no faster on 2 threads than on 1; 0.34 -> 0.12 ms).
      std::vector<Hit> out;
      out.reserve(size_t(double(q1 - q0) * hits_per_query * 1.25));
      for (int64_t q = q0; q < q1; ++q) {
        const T* x = queries + 3 * q;
        const size_t begin = out.size();
        auto consider = [&](int64_t j, const T* p) {
          const T d2 = detail::squared_distance(p, x);
          if (d2 > r2) return;
          if (ignore_query_point && p[0] == x[0] && p[1] == x[1] && p[2] == x[2]) return;
          out.emplace_back(static_cast<int32_t>(j), d2);
        };
        // The candidates [s, e) of the grid's order.
        auto consider_range = [&](int64_t s, int64_t e) {
          detail::for_each_within(sorted, s, e, x, r2, ignore_query_point,
                                  [&](int64_t i, T d2) { out.emplace_back(static_cast<int32_t>(grid.ids()[i]), d2); });
        };
        if (use_grid) {
          // Each cell's hits ascend: with many candidates per query those runs are merged below (sorting rows
          // of hundreds of hits, as a coarse scale's queries have, cost more than the search), else sorted.
          runs.clear();
          grid.for_each_candidate_row(x, radius, [&](int64_t first, int64_t cells) {
            if (!merge) return consider_range(grid.cell_start(first), grid.cell_start(first + cells));
            for (int64_t c = first; c < first + cells; ++c) {
              consider_range(grid.cell_start(c), grid.cell_start(c + 1));
              const size_t end = out.size() - begin;
              if (end > (runs.empty() ? 0 : runs.back())) runs.push_back(end);
            }
          });
        } else {
          matches.clear();
          nanoflann::SearchParams params;
          params.sorted = false;
          tree->radiusSearch(x, tree_r2, matches, params);
          for (const auto& mt : matches) consider(static_cast<int64_t>(mt.first), points + 3 * mt.first);
        }
        if (merge)
          detail::merge_sorted_runs(out.data() + begin, runs, merged, by_index);
        else
          std::sort(out.begin() + begin, out.end(), by_index);
        splits[q + 1] = static_cast<int64_t>(out.size() - begin);
      }
      hits[chunk] = std::move(out);
    }
  }
  for (int64_t q = 0; q < m; ++q) splits[q + 1] += splits[q];
  auto [index, distances] = alloc(splits[m]);
#pragma omp parallel for schedule(static) num_threads(threads)
  for (int64_t chunk = 0; chunk < chunks; ++chunk) {
    int64_t o = splits[m * chunk / chunks];
    for (const Hit& h : hits[chunk]) {
      index[o] = h.first;
      if (distances) distances[o] = h.second;
      ++o;
    }
  }
}

}  // namespace dmcf::cpu
