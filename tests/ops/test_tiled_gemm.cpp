// The engine's dense products (kernels/cpu/tiled_gemm.h) against a naive triple loop: every tile height
// remainder (m up to 2 full tiles and the rest, then several strips of rows), widths that take one- and
// two-register panels or fall back to Eigen, a read transposed, and c = a * b against c += a * b.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <random>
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
