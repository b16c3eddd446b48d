// TorchScript export of a DMCF model: one self-contained module whose
// forward(pos, vel, box, box_normals, gravity) -> (pos_next, vel_next) is the native step
// (DmcfImpl::forward) written in TorchScript over the dmcf operators, neighbour search included, so that
// it runs with nothing but LibTorch and libdmcf_ops.so.
#pragma once

#include <string>

#include "model_file/model_file.h"

namespace dmcf {

class DmcfImpl;

// The TorchScript source of the module's methods for this model: its layer structure unrolled, its
// hyperparameters as literals, its parameters read as `self.<layer>_<parameter>`. Throws
// std::invalid_argument when a layer's options are outside what the source expresses.
std::string dmcf_torchscript_source(const DmcfImpl& model);

// Writes the module for `loaded` to `out_path` atomically (a temporary file beside it, renamed when
// complete). Only dmcf models export: other model names throw std::invalid_argument
// "export supports dmcf models (model.name is X)".
void export_torchscript(const LoadedModel& loaded, const std::string& out_path);

}  // namespace dmcf
