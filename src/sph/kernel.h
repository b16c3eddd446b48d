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
  // W(r) and dW/dr (<= 0) for r >= 0; both are 0 at and beyond the support.
  double w(double r) const;
  double dw(double r) const;

 private:
  KernelType type_;
  int dim_;
  double h_, inv_h_, sigma_, support_;
};

}  // namespace dmcf::sph
