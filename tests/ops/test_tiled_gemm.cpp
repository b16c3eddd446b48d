// The engine's dense products (kernels/cpu/tiled_gemm.h) against a naive triple loop: every tile height
// remainder (m up to 2 full tiles and the rest, then several strips of rows), widths that take one- and
// two-register panels or fall back to Eigen, a read transposed, and c = a * b against c += a * b.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <random>
#include <utility>
#include <vector>

#include "cpu/tiled_gemm.h"

namespace {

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
  for (const auto& [cells, width] : {std::pair<int, int>{8, 5}, {63, 1}, {64, 1}, {64, 3}})
    for (const int64_t n : {8, 16, 32, 48})
      for (const int64_t m : {1, 5, 7, 12, 13, 47, 49, 101})
        for (const int density : {0, 1, 2}) {
          const int64_t k = int64_t(cells) * width;
          const uint64_t all = cells == 64 ? ~uint64_t(0) : (uint64_t(1) << cells) - 1;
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
          for (int64_t i = 0; i < m; ++i)
            for (int64_t p = 0; p < k; ++p) {
              const int cell = int(p / width);
              a[i * k + p] = mask[i] >> cell & 1 ? u(rng) : banned >> cell & 1 ? outside : 0.f;
            }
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
          INFO("cells " << cells << " width " << width << " m " << m << " n " << n << " density " << density
                        << " tiled " << dmcf::cpu::tiled_gemm<float>(n));
          CHECK(worst < 1e-4);
        }
}
