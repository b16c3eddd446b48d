#include "render/gif_writer.h"

#include <fcntl.h>
#include <gif_lib.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "render/render.h"

namespace dmcf::render {

namespace {

[[noreturn]] void fail(const std::string& path, const char* what, int code) {
  throw std::runtime_error("output '" + path + "': " + what + ": " + GifErrorString(code));
}

std::uint8_t to_byte(double v) { return std::uint8_t(std::lround(std::fmin(std::fmax(v, 0.0), 1.0) * 255)); }

}  // namespace

GifWriter::GifWriter(const std::string& path, int width, int height, int delay_cs)
    : path_(path), width_(width), height_(height), delay_cs_(delay_cs), lut_(std::size_t(1) << 18, -1),
      line_(std::size_t(width)) {
  for (int i = 0; i < 16; ++i) {
    const std::uint8_t v = std::uint8_t(255 - 17 * i);  // 255, 238, ..., 0: holds 153 and 102 exactly
    palette_.insert(palette_.end(), {v, v, v});
  }
  for (int i = 0; i < 240; ++i) {
    const Rgb c = speed_colour(i / 239.0);
    palette_.insert(palette_.end(), {to_byte(c.r), to_byte(c.g), to_byte(c.b)});
  }

  int err = 0;
  // Opened here, not by EGifOpenFileName, which creates files 0600: the GIF gets the usual 0666 & ~umask.
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0666);
  if (fd < 0) throw std::runtime_error("output '" + path + "': cannot create GIF: " + std::strerror(errno));
  gif_ = EGifOpenFileHandle(fd, &err);  // closes fd when it fails and in EGifCloseFile
  if (!gif_) fail(path, "cannot create GIF", err);
  EGifSetGifVersion(gif_, true);
  std::vector<GifColorType> colours(256);
  for (int i = 0; i < 256; ++i) colours[i] = {palette_[3 * i], palette_[3 * i + 1], palette_[3 * i + 2]};
  ColorMapObject* map = GifMakeMapObject(256, colours.data());
  const int ok = EGifPutScreenDesc(gif_, width, height, 8, 0, map);
  GifFreeMapObject(map);
  if (ok != GIF_OK) fail(path, "cannot write GIF header", gif_->Error);
  // NETSCAPE2.0 application extension: sub-block 1, loop count 0 = forever.
  const GifByteType app[] = {'N', 'E', 'T', 'S', 'C', 'A', 'P', 'E', '2', '.', '0'};
  const GifByteType loop[] = {1, 0, 0};
  if (EGifPutExtensionLeader(gif_, APPLICATION_EXT_FUNC_CODE) != GIF_OK ||
      EGifPutExtensionBlock(gif_, sizeof app, app) != GIF_OK ||
      EGifPutExtensionBlock(gif_, sizeof loop, loop) != GIF_OK || EGifPutExtensionTrailer(gif_) != GIF_OK)
    fail(path, "cannot write the loop extension", gif_->Error);
}

GifWriter::~GifWriter() {
  if (gif_) EGifCloseFile(gif_, nullptr);
}

std::uint8_t GifWriter::index_of(std::uint32_t rgb) {
  const std::uint32_t r = (rgb >> 16) & 255, g = (rgb >> 8) & 255, b = rgb & 255;
  const std::size_t key = (r >> 2) << 12 | (g >> 2) << 6 | (b >> 2);
  std::int16_t& slot = lut_[key];
  if (slot < 0) {
    // Nearest to the centre of the 6-bit cell.
    const int cr = int(r & ~3u) + 2, cg = int(g & ~3u) + 2, cb = int(b & ~3u) + 2;
    int best = 0, best_d = 1 << 30;
    for (int i = 0; i < 256; ++i) {
      const int dr = cr - palette_[3 * i], dg = cg - palette_[3 * i + 1], db = cb - palette_[3 * i + 2];
      const int d = dr * dr + dg * dg + db * db;
      if (d < best_d) best_d = d, best = i;
    }
    slot = std::int16_t(best);
  }
  return std::uint8_t(slot);
}

void GifWriter::add_frame(const unsigned char* pixels, int stride) {
  GraphicsControlBlock gcb{};
  gcb.DisposalMode = DISPOSE_DO_NOT;
  gcb.UserInputFlag = false;
  gcb.DelayTime = delay_cs_;
  gcb.TransparentColor = NO_TRANSPARENT_COLOR;
  GifByteType ext[4];
  EGifGCBToExtension(&gcb, ext);
  if (EGifPutExtension(gif_, GRAPHICS_EXT_FUNC_CODE, sizeof ext, ext) != GIF_OK ||
      EGifPutImageDesc(gif_, 0, 0, width_, height_, false, nullptr) != GIF_OK)
    fail(path_, "cannot write a GIF frame", gif_->Error);
  for (int y = 0; y < height_; ++y) {
    const auto* row = reinterpret_cast<const std::uint32_t*>(pixels + std::size_t(y) * std::size_t(stride));
    for (int x = 0; x < width_; ++x) line_[std::size_t(x)] = index_of(row[x]);
    if (EGifPutLine(gif_, line_.data(), width_) != GIF_OK) fail(path_, "cannot write a GIF frame", gif_->Error);
  }
}

void GifWriter::close() {
  int err = 0;
  const int ok = EGifCloseFile(gif_, &err);
  gif_ = nullptr;
  if (ok != GIF_OK) fail(path_, "cannot finish the GIF", err);
}

}  // namespace dmcf::render
