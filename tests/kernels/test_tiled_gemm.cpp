// The engine's dense products (kernels/cpu/tiled_gemm.h) against a naive triple loop: every tile height
// remainder (m up to 2 full tiles and the rest, then several strips of rows), widths that take one- and
// two-register panels or fall back to Eigen, a read transposed, c = a * b against c += a * b, and rows with
// their own touched cells; the bfloat16 products (where the build has them) against the float64 product of
// the rounded inputs.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <utility>
#include <vector>

#include "cpu/tiled_gemm.h"

namespace {

// The mask bits of a kernel's cells.
uint64_t all_cells(int cells) { return cells == 64 ? ~uint64_t(0) : (uint64_t(1) << cells) - 1; }

std::vector<float> random_values(int64_t n, std::mt19937& rng) {
  std::uniform_real_distribution<float> u(-1, 1);
  std::vector<float> v(n);
  for (float& x : v) x = u(rng);
  return v;
}

}  // namespace

TEST_CASE("gemm tiles equal the naive product", "[ops]") {
  std::mt19937 rng(7);
  const int64_t k = 37;
  std::vector<int64_t> heights;
  for (int64_t m = 1; m <= 40; ++m) heights.push_back(m);
  for (const int64_t m : {48, 49, 101}) heights.push_back(m);
  for (const int64_t n : {4, 8, 16, 24, 32, 40, 48, 64})
    for (const int64_t m : heights)
      for (const bool trans : {false, true})
        for (const bool add : {false, true}) {
          const int64_t lda = trans ? m + 3 : k + 5;  // padded rows: the leading dimension is honoured
          const std::vector<float> a = random_values((trans ? k : m) * lda, rng), b = random_values(k * n, rng);
          const std::vector<float> c0 = random_values(m * n, rng);
          std::vector<float> c = c0;
          dmcf::cpu::gemm<float>(m, n, k, a.data(), lda, b.data(), c.data(), add, trans);
          double worst = 0;
          for (int64_t i = 0; i < m; ++i)
            for (int64_t j = 0; j < n; ++j) {
              double want = add ? c0[i * n + j] : 0.0;
              for (int64_t p = 0; p < k; ++p) want += double(trans ? a[p * lda + i] : a[i * lda + p]) * b[p * n + j];
              worst = std::max(worst, std::abs(want - c[i * n + j]));
            }
          INFO("m " << m << " n " << n << " transposed " << trans << " add " << add
                    << " tiled " << dmcf::cpu::tiled_gemm<float>(n));
          CHECK(worst < 1e-4);
        }
}

TEST_CASE("gemm tiles skip the cells outside the rows' support", "[ops]") {
  // Masks of varying density (every 9th row with bit 63, one row all ones); a's values outside a row's mask
  // are zero, except in cells that no row's mask names: NaN there, which only skipping them keeps out.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<float> u(-1, 1);
  // Widths of 16 and 32 take the AVX-512 tiles' skips per row and cell (tiled_gemm.h, cells_skip_per_row);
  // m = 24 leaves an 8-row tile of a 16-row panel.
  for (const auto& [cells, width] : {std::pair<int, int>{8, 5}, {63, 1}, {64, 1}, {64, 3}, {64, 16}, {64, 32}})
    for (const int64_t n : {8, 16, 32, 48})
      for (const int64_t m : {1, 5, 7, 12, 13, 24, 47, 49, 101})
        for (const int density : {0, 1, 2}) {
          const bool add = density == 1;
          const int64_t k = int64_t(cells) * width;
          const uint64_t all = all_cells(cells);
          const uint64_t banned = rng() & rng() & all & ~(uint64_t(1) << 63);
          std::vector<uint64_t> mask(m);
          for (int64_t i = 0; i < m; ++i) {
            uint64_t r = rng();
            if (density == 0) r &= rng() & rng();
            if (density == 2) r |= rng();
            if (i % 9 == 4) r |= uint64_t(1) << 63;
            mask[i] = (i == m / 2 && density == 1 ? all : r & all) & ~banned;
          }
          const float outside = dmcf::cpu::tiled_gemm<float>(n) ? NAN : 0.f;  // Eigen multiplies all of k
          std::vector<float> a(m * k), b(k * n), c(m * n);
          for (float& x : b) x = u(rng);
          for (float& x : c) x = u(rng);
          const std::vector<float> c0 = c;
          for (int64_t i = 0; i < m; ++i)
            for (int64_t p = 0; p < k; ++p) {
              const int cell = int(p / width);
              a[i * k + p] = mask[i] >> cell & 1 ? u(rng) : banned >> cell & 1 ? outside : 0.f;
            }
          dmcf::cpu::gemm<float>(m, n, k, a.data(), k, b.data(), c.data(), add, false, {mask.data(), width});
          double worst = 0;
          for (int64_t i = 0; i < m; ++i)
            for (int64_t j = 0; j < n; ++j) {
              double want = add ? c0[i * n + j] : 0.0;
              for (int64_t p = 0; p < k; ++p)
                if (mask[i] >> (p / width) & 1) want += double(a[i * k + p]) * b[p * n + j];
              const double err = std::abs(want - c[i * n + j]);
              worst = std::isfinite(err) ? std::max(worst, err) : INFINITY;
            }
          INFO("cells " << cells << " width " << width << " m " << m << " n " << n << " density " << density
                        << " add " << add << " tiled " << dmcf::cpu::tiled_gemm<float>(n));
          CHECK(worst < 1e-4);
        }
}

#if defined(__AVX512F__)
TEST_CASE("AVX-512 tiles skip each row's untouched cells where the cells are wide", "[ops]") {
  // Full tiles only (m a multiple of the 48-row strips of every panel) and widths the per-row skips take: a
  // row's values outside its own mask are NaN, which only skipping them per row keeps out of the products.
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<float> u(-1, 1);
  for (const int width : {16, 32})
    for (const int64_t n : {16, 32, 48})
      for (const int64_t m : {48, 96}) {
        const int64_t k = 64 * int64_t(width);
        std::vector<uint64_t> mask(m);
        for (uint64_t& r : mask) r = rng() | rng();  // ~75% of the cells, as DMCF's rows touch 62%
        std::vector<float> a(m * k), b(k * n), c(m * n);
        for (float& x : b) x = u(rng);
        for (int64_t i = 0; i < m; ++i)
          for (int64_t p = 0; p < k; ++p) a[i * k + p] = mask[i] >> (p / width) & 1 ? u(rng) : NAN;
        dmcf::cpu::gemm<float>(m, n, k, a.data(), k, b.data(), c.data(), false, false, {mask.data(), width});
        double worst = 0;
        for (int64_t i = 0; i < m; ++i)
          for (int64_t j = 0; j < n; ++j) {
            double want = 0;
            for (int64_t p = 0; p < k; ++p)
              if (mask[i] >> (p / width) & 1) want += double(a[i * k + p]) * b[p * n + j];
            const double err = std::abs(want - c[i * n + j]);
            worst = std::isfinite(err) ? std::max(worst, err) : INFINITY;
          }
        INFO("width " << width << " m " << m << " n " << n);
        CHECK(worst < 1e-3);
      }
}
#endif

#if defined(DMCF_BF16_GEMM)
namespace {

// bfloat16 by round to nearest even, written from the format (the upper 16 bits of a float), as a float.
float bf16_round(float x) {
  uint32_t u;
  std::memcpy(&u, &x, sizeof u);
  u = (u + 0x7FFFu + (u >> 16 & 1u)) & 0xFFFF0000u;
  std::memcpy(&x, &u, sizeof x);
  return x;
}

float bf16_half(uint32_t word, int half) {
  const uint32_t u = half ? word & 0xFFFF0000u : word << 16;
  float x;
  std::memcpy(&x, &u, sizeof x);
  return x;
}

}  // namespace

TEST_CASE("to_bf16_pairs rounds to nearest even and pads odd lengths", "[ops]") {
  std::mt19937 rng(3);
  for (int64_t n = 1; n <= 70; ++n) {
    std::vector<float> x = random_values(n, rng);
    x[0] = 1.f + 1.f / 256;  // exactly between two bfloat16 values: to the even one, 1
    if (n > 1) x[1] = 1.f + 3.f / 256;  // between 1 + 2/256 and 1 + 4/256: to 1 + 4/256
    std::vector<uint32_t> words((n + 1) / 2 + 1, 0xDEADBEEFu);
    dmcf::cpu::to_bf16_pairs(x.data(), n, words.data());
    int wrong = 0;
    for (int64_t j = 0; j < n; ++j) wrong += bf16_half(words[j / 2], j % 2) != bf16_round(x[j]);
    INFO("n " << n);
    CHECK(wrong == 0);
    CHECK(bf16_half(words[0], 0) == 1.f);
    if (n > 1) CHECK(bf16_half(words[0], 1) == 1.f + 4.f / 256);
    if (n % 2) CHECK(words[n / 2] >> 16 == 0);          // the pad
    CHECK(words[(n + 1) / 2] == 0xDEADBEEFu);           // nothing past the pairs
  }
}

TEST_CASE("gemm_bf16 equals the naive product of the rounded inputs", "[ops]") {
  // Products of bfloat16 values are exact in float, so against float64 sums of the rounded inputs only the
  // float accumulation differs; against the unrounded inputs the rounding shows (~2e-3 relative).
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<float> u(-1, 1);
  for (const auto& [cells, width] : {std::pair<int, int>{64, 3}, {64, 32}, {9, 7}, {1, 37}})
    for (const int64_t n : {16, 32, 48, 64})
      for (const int64_t m : {1, 7, 8, 9, 16, 23, 49, 101})
        for (const bool masked : {false, true})
          for (const bool add : {false, true}) {
            const int64_t k = int64_t(cells) * width, lda = dmcf::cpu::bf16_words(k) + 3;  // padded rows of words
            std::vector<uint64_t> mask(m, ~uint64_t(0));
            uint64_t banned = 0;
            if (masked) {
              banned = rng() & rng() & ~(uint64_t(1) << 63) & all_cells(cells);
              for (uint64_t& r : mask) r = rng() & ~banned;
            }
            std::vector<float> a(m * k), b(k * n), c0(m * n);
            for (float& x : b) x = u(rng);
            for (float& x : c0) x = u(rng);
            for (int64_t i = 0; i < m; ++i)
              for (int64_t p = 0; p < k; ++p) {
                const int cell = int(p / width);
                // NaN inside cells no row names: a run's ends widen to whole pairs of k, reading one value of
                // each neighbouring cell (which the engine's rows hold as values or zeros)
                const bool inside = p % width != 0 && p % width != width - 1;
                a[i * k + p] = mask[i] >> cell & 1 ? u(rng) : banned >> cell & 1 && inside ? NAN : 0.f;
              }
            std::vector<uint32_t> aw(m * lda), bw((k + 1) / 2 * n);
            for (int64_t i = 0; i < m; ++i) dmcf::cpu::to_bf16_pairs(a.data() + i * k, k, aw.data() + i * lda);
            dmcf::cpu::pack_bf16_columns(k, n, b.data(), bw.data());
            int pad = 0;  // odd k: the last words' upper halves (row k) are zero
            for (int64_t j = 0; j < n && k % 2; ++j) pad += bw[(k / 2) * n + j] >> 16 != 0;
            CHECK(pad == 0);
            std::vector<float> c = c0;
            const dmcf::cpu::RowSupport support = masked ? dmcf::cpu::RowSupport{mask.data(), width}
                                                         : dmcf::cpu::RowSupport{};
            dmcf::cpu::gemm_bf16(m, n, k, aw.data(), lda, bw.data(), c.data(), add, support);
            double worst = 0, worst_unrounded = 0, scale = 0;
            for (int64_t i = 0; i < m; ++i)
              for (int64_t j = 0; j < n; ++j) {
                double want = add ? c0[i * n + j] : 0.0, exact = want, size = 0;
                for (int64_t p = 0; p < k; ++p) {
                  if (!(mask[i] >> (p / width) & 1)) continue;
                  want += double(bf16_round(a[i * k + p])) * bf16_round(b[p * n + j]);
                  exact += double(a[i * k + p]) * b[p * n + j];
                  size += std::abs(double(a[i * k + p]) * b[p * n + j]);
                }
                const double err = std::abs(want - c[i * n + j]);
                worst = std::isfinite(err) ? std::max(worst, err) : INFINITY;
                worst_unrounded = std::max(worst_unrounded, std::abs(exact - c[i * n + j]));
                scale = std::max(scale, size);
              }
            INFO("cells " << cells << " width " << width << " m " << m << " n " << n << " masked " << masked
                          << " add " << add);
            CHECK(worst < 1e-6 * (scale + 1));
            CHECK(worst_unrounded < 8e-3 * (scale + 1));
          }
}
#endif
