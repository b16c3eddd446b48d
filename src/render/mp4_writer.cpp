#include "render/mp4_writer.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}

#include <stdexcept>

namespace dmcf::render {

namespace {

[[noreturn]] void fail(const std::string& path, const std::string& what, int code = 0) {
  std::string msg = "output '" + path + "': " + what;
  if (code < 0) {
    char buf[AV_ERROR_MAX_STRING_SIZE] = {0};
    av_strerror(code, buf, sizeof buf);
    msg += ": " + std::string(buf);
  }
  throw std::runtime_error(msg);
}

}  // namespace

Mp4Writer::Mp4Writer(const std::string& path, int width, int height, double fps) : path_(path) {
  try {
    open(width, height, fps);
  } catch (...) {
    release();  // the destructor does not run for a constructor that throws
    throw;
  }
}

void Mp4Writer::open(int width, int height, double fps) {
  const std::string& path = path_;
  if (width % 2 || height % 2)
    fail(path, "MP4 (yuv420p) needs an even width and height, found " + std::to_string(width) + "x" +
                   std::to_string(height));
  av_log_set_level(AV_LOG_ERROR);
  // The container is named explicitly: the temp file's name does not end in .mp4.
  int err = avformat_alloc_output_context2(&format_, nullptr, "mp4", path.c_str());
  if (err < 0 || !format_) fail(path, "cannot set up the MP4 container", err);
  const AVCodec* codec = avcodec_find_encoder(AV_CODEC_ID_H264);
  if (!codec) fail(path, "this libavcodec has no H.264 encoder (Debian's links libx264)");
  stream_ = avformat_new_stream(format_, nullptr);
  codec_ = avcodec_alloc_context3(codec);
  frame_ = av_frame_alloc();
  packet_ = av_packet_alloc();
  if (!stream_ || !codec_ || !frame_ || !packet_) fail(path, "out of memory setting up the encoder");
  codec_->width = width;
  codec_->height = height;
  codec_->pix_fmt = AV_PIX_FMT_YUV420P;
  codec_->framerate = av_d2q(fps, 1000);
  codec_->time_base = av_inv_q(codec_->framerate);
  codec_->gop_size = 25;
  if (format_->oformat->flags & AVFMT_GLOBALHEADER) codec_->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  av_opt_set(codec_->priv_data, "preset", "medium", 0);
  av_opt_set(codec_->priv_data, "crf", "20", 0);  // flat colours and thin text: a little above x264's default
  if ((err = avcodec_open2(codec_, codec, nullptr)) < 0) fail(path, "cannot open the H.264 encoder", err);
  if ((err = avcodec_parameters_from_context(stream_->codecpar, codec_)) < 0)
    fail(path, "cannot set the stream parameters", err);
  stream_->time_base = codec_->time_base;
  stream_->avg_frame_rate = codec_->framerate;
  frame_->format = codec_->pix_fmt;
  frame_->width = width;
  frame_->height = height;
  if ((err = av_frame_get_buffer(frame_, 0)) < 0) fail(path, "cannot allocate a video frame", err);
  // cairo's RGB24 is 0x00RRGGBB in native byte order: B, G, R, X in memory on little-endian machines.
  sws_ = sws_getContext(width, height, AV_PIX_FMT_BGR0, width, height, AV_PIX_FMT_YUV420P, SWS_BICUBIC, nullptr,
                        nullptr, nullptr);
  if (!sws_) fail(path, "cannot set up the RGB -> YUV conversion");
  if ((err = avio_open(&format_->pb, path.c_str(), AVIO_FLAG_WRITE)) < 0) fail(path, "cannot create the file", err);
  if ((err = avformat_write_header(format_, nullptr)) < 0) fail(path, "cannot write the MP4 header", err);
}

Mp4Writer::~Mp4Writer() { release(); }

void Mp4Writer::release() {
  sws_freeContext(sws_);
  sws_ = nullptr;
  av_packet_free(&packet_);
  av_frame_free(&frame_);
  avcodec_free_context(&codec_);
  if (format_) {
    if (format_->pb) avio_closep(&format_->pb);
    avformat_free_context(format_);
    format_ = nullptr;
  }
}

void Mp4Writer::add_frame(const unsigned char* pixels, int stride) {
  int err = av_frame_make_writable(frame_);
  if (err < 0) fail(path_, "cannot reuse the video frame", err);
  const uint8_t* src[1] = {pixels};
  const int src_stride[1] = {stride};
  sws_scale(sws_, src, src_stride, 0, frame_->height, frame_->data, frame_->linesize);
  frame_->pts = next_pts_++;
  encode(frame_);
}

void Mp4Writer::encode(const AVFrame* frame) {
  int err = avcodec_send_frame(codec_, frame);
  if (err < 0) fail(path_, "cannot encode a frame", err);
  while ((err = avcodec_receive_packet(codec_, packet_)) >= 0) {
    av_packet_rescale_ts(packet_, codec_->time_base, stream_->time_base);
    packet_->stream_index = stream_->index;
    err = av_interleaved_write_frame(format_, packet_);  // takes the packet's data
    if (err < 0) fail(path_, "cannot write a frame", err);
  }
  if (err != AVERROR(EAGAIN) && err != AVERROR_EOF) fail(path_, "cannot encode a frame", err);
}

void Mp4Writer::close() {
  encode(nullptr);
  int err = av_write_trailer(format_);
  if (err < 0) fail(path_, "cannot finish the MP4", err);
  if ((err = avio_closep(&format_->pb)) < 0) fail(path_, "cannot close the file", err);
}

}  // namespace dmcf::render
