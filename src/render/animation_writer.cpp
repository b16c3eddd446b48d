#include "render/animation_writer.h"

#include <cmath>
#include <stdexcept>

#include "render/gif_writer.h"
#if DMCF_WITH_VIDEO
#include "render/mp4_writer.h"
#endif

namespace dmcf::render {

std::unique_ptr<AnimationWriter> open_animation(const std::string& format, const std::string& path, int width,
                                                int height, double fps) {
#if DMCF_WITH_VIDEO
  if (format == ".mp4") return std::make_unique<Mp4Writer>(path, width, height, fps);
#else
  if (format == ".mp4")
    throw std::invalid_argument("animation format .mp4: this dmcf was built without MP4 output (DMCF_WITH_VIDEO=OFF); "
                                "write a .gif");
#endif
  if (format == ".gif") return std::make_unique<GifWriter>(path, width, height, int(std::lround(100 / fps)));
  throw std::invalid_argument("animation format: expected .gif or .mp4, found '" + format + "'");
}

}  // namespace dmcf::render
