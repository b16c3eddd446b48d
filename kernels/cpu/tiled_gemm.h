// c[m, n] (+)= a[m, k] * b[k, n] (row-major; a with leading dimension lda, b and c with n), or with a stored
// as [k, m] and read transposed, for the engine's dense im2col products: the forward (m a block of rows,
// k = cells * channels, up to thousands; n = the output channels, 16 or 32 in DMCF's widest layers) and the
// filter gradient (im2col^T times the output gradient: m = cells * channels, k a block of rows). Eigen's
// kernel (48 x 4 register blocks) packs b for every such block; with AVX-512 and n a multiple of 16, register
// tiles of 8 rows x 32 or 16 rows x 16 columns read b in place (it stays in L2 across the blocks) and a by
// broadcasts: DMCF's scale-0 layers (15k rows, k = 64 * 32, n = 32) ran 1.6-1.8x faster than with Eigen.
// Where the caller says which kernel cells each row touches (RowSupport), the AVX-512 tiles multiply only
// those per row (tile_per_row), the others the cells any of their rows touches. With AVX2 and FMA (16
// registers of 8 floats), tiles of 6 rows x 16 or 12 rows x 8 columns and n a multiple of 8. Other shapes and
// types use Eigen.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <atomic>
#include <cassert>
#include <cstdint>
#include <type_traits>
#include <utility>
#include <vector>

#if defined(__AVX512F__) || (defined(__AVX2__) && defined(__FMA__))
#define DMCF_TILED_GEMM 1
#include <immintrin.h>
#endif
#if defined(__AVX512F__) && defined(__AVX512BF16__)
#define DMCF_BF16_GEMM 1  // vdpbf16ps: the bfloat16 products (gemm_bf16)
#endif

namespace dmcf::cpu {

// Where a's rows may be nonzero: bit j of mask[i] set when a(i, [j * width, (j + 1) * width)) may hold
// nonzeros (the dense im2col's touched kernel cells, at most 64). The tiles skip the ranges of k that are
// zero in all their rows; nullptr: all of k. The bfloat16 products take k in pairs: a run of odd width may
// also multiply one value of a on either side (zero there, as outside the mask) by b's row, which must be
// finite.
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

// The products a tile multiplies: kPack consecutive values of k per step. A: the element type of a and b,
// each element kPack values of k (b packed [k / kPack, n] elements).
struct FloatProducts {  // float32: one value of k a step, b row-major as given
  using A = float;
  static constexpr int kPack = 1;
  using BReg = Simd::Reg;
  static BReg load_b(const float* p) { return Simd::load(p); }
  static Simd::Reg madd(Simd::Reg acc, A a, BReg b) { return Simd::fmadd(Simd::broadcast(a), b, acc); }
};

#if defined(DMCF_BF16_GEMM)
struct Bf16Products {  // bfloat16 pairs of k (one 32-bit word of a, two rows of b interleaved), summed in float
  using A = uint32_t;
  static constexpr int kPack = 2;
  using BReg = __m512bh;
  static BReg load_b(const uint32_t* p) { return (__m512bh)_mm512_loadu_si512(p); }
  static Simd::Reg madd(Simd::Reg acc, A a, BReg b) {
    return _mm512_dpbf16_ps(acc, (__m512bh)_mm512_set1_epi32(static_cast<int>(a)), b);
  }
};
#endif

// One kernel cell's steps [p0, p1) of k (p1 > p0) for the rows i < 8 of a group whose bit i is set in M,
// their accumulators acc[i][NP * kLanes] in memory between cells. One function per subset of rows, called
// through a table: a switch over the subsets inside the tile, its accumulators in registers, made GCC spill
// them or fold b's loads into every multiply-add.
template <class P, int NP, unsigned M>
void masked_steps(float* acc, const typename P::A* a, int64_t lda, const typename P::A* b, int64_t n, int64_t p0,
                  int64_t p1) {
  constexpr int W = Simd::kLanes;
  Simd::Reg r[8][NP];
  for (int i = 0; i < 8; ++i)
    for (int j = 0; j < NP; ++j) r[i][j] = M >> i & 1 ? Simd::load(acc + (i * NP + j) * W) : Simd::zero();
  int64_t p = p0;
  do {  // p1 > p0: a loop that may run no step kept the accumulators on the stack
    typename P::BReg bv[NP];
    for (int j = 0; j < NP; ++j) {
      bv[j] = P::load_b(b + p * n + W * j);
      asm("" : "+v"(bv[j]));  // loaded once: for one or two rows GCC read b in each multiply-add
    }
    for (int i = 0; i < 8; ++i)
      if (M >> i & 1)
        for (int j = 0; j < NP; ++j) r[i][j] = P::madd(r[i][j], a[i * lda + p], bv[j]);
  } while (++p < p1);
  for (int i = 0; i < 8; ++i)
    if (M >> i & 1)
      for (int j = 0; j < NP; ++j) Simd::store(acc + (i * NP + j) * W, r[i][j]);
}

template <class P, int NP>
using MaskedSteps = void (*)(float*, const typename P::A*, int64_t, const typename P::A*, int64_t, int64_t,
                             int64_t);

template <class P, int NP, size_t... M>
constexpr std::array<MaskedSteps<P, NP>, sizeof...(M)> masked_table(std::index_sequence<M...>) {
  return {&masked_steps<P, NP, unsigned(M)>...};
}

// masked_steps for every subset of 8 rows, by its mask (0 is never called): 256 instantiations per panel
// width in each translation unit that multiplies floats.
template <class P, int NP>
inline constexpr std::array<MaskedSteps<P, NP>, 256> kMaskedSteps =
    masked_table<P, NP>(std::make_index_sequence<256>{});

// Whether a tile of MR rows skips products per row and cell (tile_per_row) rather than the cells none of its
// rows touches: AVX-512 float32 tiles of 8 or 16 rows (a row of DMCF's scale-0 layers touches 39.5 of 64 cells,
// 8 rows 59.7 together) whose cells take at least 16 steps times registers of b (a call per cell and group of rows
// costs about as much as that many multiply-adds: 15k points, 4 -> 32 at 8 ran 1.08x slower, 11 -> 16 at 11
// 1.2x; 8 -> 32 at 16 0.95x, 32 -> 32 at 64 0.73x). bfloat16 products gained nothing (32 -> 32) or lost
// (3,969 -> 15k, 16 -> 32: 1.05x slower): their steps hold two values of k.
template <class P, int MR>
constexpr bool tile_skips_per_row() {
#if defined(__AVX512F__)
  return P::kPack == 1 && (MR == 8 || MR == 16);
#else
  return false;
#endif
}

template <int NP>
constexpr bool cells_skip_per_row(int width) {
  return width * NP >= 16;
}

// c (+)= the tile's product as gemm_tile's, each row multiplying only the cells its support names: per cell,
// the rows that touch it, in groups of 8 (masked_steps); the accumulators in memory between cells.
template <class P, int MR, int NP>
void tile_per_row(int64_t k, const typename P::A* a, int64_t lda, const typename P::A* b, int64_t n, float* c,
                  bool add, RowSupport support) {
  constexpr int W = Simd::kLanes;
  alignas(64) float acc[MR][NP * W] = {};
  uint64_t cells = 0;
  for (int i = 0; i < MR; ++i) cells |= support.mask[i];
  const int64_t steps = support.width / P::kPack;
  for (; cells != 0; cells &= cells - 1) {
    const int cell = __builtin_ctzll(cells);
    const int64_t p0 = cell * steps, p1 = std::min(k, p0 + steps);
    if (p0 >= p1) break;
    for (int g = 0; g < MR; g += 8) {
      unsigned rows = 0;
      for (int i = 0; i < 8; ++i) rows |= unsigned(support.mask[g + i] >> cell & 1) << i;
      if (rows) kMaskedSteps<P, NP>[rows](acc[g], a + g * lda, lda, b, n, p0, p1);
    }
  }
  for (int i = 0; i < MR; ++i)
    for (int j = 0; j < NP; ++j) {
      float* out = c + i * n + W * j;
      const Simd::Reg v = Simd::load(acc[i] + W * j);
      Simd::store(out, add ? Simd::add(Simd::load(out), v) : v);
    }
}

// One tile: MR rows of c, kLanes * NP columns starting at b and c; a(i, p) is a[i * lda + p], or
// a[p * lda + i] when kTransA (p counts steps of P::kPack values of k, as do k and lda); support: the tile's
// rows' (not with kTransA), in values of k.
template <class P, int MR, int NP, bool kTransA>
inline void gemm_tile(int64_t k, const typename P::A* a, int64_t lda, const typename P::A* b, int64_t n, float* c,
                      bool add, RowSupport support) {
  if constexpr (!kTransA && tile_skips_per_row<P, MR>())
    if (support.mask && cells_skip_per_row<NP>(support.width))
      return tile_per_row<P, MR, NP>(k, a, lda, b, n, c, add, support);
  constexpr int W = Simd::kLanes;
  Simd::Reg acc[MR][NP];
  for (int i = 0; i < MR; ++i)
    for (int j = 0; j < NP; ++j) acc[i][j] = Simd::zero();
  const auto multiply = [&](int64_t p0, int64_t p1) __attribute__((always_inline)) {
    for (int64_t p = p0; p < p1; ++p) {
      typename P::BReg bv[NP];
      for (int j = 0; j < NP; ++j) bv[j] = P::load_b(b + p * n + W * j);
      for (int i = 0; i < MR; ++i) {
        const typename P::A av = kTransA ? a[p * lda + i] : a[i * lda + p];
        for (int j = 0; j < NP; ++j) acc[i][j] = P::madd(acc[i][j], av, bv[j]);
      }
    }
  };
  if (kTransA || support.mask == nullptr) {
    multiply(0, k);
  } else {
    uint64_t cells = 0;
    for (int i = 0; i < MR; ++i) cells |= support.mask[i];
    while (cells != 0) {  // runs of consecutive cells as one range of k, widened to whole steps
      const int first = __builtin_ctzll(cells);
      const uint64_t rest = ~(cells >> first);
      const int end = rest == 0 ? 64 : first + __builtin_ctzll(rest);
      multiply(int64_t(first) * support.width / P::kPack,
               std::min(k, (int64_t(end) * support.width + P::kPack - 1) / P::kPack));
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
template <class P, int NP, bool kTransA>
void gemm_panel(int64_t m, int64_t k, const typename P::A* a, int64_t lda, const typename P::A* b, int64_t n,
                float* c, bool add, RowSupport support) {
  constexpr int kRows = Simd::kAccumulators / NP;
  const int64_t row_step = kTransA ? 1 : lda;  // from one row of c to the next, in a
  int64_t i = 0;
  for (; i + kRows <= m; i += kRows)
    gemm_tile<P, kRows, NP, kTransA>(k, a + i * row_step, lda, b, n, c + i * n, add, support.from(i));
  const int rest = static_cast<int>(m - i);
  a += i * row_step;
  c += i * n;
  support = support.from(i);
  switch (rest) {  // the remainder, as one tile of its own height
#define DMCF_TILE(R) \
  case R:            \
    if constexpr (R < kRows) return gemm_tile<P, R, NP, kTransA>(k, a, lda, b, n, c, add, support); \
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
template <class P, bool kTransA>
void tiled(int64_t m, int64_t n, int64_t k, const typename P::A* a, int64_t lda, const typename P::A* b, float* c,
           bool add, RowSupport support) {
  constexpr int W = 2 * Simd::kLanes;
  constexpr int64_t kStrip = 48;  // a multiple of every panel's tile height
  const int64_t strip = n > W ? kStrip : m, row_step = kTransA ? 1 : lda;
  for (int64_t i = 0; i < m; i += strip)
    for (int64_t j = 0; j < n; j += W) {
      const int64_t rows = std::min(strip, m - i);
      const typename P::A* ai = a + i * row_step;
      float* cij = c + i * n + j;
      if (j + W <= n)
        gemm_panel<P, 2, kTransA>(rows, k, ai, lda, b + j, n, cij, add, support.from(i));
      else
        gemm_panel<P, 1, kTransA>(rows, k, ai, lda, b + j, n, cij, add, support.from(i));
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

// The narrowest n (and the step between the n) that gemm() runs on the register tiles; 0: none.
template <typename T>
constexpr int tiled_gemm_width() {
#if defined(DMCF_TILED_GEMM)
  return std::is_same_v<T, float> ? detail::Simd::kLanes : 0;
#else
  return 0;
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
        detail::tiled<detail::FloatProducts, true>(m, n, k, a, lda, b, c, add, {});
      else
        detail::tiled<detail::FloatProducts, false>(m, n, k, a, lda, b, c, add, support);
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

// bfloat16 products: an opt-in precision of the operators' forward im2col products (set_matmul_precision),
// for inference on CPUs with AVX512-BF16 (vdpbf16ps: 32 multiply-adds of bfloat16 pairs summed in float,
// twice a float FMA's). Rounding a and b to bfloat16 (8 bits of mantissa) gives products ~2e-3 relative off.
constexpr bool bf16_gemm_available() {
#if defined(DMCF_BF16_GEMM)
  return true;
#else
  return false;
#endif
}

// The process-wide choice (false: float32), read by the operators' forward at each call.
inline std::atomic<bool>& bf16_products() {
  static std::atomic<bool> on{false};
  return on;
}

// The words of a row of k values in bfloat16 pairs.
constexpr int64_t bf16_words(int64_t k) { return (k + 1) / 2; }

#if defined(DMCF_BF16_GEMM)
// x[0, n) rounded to bfloat16 (to nearest even; subnormals flush to zero) in pairs: word i holds x[2i]
// (low half) and x[2i + 1]; bf16_words(n) words, the last padded with a zero.
inline void to_bf16_pairs(const float* x, int64_t n, uint32_t* out) {
  int64_t j = 0;
  for (; j + 32 <= n; j += 32)
    _mm512_storeu_si512(out + j / 2, (__m512i)_mm512_cvtne2ps_pbh(_mm512_loadu_ps(x + j + 16), _mm512_loadu_ps(x + j)));
  if (j == n) return;
  const int t = static_cast<int>(n - j), words = static_cast<int>(bf16_words(t));
  const __mmask16 lo = t >= 16 ? 0xFFFF : (1u << t) - 1, hi = t > 16 ? (1u << (t - 16)) - 1 : 0;
  const __m512bh v = _mm512_cvtne2ps_pbh(_mm512_maskz_loadu_ps(hi, x + j + 16), _mm512_maskz_loadu_ps(lo, x + j));
  _mm512_mask_storeu_epi32(out + j / 2, static_cast<__mmask16>((1u << words) - 1), (__m512i)v);
}

// b [k, n] (row-major) for gemm_bf16: word (q, j) holds b[2q, j] (low half) and b[2q + 1, j] (zero past k);
// bf16_words(k) * n words.
inline void pack_bf16_columns(int64_t k, int64_t n, const float* b, uint32_t* out) {
  std::vector<uint32_t> even(bf16_words(n)), odd(bf16_words(n), 0);
  const auto half = [](const std::vector<uint32_t>& row, int64_t j) {
    return j % 2 == 0 ? row[j / 2] & 0xFFFFu : row[j / 2] >> 16;
  };
  for (int64_t q = 0; 2 * q < k; ++q) {
    to_bf16_pairs(b + 2 * q * n, n, even.data());
    if (2 * q + 1 < k)
      to_bf16_pairs(b + (2 * q + 1) * n, n, odd.data());
    else
      std::fill(odd.begin(), odd.end(), 0u);
    for (int64_t j = 0; j < n; ++j) out[q * n + j] = half(even, j) | half(odd, j) << 16;
  }
}

// c[m, n] (+)= a * b in bfloat16 products summed in float: a's rows in to_bf16_pairs form, lda words apart; b
// from pack_bf16_columns; n a multiple of 16; k and support in values (not words).
inline void gemm_bf16(int64_t m, int64_t n, int64_t k, const uint32_t* a, int64_t lda, const uint32_t* b, float* c,
                      bool add, RowSupport support = {}) {
  assert(n % detail::Simd::kLanes == 0);
  detail::tiled<detail::Bf16Products, false>(m, n, bf16_words(k), a, lda, b, c, add, support);
}
#endif

}  // namespace dmcf::cpu
