// dmcf::set_matmul_precision and dmcf::matmul_precision: the process-wide precision of the CPU engine's
// dense forward products (tiled_gemm.h, bf16_products). No tensor arguments, so no backend to dispatch on:
// registered for every key.
#include <torch/library.h>

#include <string>

#include "cpu/tiled_gemm.h"

namespace dmcf::cpu {
namespace {

void set_matmul_precision(c10::string_view precision) {
  const std::string p(precision);
  TORCH_CHECK(p == "float32" || p == "bfloat16", "dmcf::set_matmul_precision: precision: expected \"float32\" or ",
              "\"bfloat16\", got \"", p, "\"");
  TORCH_CHECK(p == "float32" || bf16_gemm_available(),
              "dmcf::set_matmul_precision: \"bfloat16\" needs a build for a CPU with AVX512-BF16 (vdpbf16ps; "
              "-DDMCF_NATIVE=ON on such a machine); this build has float32 only");
  bf16_products().store(p == "bfloat16");
}

std::string matmul_precision() { return bf16_products().load() ? "bfloat16" : "float32"; }

}  // namespace
}  // namespace dmcf::cpu

TORCH_LIBRARY_IMPL(dmcf, CompositeImplicitAutograd, m) {
  m.impl("set_matmul_precision", dmcf::cpu::set_matmul_precision);
  m.impl("matmul_precision", dmcf::cpu::matmul_precision);
}
