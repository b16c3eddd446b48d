// An animated, looping GIF through giflib with one fixed 256-colour palette: a 16-step grey ramp (white,
// the two greys of render.h, black and the antialiasing steps between) and 240 samples of speed_colour.
// Each pixel goes to the nearest palette entry (a lazily filled 18-bit RGB lookup table).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "render/animation_writer.h"

struct GifFileType;

namespace dmcf::render {

class GifWriter : public AnimationWriter {
 public:
  // Opens `path` and writes the header, palette and the NETSCAPE2.0 loop; frames last delay_cs / 100 s.
  GifWriter(const std::string& path, int width, int height, int delay_cs);
  ~GifWriter() override;
  GifWriter(const GifWriter&) = delete;
  GifWriter& operator=(const GifWriter&) = delete;

  void add_frame(const unsigned char* pixels, int stride) override;
  void close() override;

 private:
  std::uint8_t index_of(std::uint32_t rgb);
  GifFileType* gif_ = nullptr;
  std::string path_;
  int width_, height_, delay_cs_;
  std::vector<std::uint8_t> palette_;  // 256 x RGB
  std::vector<std::int16_t> lut_;      // 2^18 entries, -1 = not computed yet
  std::vector<std::uint8_t> line_;
};

}  // namespace dmcf::render
