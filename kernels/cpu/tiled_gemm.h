// c[m, n] (+)= a[m, k] * b[k, n] (row-major; a with leading dimension lda, b and c with n), or with a stored
// as [k, m] and read transposed, for the engine's dense im2col products: the forward (m a block of rows,
// k = cells * channels, up to thousands; n = the output channels, 16 or 32 in DMCF's widest layers) and the
// filter gradient (im2col^T times the output gradient: m = cells * channels, k a block of rows). Eigen's
// kernel (48 x 4 register blocks) packs b for every such block; with AVX-512 and n a multiple of 16, register
// tiles of 8 rows x 32 or 16 rows x 16 columns read b in place (it stays in L2 across the blocks) and a by
// broadcasts: DMCF's scale-0 layers (15k rows, k = 64 * 32, n = 32) ran 1.6-1.8x faster than with Eigen.
// With AVX2 and FMA (16 registers of 8 floats), tiles of 6 rows x 16 or 12 rows x 8 columns and n a multiple
// of 8. Other shapes and types use Eigen.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cstdint>
#include <type_traits>

#if defined(__AVX512F__) || (defined(__AVX2__) && defined(__FMA__))
#define DMCF_TILED_GEMM 1
#include <immintrin.h>
#endif

namespace dmcf::cpu {

// Where a's rows may be nonzero: bit j of mask[i] set when a(i, [j * width, (j + 1) * width)) may hold
// nonzeros (the dense im2col's touched kernel cells, at most 64). The tiles skip the ranges of k that are
// zero in all their rows; nullptr: all of k.
struct RowSupport {
  const uint64_t* mask = nullptr;
  int width = 0;
  RowSupport from(int64_t row) const { return {mask ? mask + row : nullptr, width}; }  // rows [row, ...)
};

namespace detail {

#if defined(DMCF_TILED_GEMM)
// The target's float registers: kLanes floats each, kAccumulators of them hold a tile (the rest hold b's
// vectors and a's broadcast).
#if defined(__AVX512F__)
struct Simd {
  using Reg = __m512;
  static constexpr int kLanes = 16, kAccumulators = 16;  // taller tiles ran no faster, and 28 spilled
  static Reg zero() { return _mm512_setzero_ps(); }
  static Reg load(const float* p) { return _mm512_loadu_ps(p); }
  static void store(float* p, Reg v) { _mm512_storeu_ps(p, v); }
  static Reg broadcast(float x) { return _mm512_set1_ps(x); }
  static Reg fmadd(Reg a, Reg b, Reg c) { return _mm512_fmadd_ps(a, b, c); }
  static Reg add(Reg a, Reg b) { return _mm512_add_ps(a, b); }
};
#else
struct Simd {
  using Reg = __m256;
  static constexpr int kLanes = 8, kAccumulators = 12;  // of 16 registers: 2 for b, 1 for a, one spare
  static Reg zero() { return _mm256_setzero_ps(); }
  static Reg load(const float* p) { return _mm256_loadu_ps(p); }
  static void store(float* p, Reg v) { _mm256_storeu_ps(p, v); }
  static Reg broadcast(float x) { return _mm256_set1_ps(x); }
  static Reg fmadd(Reg a, Reg b, Reg c) { return _mm256_fmadd_ps(a, b, c); }
  static Reg add(Reg a, Reg b) { return _mm256_add_ps(a, b); }
};
#endif

// One tile: MR rows of c, kLanes * NP columns starting at b and c; a(i, p) is a[i * lda + p], or
// a[p * lda + i] when kTransA; support: the tile's rows' (not with kTransA).
template <int MR, int NP, bool kTransA>
inline void gemm_tile(int64_t k, const float* a, int64_t lda, const float* b, int64_t n, float* c, bool add,
                      RowSupport support) {
  constexpr int W = Simd::kLanes;
  Simd::Reg acc[MR][NP];
  for (int i = 0; i < MR; ++i)
    for (int j = 0; j < NP; ++j) acc[i][j] = Simd::zero();
  const auto multiply = [&](int64_t p0, int64_t p1) __attribute__((always_inline)) {
    for (int64_t p = p0; p < p1; ++p) {
      Simd::Reg bv[NP];
      for (int j = 0; j < NP; ++j) bv[j] = Simd::load(b + p * n + W * j);
      for (int i = 0; i < MR; ++i) {
        const Simd::Reg av = Simd::broadcast(kTransA ? a[p * lda + i] : a[i * lda + p]);
        for (int j = 0; j < NP; ++j) acc[i][j] = Simd::fmadd(av, bv[j], acc[i][j]);
      }
    }
  };
  if (kTransA || support.mask == nullptr) {
    multiply(0, k);
  } else {
    uint64_t cells = 0;
    for (int i = 0; i < MR; ++i) cells |= support.mask[i];
    while (cells != 0) {  // runs of consecutive cells as one range of k
      const int first = __builtin_ctzll(cells);
      const uint64_t rest = ~(cells >> first);
      const int end = rest == 0 ? 64 : first + __builtin_ctzll(rest);
      multiply(int64_t(first) * support.width, std::min(k, int64_t(end) * support.width));
      cells = end == 64 ? 0 : cells & (~uint64_t(0) << end);
    }
  }
  for (int i = 0; i < MR; ++i)
    for (int j = 0; j < NP; ++j) {
      float* out = c + i * n + W * j;
      Simd::store(out, add ? Simd::add(Simd::load(out), acc[i][j]) : acc[i][j]);
    }
}

// Rows [0, m) of one panel of kLanes * NP columns: full tiles of kRows rows, then one tile for the rest.
template <int NP, bool kTransA>
void gemm_panel(int64_t m, int64_t k, const float* a, int64_t lda, const float* b, int64_t n, float* c, bool add,
                RowSupport support) {
  constexpr int kRows = Simd::kAccumulators / NP;
  const int64_t row_step = kTransA ? 1 : lda;  // from one row of c to the next, in a
  int64_t i = 0;
  for (; i + kRows <= m; i += kRows)
    gemm_tile<kRows, NP, kTransA>(k, a + i * row_step, lda, b, n, c + i * n, add, support.from(i));
  const int rest = static_cast<int>(m - i);
  a += i * row_step;
  c += i * n;
  support = support.from(i);
  switch (rest) {  // the remainder, as one tile of its own height
#define DMCF_TILE(R) \
  case R:            \
    if constexpr (R < kRows) return gemm_tile<R, NP, kTransA>(k, a, lda, b, n, c, add, support); \
    return;
    DMCF_TILE(1) DMCF_TILE(2) DMCF_TILE(3) DMCF_TILE(4) DMCF_TILE(5) DMCF_TILE(6) DMCF_TILE(7)
    DMCF_TILE(8) DMCF_TILE(9) DMCF_TILE(10) DMCF_TILE(11) DMCF_TILE(12) DMCF_TILE(13) DMCF_TILE(14) DMCF_TILE(15)
#undef DMCF_TILE
    default: return;
  }
}

// The panels of n columns: two registers wide at a time, then one. Wide products (transform-first's
// H = features * filters, n = cells * cout: 2,048 columns for DMCF's 8 x 8 kernels and 32 outputs) go in
// strips of rows: a panel down all rows stores to rows n floats apart, which share cache sets (289 -> 15k
// points, 4 -> 32 ran 1.3x slower on the AVX2 tiles than with Eigen).
template <bool kTransA>
void tiled(int64_t m, int64_t n, int64_t k, const float* a, int64_t lda, const float* b, float* c, bool add,
           RowSupport support) {
  constexpr int W = 2 * Simd::kLanes;
  constexpr int64_t kStrip = 48;  // a multiple of every panel's tile height
  const int64_t strip = n > W ? kStrip : m, row_step = kTransA ? 1 : lda;
  for (int64_t i = 0; i < m; i += strip)
    for (int64_t j = 0; j < n; j += W) {
      const int64_t rows = std::min(strip, m - i);
      const float* ai = a + i * row_step;
      float* cij = c + i * n + j;
      if (j + W <= n)
        gemm_panel<2, kTransA>(rows, k, ai, lda, b + j, n, cij, add, support.from(i));
      else
        gemm_panel<1, kTransA>(rows, k, ai, lda, b + j, n, cij, add, support.from(i));
    }
}
#endif

}  // namespace detail

// Whether gemm() runs an n-column product on the register tiles.
template <typename T>
constexpr bool tiled_gemm(int64_t n) {
#if defined(DMCF_TILED_GEMM)
  return std::is_same_v<T, float> && n % detail::Simd::kLanes == 0;
#else
  return false;
#endif
}

// A multiply-add of gemm() on n columns against one of Eigen's, for the engine's cost model (im2col_cost).
// The AVX-512 tiles ran DMCF's products 1.6-1.8x faster than Eigen; the AVX2 tiles 1.5x, but priced so they
// moved 289 -> 15k points, 4 -> 32 from transform-first to the im2col, 1.8x slower on an AVX2 machine
// (AMD EPYC Zen 3: its gathers from H are cheaper against its GEMMs), so they keep Eigen's price.
template <typename T>
constexpr double gemm_price([[maybe_unused]] int64_t n) {
#if defined(__AVX512F__)
  return tiled_gemm<T>(n) ? 0.6 : 1;
#else
  return 1;
#endif
}

// add: c += a * b; otherwise c = a * b. a_transposed: a is stored [k, m] (lda its row length) and read as
// its transpose. support: where a's rows may be nonzero (without a_transposed; Eigen multiplies all of k).
template <typename T>
void gemm(int64_t m, int64_t n, int64_t k, const T* a, int64_t lda, const T* b, T* c, bool add,
          bool a_transposed = false, RowSupport support = {}) {
#if defined(DMCF_TILED_GEMM)
  if constexpr (std::is_same_v<T, float>) {
    if (tiled_gemm<T>(n)) {
      if (a_transposed)
        detail::tiled<true>(m, n, k, a, lda, b, c, add, {});
      else
        detail::tiled<false>(m, n, k, a, lda, b, c, add, support);
      return;
    }
  }
#endif
  using Mat = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  using Stride = Eigen::OuterStride<>;
  Eigen::Map<Mat> cm(c, m, n);
  const Eigen::Map<const Mat> bm(b, k, n);
  const auto product = [&](const auto& am) {
    if (add)
      cm.noalias() += am * bm;
    else
      cm.noalias() = am * bm;
  };
  if (a_transposed)
    product(Eigen::Map<const Mat, 0, Stride>(a, k, m, Stride(lda)).transpose());
  else
    product(Eigen::Map<const Mat, 0, Stride>(a, m, k, Stride(lda)));
}

}  // namespace dmcf::cpu
