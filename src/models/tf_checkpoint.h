// Reading TensorFlow object-based checkpoints (shared/reference/formats.md 5) and importing the DMCF
// reference weights (dmcf.md 6) into a Dmcf model.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "models/dmcf.h"

namespace dmcf {

struct TfVariable {
  std::vector<int64_t> shape;
  std::vector<float> values;  // row-major
};

// The float32 variables of the checkpoint `prefix` (reads prefix.index and prefix.data-00000-of-00001), by
// object path without the "/.ATTRIBUTES/VARIABLE_VALUE" suffix; optimizer slots and other dtypes are
// skipped. Checks the table's magic, block compression and each tensor's CRC-32C; errors name the file.
std::map<std::string, TfVariable> read_tf_checkpoint(const std::string& prefix);

// Assigns every parameter of `model` from the reference variable names; returns the number of values
// assigned. Throws, listing each missing variable or shape mismatch, unless all of them match.
int64_t import_tf_checkpoint(DmcfImpl& model, const std::map<std::string, TfVariable>& variables);

}  // namespace dmcf
