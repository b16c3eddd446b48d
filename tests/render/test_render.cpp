// Rendering: pixels of a hand-made rollout against the colour map, the GIF block structure, the MP4 decoded
// back with libavcodec, metric plots and the errors (with no output left behind).
#include <cairo.h>
#include <fontconfig/fontconfig.h>
#include <gif_lib.h>
#include <unistd.h>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libswscale/swscale.h>
}

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "render/render.h"
#include "rollout_writer.h"

namespace fs = std::filesystem;
using namespace dmcf::render;
using namespace render_test;

namespace {

// Cairo keeps fonts (and fontconfig patterns) cached for the process; release them at exit so that the
// Sanitize build's leak checker sees only our own allocations.
struct ReleaseFontCaches {
  ~ReleaseFontCaches() {
    cairo_debug_reset_static_data();
    FcFini();
  }
} release_font_caches;

// A fresh, empty directory per test case.
struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& name)
      : path(fs::temp_directory_path() / ("dmcf-render-" + std::to_string(::getpid()) + "-" + name)) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
  std::string operator/(const std::string& f) const { return (path / f).string(); }
  std::size_t entries() const { return std::size_t(std::distance(fs::directory_iterator(path), fs::directory_iterator())); }
};

// Three frames, dt = 0.1, in the unit square (boundary samples at its corners):
//   A fluid:     prediction (0.3,0.5) (0.4,0.5) (0.5,0.5) -> last speed 1;   truth ... (0.35,0.5) (0.4,0.5) -> 0.5
//   B fluid:     prediction (0.7,0.2) (0.7,0.2) (0.7,0.4) -> last speed 2;   truth ... (0.7,0.3) (0.7,0.6) -> 3
//   C kinematic: (0.2,0.8) throughout.
// The colour scale tops out at the truth's largest speed of the drawn (last) frame: 3.
Traj hand_made() {
  Traj t;
  t.T = 3, t.N = 3;
  t.position = {0.3f, 0.5f, 0.7f, 0.2f, 0.2f, 0.8f,  //
                0.4f, 0.5f, 0.7f, 0.2f, 0.2f, 0.8f,  //
                0.5f, 0.5f, 0.7f, 0.4f, 0.2f, 0.8f};
  t.ground_truth = std::vector<float>{0.3f, 0.5f,  0.7f, 0.2f, 0.2f, 0.8f,  //
                                      0.35f, 0.5f, 0.7f, 0.3f, 0.2f, 0.8f,  //
                                      0.4f, 0.5f,  0.7f, 0.6f, 0.2f, 0.8f};
  t.fluid = {1, 1, 0};
  t.boundary = {0, 0, 1, 0, 0, 1, 1, 1};
  return t;
}

// A 10 x 10 block (spacing 0.02) falling freely above a floor of boundary samples, y = y0 - g (f dt)^2 / 2:
// g = 9.81 predicted, 9 in the truth, so the speed at frame f >= 1 is g dt (2f - 1) / 2.
Traj falling_block(std::size_t T, double dt) {
  Traj t;
  t.T = T, t.N = 100;
  t.fluid.assign(t.N, 1);
  std::vector<float> gt;
  for (std::size_t f = 0; f < T; ++f)
    for (int i = 0; i < 100; ++i) {
      const double x = 0.3 + 0.02 * (i % 10), y = 0.6 + 0.02 * (i / 10), s = std::pow(double(f) * dt, 2) / 2;
      t.position.insert(t.position.end(), {float(x), float(y - 9.81 * s)});
      gt.insert(gt.end(), {float(x), float(y - 9.0 * s)});
    }
  t.ground_truth = gt;
  for (int i = 0; i <= 50; ++i) t.boundary.insert(t.boundary.end(), {0.02f * i, 0.0f});
  return t;
}

struct Image {
  int width = 0, height = 0;
  std::vector<std::uint32_t> px;
  explicit Image(const std::string& png) {
    cairo_surface_t* s = cairo_image_surface_create_from_png(png.c_str());
    REQUIRE(cairo_surface_status(s) == CAIRO_STATUS_SUCCESS);
    width = cairo_image_surface_get_width(s), height = cairo_image_surface_get_height(s);
    const int stride = cairo_image_surface_get_stride(s);
    const unsigned char* data = cairo_image_surface_get_data(s);
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x) px.push_back(reinterpret_cast<const std::uint32_t*>(data + y * stride)[x]);
    cairo_surface_destroy(s);
  }
  std::uint32_t at(std::array<double, 2> p) const { return px[std::size_t(int(p[1]) * width + int(p[0]))]; }
};

// Channel-wise within `tol` of 0..255.
bool near(std::uint32_t argb, double r, double g, double b, int tol) {
  auto ok = [&](int shift, double want) { return std::abs(int(argb >> shift & 255) - int(std::lround(want * 255))) <= tol; };
  return ok(16, r) && ok(8, g) && ok(0, b);
}
bool near(std::uint32_t argb, const Rgb& c, int tol) { return near(argb, c.r, c.g, c.b, tol); }

std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}

// Walks the GIF blocks (header, screen, global table, extensions, images, trailer) independently of giflib.
struct GifBlocks {
  bool loops_forever = false, trailer = false;
  int images = 0;
};
GifBlocks parse_gif(const std::string& b) {
  GifBlocks out;
  REQUIRE(b.size() > 13);
  auto u8 = [&](std::size_t i) { REQUIRE(i < b.size()); return int(std::uint8_t(b[i])); };
  std::size_t p = 13;
  if (u8(10) & 0x80) p += 3u << ((u8(10) & 7) + 1);
  auto skip_sub_blocks = [&] {
    while (int n = u8(p)) p += std::size_t(n) + 1;
    ++p;
  };
  while (p < b.size()) {
    const int tag = u8(p++);
    if (tag == 0x3B) {
      out.trailer = true;
      break;
    }
    if (tag == 0x21) {
      const int label = u8(p++);
      if (label == 0xFF && u8(p) == 11 && b.compare(p + 1, 11, "NETSCAPE2.0") == 0 && u8(p + 12) == 3 &&
          u8(p + 13) == 1 && u8(p + 14) == 0 && u8(p + 15) == 0)
        out.loops_forever = true;
      skip_sub_blocks();
    } else if (tag == 0x2C) {
      ++out.images;
      const int flags = u8(p + 8);
      p += 9;
      if (flags & 0x80) p += 3u << ((flags & 7) + 1);
      ++p;  // LZW minimum code size
      skip_sub_blocks();
    } else {
      FAIL("unexpected GIF block " << tag);
    }
  }
  return out;
}

template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

// Every frame of a video file decoded with libavformat/libavcodec, as 0x00RRGGBB pixels.
struct Video {
  int width = 0, height = 0;
  std::string codec;
  std::vector<std::vector<std::uint32_t>> frames;
};

Video decode_video(const std::string& path) {
  Video v;
  AVFormatContext* fmt = nullptr;
  REQUIRE(avformat_open_input(&fmt, path.c_str(), nullptr, nullptr) == 0);
  REQUIRE(avformat_find_stream_info(fmt, nullptr) >= 0);
  const AVCodec* codec = nullptr;
  const int stream = av_find_best_stream(fmt, AVMEDIA_TYPE_VIDEO, -1, -1, &codec, 0);
  REQUIRE(stream >= 0);
  AVCodecContext* ctx = avcodec_alloc_context3(codec);
  REQUIRE(avcodec_parameters_to_context(ctx, fmt->streams[stream]->codecpar) >= 0);
  REQUIRE(avcodec_open2(ctx, codec, nullptr) == 0);
  v.codec = codec->name;
  AVPacket* pkt = av_packet_alloc();
  AVFrame* frame = av_frame_alloc();
  SwsContext* sws = nullptr;
  auto drain = [&] {
    while (avcodec_receive_frame(ctx, frame) == 0) {
      v.width = frame->width, v.height = frame->height;
      sws = sws_getCachedContext(sws, frame->width, frame->height, AVPixelFormat(frame->format), frame->width,
                                 frame->height, AV_PIX_FMT_BGR0, SWS_BICUBIC, nullptr, nullptr, nullptr);
      std::vector<std::uint32_t> px(std::size_t(frame->width) * std::size_t(frame->height));
      uint8_t* dst[1] = {reinterpret_cast<uint8_t*>(px.data())};
      const int dst_stride[1] = {4 * frame->width};
      sws_scale(sws, frame->data, frame->linesize, 0, frame->height, dst, dst_stride);
      v.frames.push_back(std::move(px));
    }
  };
  while (av_read_frame(fmt, pkt) >= 0) {
    if (pkt->stream_index == stream) REQUIRE(avcodec_send_packet(ctx, pkt) == 0);
    av_packet_unref(pkt);
    drain();
  }
  avcodec_send_packet(ctx, nullptr);
  drain();
  sws_freeContext(sws);
  av_frame_free(&frame);
  av_packet_free(&pkt);
  avcodec_free_context(&ctx);
  avformat_close_input(&fmt);
  return v;
}

// Mean pixel row of the saturated (speed-coloured) pixels inside a rectangle: where the fluid is drawn.
double coloured_row(const std::vector<std::uint32_t>& px, int width, const std::array<double, 4>& rect) {
  double sum = 0, count = 0;
  for (int y = int(rect[1]); y < int(rect[3]); ++y)
    for (int x = int(rect[0]); x < int(rect[2]); ++x) {
      const std::uint32_t c = px[std::size_t(y * width + x)];
      const int r = c >> 16 & 255, g = c >> 8 & 255, b = c & 255;
      if (std::max({r, g, b}) - std::min({r, g, b}) > 60) sum += y, ++count;
    }
  REQUIRE(count > 0);
  return sum / count;
}

TEST_CASE("select_frames: stride, cap and the last frame", "[eval]") {
  using V = std::vector<std::size_t>;
  CHECK(select_frames(7, 2, 200) == V{0, 2, 4, 6});
  CHECK(select_frames(8, 2, 200) == V{0, 2, 4, 6, 7});
  CHECK(select_frames(7, 1, 3) == V{0, 3, 6});
  CHECK(select_frames(8, 1, 3) == V{0, 4, 7});
  CHECK(select_frames(5, 1, 1) == V{4});
  CHECK(select_frames(1, 1, 200) == V{0});
  for (std::size_t T : {2, 50, 201, 1001}) CHECK(select_frames(T, 1, 200).size() <= 200);
}

TEST_CASE("speed_colour is viridis-like and clamped", "[eval]") {
  const Rgb lo = speed_colour(0), hi = speed_colour(1), mid = speed_colour(0.5);
  CHECK(lo.r == Approx(0x44 / 255.0));
  CHECK(lo.b == Approx(0x54 / 255.0));
  CHECK(hi.r == Approx(0xfd / 255.0));
  CHECK(hi.g == Approx(0xe7 / 255.0));
  CHECK(mid.g == Approx(0x90 / 255.0));
  CHECK(speed_colour(-3).r == lo.r);
  CHECK(speed_colour(7).g == hi.g);
  // Lightness grows along the map (perceptual order).
  auto luma = [](const Rgb& c) { return 0.2126 * c.r + 0.7152 * c.g + 0.0722 * c.b; };
  for (int i = 0; i < 20; ++i) CHECK(luma(speed_colour(i / 20.0)) < luma(speed_colour((i + 1) / 20.0)));
}

TEST_CASE("a PNG frame of a hand-made rollout: size, speed colours, greys", "[eval]") {
  TempDir dir("png");
  write_rollout(dir / "r.h5", 0.1, 2, {hand_made()});
  RenderOptions o;
  o.rollout_path = dir / "r.h5";
  o.out_path = dir / "last.png";
  o.radius = 0.03;
  const RenderResult r = render_rollout(o);
  REQUIRE(r.frames == std::vector<std::size_t>{2});
  CHECK(r.speed_max == Approx(3.0).epsilon(1e-5));
  REQUIRE(r.layout.panels == 2);

  // The bounds' centre (0.5, 0.5) lands in the middle of each drawing area; the panels are side by side.
  for (int p = 0; p < 2; ++p) {
    const auto& a = r.layout.plot[std::size_t(p)];
    const auto c = r.layout.to_pixel(p, 0.5, 0.5);
    CHECK(c[0] == Approx(0.5 * (a[0] + a[2])));
    CHECK(c[1] == Approx(0.5 * (a[1] + a[3])));
  }
  CHECK(r.layout.plot[1][0] >= r.layout.plot[0][2]);
  // The unit square plus 4% margins fits the drawing area's height exactly (it is the tighter side).
  const auto& a = r.layout.plot[0];
  CHECK(r.layout.scale == Approx((a[3] - a[1]) / 1.08));
  CHECK(r.radius_px == Approx(0.03 * r.layout.scale));
  CHECK(r.radius_px > 3);

  const Image img(o.out_path);
  CHECK(img.width == 640);
  CHECK(img.height == 320);
  // y up: a higher particle is higher on screen.
  CHECK(r.layout.to_pixel(0, 0.7, 0.4)[1] < r.layout.to_pixel(0, 0.7, 0.2)[1]);
  CHECK(near(img.at(r.layout.to_pixel(0, 0.5, 0.5)), speed_colour(1.0 / 3), 3));  // A predicted, speed 1
  CHECK(near(img.at(r.layout.to_pixel(0, 0.7, 0.4)), speed_colour(2.0 / 3), 3));  // B predicted, speed 2
  CHECK(near(img.at(r.layout.to_pixel(1, 0.4, 0.5)), speed_colour(0.5 / 3), 3));  // A true, speed 0.5
  CHECK(near(img.at(r.layout.to_pixel(1, 0.7, 0.6)), speed_colour(1.0), 3));      // B true, speed 3
  for (int p = 0; p < 2; ++p) {
    CHECK(near(img.at(r.layout.to_pixel(p, 0.2, 0.8)), kKinematicGrey, 2));
    CHECK(near(img.at(r.layout.to_pixel(p, 0.0, 0.0)), kBoundaryGrey, 2));
    CHECK(near(img.at(r.layout.to_pixel(p, 0.5, 0.8)), 1, 1, 1, 0));  // empty space is white
  }
  CHECK(dir.entries() == 2);  // r.h5 and last.png, no temp file
}

TEST_CASE("PNG of an earlier frame, fixed colour scale, one panel without ground truth", "[eval]") {
  TempDir dir("png1");
  Traj t = hand_made();
  t.ground_truth.reset();
  write_rollout(dir / "r.h5", 0.1, 2, {t});
  RenderOptions o;
  o.rollout_path = dir / "r.h5";
  o.out_path = dir / "f1.png";
  o.frame = 1;
  o.speed_max = 2;
  o.radius = 0.03;
  o.width = 400, o.height = 300;
  const RenderResult r = render_rollout(o);
  CHECK(r.layout.panels == 1);
  const Image img(o.out_path);
  CHECK(img.width == 400);
  CHECK(img.height == 300);
  CHECK(near(img.at(r.layout.to_pixel(0, 0.4, 0.5)), speed_colour(1.0 / 2), 3));  // A: 0.1 / 0.1 = 1
  CHECK(near(img.at(r.layout.to_pixel(0, 0.7, 0.2)), speed_colour(0.0), 3));      // B did not move yet
}

TEST_CASE("a prediction thrown out of the scene does not move the view", "[eval]") {
  TempDir dir("away");
  Traj t = hand_made();
  write_rollout(dir / "near.h5", 0.1, 2, {t});
  t.position[14] = 40.f;  // B's last predicted x: far outside the walls and the ground truth
  write_rollout(dir / "far.h5", 0.1, 2, {t});
  RenderOptions o;
  o.radius = 0.03;
  o.rollout_path = dir / "near.h5";
  o.out_path = dir / "near.png";
  const RenderResult a = render_rollout(o);
  o.rollout_path = dir / "far.h5";
  o.out_path = dir / "far.png";
  const RenderResult b = render_rollout(o);
  CHECK(b.layout.scale == Approx(a.layout.scale));
  CHECK(b.layout.world_x == Approx(a.layout.world_x));
  CHECK(b.layout.world_y == Approx(a.layout.world_y));
  // A is still drawn where it was; B is clipped away instead of painting over the ground-truth panel.
  const Image img(o.out_path);
  CHECK(near(img.at(b.layout.to_pixel(0, 0.5, 0.5)), speed_colour(1.0 / 3), 3));
  CHECK(near(img.at(b.layout.to_pixel(1, 0.7, 0.6)), speed_colour(1.0), 3));
}

TEST_CASE("3D: x-y projection drawn back to front by z", "[eval]") {
  TempDir dir("3d");
  Traj t;
  t.T = 2, t.N = 2;
  // Two particles over the same x-y point; the nearer one (larger z) is fast, the farther one slow.
  t.position = {0.5f, 0.5f, 0.9f, 0.5f, 0.5f, 0.1f,  //
                0.5f, 0.5f, 1.0f, 0.5f, 0.5f, 0.1f};
  t.fluid = {1, 1};
  t.boundary = {0, 0, 0, 1, 1, 1};
  write_rollout(dir / "r.h5", 0.1, 3, {t});
  RenderOptions o;
  o.rollout_path = dir / "r.h5";
  o.out_path = dir / "r.png";
  o.radius = 0.05;
  const RenderResult r = render_rollout(o);
  CHECK(r.speed_max == Approx(1.0).epsilon(1e-5));
  const Image img(o.out_path);
  CHECK(near(img.at(r.layout.to_pixel(0, 0.5, 0.5)), speed_colour(1.0), 3));
}

namespace {

// The animation tests' input: falling_block(13 frames, dt) in dir/r.h5, every 2nd frame drawn into dir/<file>.
constexpr double kFallDt = 0.02;
RenderOptions falling_block_animation(const TempDir& dir, const std::string& file) {
  write_rollout(dir / "r.h5", kFallDt, 2, {falling_block(13, kFallDt)});
  RenderOptions o;
  o.rollout_path = dir / "r.h5";
  o.out_path = dir / file;
  o.every = 2;
  return o;
}

// Whether `path` has the permissions of any new file of this process (giflib alone creates its files 0600).
bool has_new_file_permissions(const TempDir& dir, const std::string& path) {
  std::ofstream(dir / "plain.txt") << "x";
  return fs::status(path).permissions() == fs::status(dir / "plain.txt").permissions();
}

}  // namespace

TEST_CASE("an animated GIF of a falling block: GIF89a, looping, one image per drawn frame", "[eval]") {
  TempDir dir("gif");
  const double dt = kFallDt;
  const RenderOptions o = falling_block_animation(dir, "r.gif");
  const RenderResult r = render_rollout(o);
  REQUIRE(r.frames == std::vector<std::size_t>{0, 2, 4, 6, 8, 10, 12});

  const std::string bytes = slurp(o.out_path);
  REQUIRE(bytes.compare(0, 6, "GIF89a") == 0);
  CHECK((std::uint8_t(bytes[6]) | std::uint8_t(bytes[7]) << 8) == 640);
  CHECK((std::uint8_t(bytes[8]) | std::uint8_t(bytes[9]) << 8) == 320);
  const GifBlocks blocks = parse_gif(bytes);
  CHECK(blocks.loops_forever);
  CHECK(blocks.trailer);
  CHECK(blocks.images == 7);

  // The scale tops out at the truth's speed at frame 12.
  CHECK(r.speed_max == Approx(9.0 * dt * 23 / 2).epsilon(1e-4));
  CHECK(r.radius_px == Approx(0.01 * r.layout.scale).epsilon(1e-3));  // half the spacing
  // giflib agrees; in image 3 (frame 6) the lower-left particle has the colour of its speed in both panels.
  int err = 0;
  GifFileType* g = DGifOpenFileName(o.out_path.c_str(), &err);
  REQUIRE(g);
  REQUIRE(DGifSlurp(g) == GIF_OK);
  CHECK(g->ImageCount == 7);
  for (int panel = 0; panel < 2; ++panel) {
    const double grav = panel == 0 ? 9.81 : 9.0;
    const auto p = r.layout.to_pixel(panel, 0.3, 0.6 - grav * std::pow(6 * dt, 2) / 2);
    const GifByteType index = g->SavedImages[3].RasterBits[int(p[1]) * 640 + int(p[0])];
    const GifColorType c = g->SColorMap->Colors[index];
    const Rgb want = speed_colour(grav * dt * 11 / 2 / r.speed_max);
    CHECK(std::abs(c.Red - want.r * 255) <= 6);
    CHECK(std::abs(c.Green - want.g * 255) <= 6);
    CHECK(std::abs(c.Blue - want.b * 255) <= 6);
  }
  DGifCloseFile(g, &err);
  CHECK(dir.entries() == 2);
  CHECK(has_new_file_permissions(dir, o.out_path));
}

TEST_CASE("an MP4 of a falling block: H.264, one video frame per drawn frame, the same pictures as PNGs", "[eval]") {
  TempDir dir("mp4");
  const RenderOptions o = falling_block_animation(dir, "r.mp4");
  const RenderResult r = render_rollout(o);
  REQUIRE(r.frames == std::vector<std::size_t>{0, 2, 4, 6, 8, 10, 12});
  CHECK(dir.entries() == 2);
  CHECK(has_new_file_permissions(dir, o.out_path));
  const Video v = decode_video(o.out_path);
  CHECK(v.codec == "h264");
  CHECK(v.width == 640);
  CHECK(v.height == 320);
  REQUIRE(v.frames.size() == 7);
  // Video frame k shows rollout frame 2k: the block sits where the PNG of that frame draws it (lossy
  // compression moves the centroid by well under a pixel), in both panels, and it falls between frames.
  for (const std::size_t k : {std::size_t(0), std::size_t(3), std::size_t(6)}) {
    RenderOptions png = o;
    png.out_path = dir / "f.png";
    png.every = 1;
    png.frame = long(r.frames[k]);
    render_rollout(png);
    const Image img(png.out_path);
    for (int panel = 0; panel < 2; ++panel) {
      const auto& rect = r.layout.plot[std::size_t(panel)];
      INFO("video frame " << k << ", panel " << panel);
      CHECK(coloured_row(v.frames[k], v.width, rect) == Approx(coloured_row(img.px, img.width, rect)).margin(0.5));
    }
  }
  const auto& rect = r.layout.plot[0];
  CHECK(coloured_row(v.frames[6], v.width, rect) > coloured_row(v.frames[0], v.width, rect) + 20);
}

TEST_CASE("write_metric_plots: a grid of the expected size", "[eval]") {
  TempDir dir("plots");
  std::vector<MetricPlot> plots;
  for (int m = 0; m < 4; ++m) {
    MetricPlot p{"metric " + std::to_string(m), {}};
    for (const char* model : {"dmcf", "cconv"}) {
      Curve c{model, {}};
      for (int f = 0; f < 30; ++f) c.values.push_back(m == 1 ? std::pow(10.0, -6 + f / 5.0) : f * (model[0] == 'd' ? 1 : 2));
      p.curves.push_back(c);
    }
    plots.push_back(p);
  }
  plots[2].curves[0].values[5] = NAN;  // a gap, not a failure
  const auto size = metric_plot_size(4);
  CHECK(size == std::array<int, 2>{3 * 360, 28 + 2 * 240});
  CHECK(metric_plot_size(2) == std::array<int, 2>{2 * 360, 28 + 240});
  write_metric_plots(plots, dir / "m.png");
  const Image img(dir / "m.png");
  CHECK(img.width == 1080);
  CHECK(img.height == 508);
  // Both models' curves are drawn in distinct colours (pixels that are neither white nor grey).
  std::size_t coloured = 0;
  for (auto v : img.px) {
    const int r = v >> 16 & 255, g = v >> 8 & 255, b = v & 255;
    coloured += std::max({r, g, b}) - std::min({r, g, b}) > 60;
  }
  CHECK(coloured > 1000);
  CHECK(dir.entries() == 1);

  CHECK_THAT(error_of([&] { write_metric_plots({}, dir / "e.png"); }), Catch::Contains("no metrics"));
  CHECK_THAT(error_of([&] { write_metric_plots(plots, dir / "e.jpg"); }), Catch::Contains(".jpg"));
  // A directory that cannot be made (a file of that name is there).
  CHECK_THAT(error_of([&] { write_metric_plots(plots, dir / "m.png/e.png"); }),
             Catch::Contains("m.png/e.png") && Catch::Contains("cannot create the directory"));
  CHECK(dir.entries() == 1);
  // Missing parent directories are made.
  write_metric_plots(plots, dir / "new/sub/m.png");
  CHECK(Image(dir / "new/sub/m.png").width == 1080);
}

TEST_CASE("bad inputs name what is wrong and leave no output", "[eval]") {
  TempDir dir("bad");
  write_rollout(dir / "r.h5", 0.1, 2, {hand_made()});
  Traj no_position = hand_made();
  no_position.write_position = false;
  write_rollout(dir / "nopos.h5", 0.1, 2, {no_position});
  Traj short_truth = hand_made();
  short_truth.ground_truth->resize(12);
  write_rollout(dir / "short.h5", 0.1, 2, {short_truth});
  const std::size_t inputs = dir.entries();

  auto render = [&](const std::string& in, const std::string& out, auto&& tweak) {
    RenderOptions o;
    o.rollout_path = dir / in;
    o.out_path = dir / out;
    tweak(o);
    return error_of([&] { render_rollout(o); });
  };
  auto none = [](RenderOptions&) {};
  const std::string missing = render("nopos.h5", "a.gif", none);
  CHECK_THAT(missing, Catch::Contains("'position'") && Catch::Contains("missing") && Catch::Contains("00000"));
  CHECK_THAT(render("short.h5", "a.gif", none), Catch::Contains("ground_truth") && Catch::Contains("[2, 3, 2]"));
  CHECK_THAT(render("r.h5", "a.avi", none), Catch::Contains(".avi") && Catch::Contains(".mp4"));
  CHECK_THAT(render("r.h5", "a.mp4", [](RenderOptions& o) { o.width = 201; }),
             Catch::Contains("even") && Catch::Contains("201x320"));
  CHECK_THAT(render("r.h5", "a.gif", [](RenderOptions& o) { o.trajectory = 5; }),
             Catch::Contains("trajectory 5") && Catch::Contains("1 trajectories"));
  CHECK_THAT(render("absent.h5", "a.gif", none), Catch::Contains("absent.h5") && Catch::Contains("no such file"));
  CHECK_THAT(render("r.h5", "a.png", [](RenderOptions& o) { o.frame = 3; }),
             Catch::Contains("frame") && Catch::Contains("0..2") && Catch::Contains("found 3"));
  CHECK_THAT(render("r.h5", "a.gif", [](RenderOptions& o) { o.frame = 1; }), Catch::Contains("frame") && Catch::Contains(".png"));
  CHECK_THAT(render("r.h5", "r.h5/a.gif", none), Catch::Contains("r.h5/a.gif") && Catch::Contains("cannot create the directory"));
  CHECK(dir.entries() == inputs);

  // The command: bad flags are usage errors (the message on stderr, exit code 2); data errors throw (main prints
  // them and exits 1).
  using dmcf::cli::cmd_render;
  const std::string r = dir / "r.h5";
  const auto usage_error = [](const std::vector<std::string>& args) {
    std::ostringstream err;
    std::streambuf* const cerr = std::cerr.rdbuf(err.rdbuf());
    const int code = cmd_render(args);
    std::cerr.rdbuf(cerr);
    CHECK(code == 2);
    return err.str();
  };
  CHECK_THAT(usage_error({"--rollout", r, "--every", "0"}),
             Catch::StartsWith("dmcf render: --every: expected an integer >= 1, got '0'\n"));
  CHECK_THAT(usage_error({"--rollout", r, "--size", "640"}),
             Catch::StartsWith("dmcf render: --size: expected WxH (e.g. 640x320), got '640'\n"));
  CHECK_THAT(error_of([&] { cmd_render({"--rollout", r, "--out", dir / "x.webm"}); }), Catch::Contains(".webm"));
  CHECK(cmd_render({"--rollout", r, "--colour", "red"}) == 2);
  CHECK(cmd_render({"--out", dir / "x.gif"}) == 2);
  CHECK(dir.entries() == inputs);
  CHECK(cmd_render({"--rollout", r, "--size", "200x100"}) == 0);  // default output: r.gif beside r.h5
  CHECK(fs::exists(dir / "r.gif"));
}
