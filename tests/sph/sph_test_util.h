// Scenes for the SPH tests, written as generator configs so that the tests read them as users do.
#pragma once

#include <string>

#include "sph/config.h"

namespace dmcf::sph::test {

inline GeneratorConfig config_from(const std::string& yaml) { return parse_config(yaml, "test.yaml"); }

}  // namespace dmcf::sph::test
