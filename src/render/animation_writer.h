// Animations drawn frame by frame from cairo RGB24 pixels (0x00RRGGBB per uint32, `stride` bytes per row):
// a looping GIF (giflib) or an H.264 MP4 (libavcodec). The caller names the file (a temporary of output::write_file).
#pragma once

#include <memory>
#include <string>

namespace dmcf::render {

class AnimationWriter {
 public:
  virtual ~AnimationWriter() = default;
  virtual void add_frame(const unsigned char* pixels, int stride) = 0;
  virtual void close() = 0;  // finishes the file; throws when it cannot
};

// format: ".gif" or ".mp4" (an extension as extension_of gives it). MP4 needs an even width and height.
std::unique_ptr<AnimationWriter> open_animation(const std::string& format, const std::string& path, int width,
                                                int height, double fps);

}  // namespace dmcf::render
