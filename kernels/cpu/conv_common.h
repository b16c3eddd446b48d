// What the CPU adapters of cconv and ascc share: validation, the tensor views (shared with the CUDA adapters)
// and the engine.
#pragma once

#include "checks.h"
#include "cpu/conv_engine.h"
#include "tensor_views.h"
