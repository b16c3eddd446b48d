// H.264 video in an MP4 container through libavformat/libavcodec (Debian's libx264), yuv420p so that
// browsers and players show it; cairo's RGB24 pixels are converted with libswscale.
#pragma once

#include <string>

#include "render/animation_writer.h"

struct AVCodecContext;
struct AVFormatContext;
struct AVFrame;
struct AVPacket;
struct AVStream;
struct SwsContext;

namespace dmcf::render {

class Mp4Writer : public AnimationWriter {
 public:
  // width and height even; fps > 0.
  Mp4Writer(const std::string& path, int width, int height, double fps);
  ~Mp4Writer() override;
  Mp4Writer(const Mp4Writer&) = delete;
  Mp4Writer& operator=(const Mp4Writer&) = delete;

  void add_frame(const unsigned char* pixels, int stride) override;
  void close() override;

 private:
  void open(int width, int height, double fps);
  void release();                     // frees whatever open() allocated
  void encode(const AVFrame* frame);  // null: flush the encoder
  std::string path_;
  long next_pts_ = 0;
  AVFormatContext* format_ = nullptr;
  AVCodecContext* codec_ = nullptr;
  AVStream* stream_ = nullptr;
  AVFrame* frame_ = nullptr;
  AVPacket* packet_ = nullptr;
  SwsContext* sws_ = nullptr;
};

}  // namespace dmcf::render
