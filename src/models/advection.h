// Plain advection with gravity, x* = x + dt (v + dt g), v* = (x* - x) / dt: the no-network baseline of the
// evaluation, a StepModel without parameters.
#pragma once

#include "models/step_model.h"

namespace dmcf {

// radius() only serves the density metric and the noise protocol.
ModelPtr make_advection_model(int dim, double dt, double radius);

}  // namespace dmcf
