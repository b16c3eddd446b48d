// An animated, looping GIF through giflib with one fixed 256-colour palette: a 16-step grey ramp (white,
// the two greys of render.h, black and the antialiasing steps between) and 240 samples of speed_colour.
// Each pixel goes to the nearest palette entry (a lazily filled 18-bit RGB lookup table).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

struct GifFileType;

namespace dmcf::render {

class GifWriter {
 public:
  // Opens `path` (the temp file of an OutputFile) and writes the header, palette and the NETSCAPE2.0 loop.
  GifWriter(const std::string& path, int width, int height);
  ~GifWriter();
  GifWriter(const GifWriter&) = delete;
  GifWriter& operator=(const GifWriter&) = delete;

  // One frame from cairo RGB24 pixels (0x00RRGGBB per uint32, `stride` bytes per row); delay in 1/100 s.
  void add_frame(const unsigned char* pixels, int stride, int delay_cs);
  void close();

 private:
  std::uint8_t index_of(std::uint32_t rgb);
  GifFileType* gif_ = nullptr;
  std::string path_;
  int width_, height_;
  std::vector<std::uint8_t> palette_;  // 256 x RGB
  std::vector<std::int16_t> lut_;      // 2^18 entries, -1 = not computed yet
  std::vector<std::uint8_t> line_;
};

}  // namespace dmcf::render
