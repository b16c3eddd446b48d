#include <algorithm>
#include <cmath>

#include "render/render.h"

namespace dmcf::render {

Rgb speed_colour(double fraction) {
  // Nine evenly spaced stops of viridis (perceptually uniform, colour-blind safe), linear in between.
  static constexpr unsigned kStops[9] = {0x440154, 0x472c7a, 0x3b518b, 0x2c718e, 0x21908d,
                                         0x27ad81, 0x5cc863, 0xaadc32, 0xfde725};
  const double f = std::isfinite(fraction) ? std::clamp(fraction, 0.0, 1.0) : 0.0;
  const double s = f * 8;
  const int i = std::min(int(s), 7);
  const double w = s - i;
  auto channel = [&](int shift) {
    const double a = (kStops[i] >> shift & 255) / 255.0, b = (kStops[i + 1] >> shift & 255) / 255.0;
    return a + (b - a) * w;
  };
  return {channel(16), channel(8), channel(0)};
}

}  // namespace dmcf::render
