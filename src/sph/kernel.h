// SPH smoothing kernels (sph.md 1): the quintic spline (support 3h) and Wendland C2 (support 2h), normalised
// in 1D, 2D and 3D.
#pragma once

#include <string>

namespace dmcf::sph {

enum class KernelType { quintic, wendland };

KernelType kernel_from_name(const std::string& name);  // throws std::invalid_argument
const char* kernel_name(KernelType k);

class Kernel {
 public:
  Kernel(KernelType type, int dim, double h);

  double support() const { return support_; }
  double h() const { return h_; }
  // W(r) and dW/dr (<= 0) for r >= 0; both are 0 at and beyond the support. Inline: they run per pair.
  double w(double r) const {
    const double q = r * inv_h_;
    if (type_ == KernelType::quintic) {
      if (q >= 3) return 0;
      const double a = 3 - q, b = 2 - q, c = 1 - q;
      double v = a * a * a * a * a;
      if (q < 2) v -= 6 * b * b * b * b * b;
      if (q < 1) v += 15 * c * c * c * c * c;
      return sigma_ * v;
    }
    if (q >= 2) return 0;
    const double t = 1 - 0.5 * q;
    if (dim_ == 1) return sigma_ * t * t * t * (1.5 * q + 1);
    return sigma_ * t * t * t * t * (2 * q + 1);
  }

  double dw(double r) const {
    const double q = r * inv_h_;
    if (type_ == KernelType::quintic) {
      if (q >= 3) return 0;
      const double a = 3 - q, b = 2 - q, c = 1 - q;
      double v = -5 * a * a * a * a;
      if (q < 2) v += 30 * b * b * b * b;
      if (q < 1) v -= 75 * c * c * c * c;
      return sigma_ * v * inv_h_;
    }
    if (q >= 2) return 0;
    const double t = 1 - 0.5 * q;
    if (dim_ == 1) return -3 * sigma_ * q * t * t * inv_h_;
    return -5 * sigma_ * q * t * t * t * inv_h_;
  }

 private:
  KernelType type_;
  int dim_;
  double h_, inv_h_, sigma_, support_;
};

}  // namespace dmcf::sph
