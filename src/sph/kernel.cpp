#include "sph/kernel.h"

#include <cmath>
#include <stdexcept>

namespace dmcf::sph {

namespace {
constexpr double kPi = 3.14159265358979323846;
}

KernelType kernel_from_name(const std::string& name) {
  if (name == "quintic") return KernelType::quintic;
  if (name == "wendland") return KernelType::wendland;
  throw std::invalid_argument("expected 'quintic' or 'wendland', found '" + name + "'");
}

const char* kernel_name(KernelType k) { return k == KernelType::quintic ? "quintic" : "wendland"; }

Kernel::Kernel(KernelType type, int dim, double h) : type_(type), dim_(dim), h_(h), inv_h_(1 / h) {
  if (dim < 1 || dim > 3) throw std::invalid_argument("kernel dimension must be 1, 2 or 3");
  const double hd = std::pow(h, dim);
  if (type == KernelType::quintic) {
    support_ = 3 * h;
    // 3D: 1/(120 pi) integrates to one; the 3/(359 pi) quoted in sph.md (and some codes) is 0.3% off.
    const double s[3] = {1.0 / 120, 7.0 / (478 * kPi), 1.0 / (120 * kPi)};
    sigma_ = s[dim - 1] / hd;
  } else {
    support_ = 2 * h;
    // 1D uses the one-dimensional Wendland C2 function (1 - q/2)^3 (1.5 q + 1).
    const double s[3] = {5.0 / 8, 7.0 / (4 * kPi), 21.0 / (16 * kPi)};
    sigma_ = s[dim - 1] / hd;
  }
}

}  // namespace dmcf::sph
