// c[m, n] (+)= a[m, k] * b[k, n] (row-major; a with leading dimension lda, b and c with n), or with a stored
// as [k, m] and read transposed, for the engine's dense im2col products: the forward (m a block of rows,
// k = cells * channels, up to thousands; n = the output channels, 16 or 32 in DMCF's widest layers) and the
// filter gradient (im2col^T times the output gradient: m = cells * channels, k a block of rows). Eigen's
// kernel (48 x 4 register blocks) packs b for every such block; with AVX-512 and n a multiple of 16, register
// tiles of 8 rows x 32 or 16 rows x 16 columns read b in place (it stays in L2 across the blocks) and a by
// broadcasts: DMCF's scale-0 layers (15k rows, k = 64 * 32, n = 32) ran 1.6-1.8x faster than with Eigen.
// Other shapes and types use Eigen.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <type_traits>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

namespace dmcf::cpu {

namespace detail {

#if defined(__AVX512F__)
// One tile: MR rows of c, 16 * NP columns starting at b and c; a(i, p) is a[i * lda + p], or a[p * lda + i]
// when kTransA.
template <int MR, int NP, bool kTransA>
inline void gemm_tile(int64_t k, const float* a, int64_t lda, const float* b, int64_t n, float* c, bool add) {
  __m512 acc[MR][NP];
  for (int i = 0; i < MR; ++i)
    for (int j = 0; j < NP; ++j) acc[i][j] = _mm512_setzero_ps();
  for (int64_t p = 0; p < k; ++p) {
    __m512 bv[NP];
    for (int j = 0; j < NP; ++j) bv[j] = _mm512_loadu_ps(b + p * n + 16 * j);
    for (int i = 0; i < MR; ++i) {
      const __m512 av = _mm512_set1_ps(kTransA ? a[p * lda + i] : a[i * lda + p]);
      for (int j = 0; j < NP; ++j) acc[i][j] = _mm512_fmadd_ps(av, bv[j], acc[i][j]);
    }
  }
  for (int i = 0; i < MR; ++i)
    for (int j = 0; j < NP; ++j) {
      float* out = c + i * n + 16 * j;
      _mm512_storeu_ps(out, add ? _mm512_add_ps(_mm512_loadu_ps(out), acc[i][j]) : acc[i][j]);
    }
}

// Rows [0, m) of one panel of 16 * NP columns: full tiles of kRows rows, then one tile for the rest.
template <int NP, bool kTransA>
void gemm_panel(int64_t m, int64_t k, const float* a, int64_t lda, const float* b, int64_t n, float* c, bool add) {
  constexpr int kRows = 16 / NP;  // 16 accumulators: taller tiles ran no faster, and 28 spilled registers
  const int64_t row_step = kTransA ? 1 : lda;  // from one row of c to the next, in a
  int64_t i = 0;
  for (; i + kRows <= m; i += kRows)
    gemm_tile<kRows, NP, kTransA>(k, a + i * row_step, lda, b, n, c + i * n, add);
  const int rest = static_cast<int>(m - i);
  a += i * row_step;
  c += i * n;
  switch (rest) {  // the remainder, as one tile of its own height
#define DMCF_TILE(R) \
  case R:            \
    if constexpr (R < kRows) return gemm_tile<R, NP, kTransA>(k, a, lda, b, n, c, add); \
    return;
    DMCF_TILE(1) DMCF_TILE(2) DMCF_TILE(3) DMCF_TILE(4) DMCF_TILE(5) DMCF_TILE(6) DMCF_TILE(7)
    DMCF_TILE(8) DMCF_TILE(9) DMCF_TILE(10) DMCF_TILE(11) DMCF_TILE(12) DMCF_TILE(13) DMCF_TILE(14) DMCF_TILE(15)
#undef DMCF_TILE
    default: return;
  }
}

// The panels of n columns: 32 at a time, then 16.
template <bool kTransA>
void tiled(int64_t m, int64_t n, int64_t k, const float* a, int64_t lda, const float* b, float* c, bool add) {
  for (int64_t j = 0; j < n; j += 32)
    if (j + 32 <= n)
      gemm_panel<2, kTransA>(m, k, a, lda, b + j, n, c + j, add);
    else
      gemm_panel<1, kTransA>(m, k, a, lda, b + j, n, c + j, add);
}
#endif

}  // namespace detail

// Whether gemm() runs an n-column product on the register tiles.
template <typename T>
constexpr bool tiled_gemm(int64_t n) {
#if defined(__AVX512F__)
  return std::is_same_v<T, float> && n % 16 == 0;
#else
  return false;
#endif
}

// add: c += a * b; otherwise c = a * b. a_transposed: a is stored [k, m] (lda its row length) and read as
// its transpose.
template <typename T>
void gemm(int64_t m, int64_t n, int64_t k, const T* a, int64_t lda, const T* b, T* c, bool add,
          bool a_transposed = false) {
#if defined(__AVX512F__)
  if constexpr (std::is_same_v<T, float>) {
    if (tiled_gemm<T>(n)) {
      if (a_transposed)
        detail::tiled<true>(m, n, k, a, lda, b, c, add);
      else
        detail::tiled<false>(m, n, k, a, lda, b, c, add);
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
