#include "models/advection.h"

#include <ATen/ATen.h>

namespace dmcf {
namespace {

class Advection : public StepModel {
 public:
  Advection(int dim, double dt, double radius) : dim_(dim), dt_(dt), radius_(radius) {}
  StepResult step(const SceneState& s) override {
    StepResult r;
    r.velocities = s.velocities + dt_ * s.gravity;
    r.positions = s.positions + dt_ * r.velocities;
    return r;
  }
  int dim() const override { return dim_; }
  double dt() const override { return dt_; }
  double radius() const override { return radius_; }

 private:
  int dim_;
  double dt_, radius_;
};

}  // namespace

ModelPtr make_advection_model(int dim, double dt, double radius) {
  return std::make_shared<Advection>(dim, dt, radius);
}

}  // namespace dmcf
