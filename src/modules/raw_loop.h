// When a loop over a tensor's raw values may stand in for an ATen expression (modules and models use such
// loops where ATen's element-wise ops cost a parallel region and a fresh tensor each).
#pragma once

#include <ATen/core/Tensor.h>

namespace dmcf {

// A contiguous float or double CPU tensor.
inline bool raw_loop_fits(const at::Tensor& t) {
  return t.is_cpu() && t.is_contiguous() && (t.scalar_type() == at::kFloat || t.scalar_type() == at::kDouble);
}

}  // namespace dmcf
