// render_rollout: reads the trajectory twice, frame by frame (bounds and colour scale, then drawing), so memory
// stays at a few frames whatever the rollout's length.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <stdexcept>
#include <unordered_map>

#include "output/progress.h"
#include "output/output.h"
#include "render/canvas.h"
#include "render/animation_writer.h"
#include "render/render.h"
#include "data/rollout_file.h"

namespace dmcf::render {

namespace {

using data::RolloutFile;
using Source = RolloutFile::Source;
constexpr double kMargin = 0.04;  // of the larger extent, on every side
constexpr int kColourBins = 256;  // fluid particles are filled in batches of one colour

struct Bounds {
  double lo[2] = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  double hi[2] = {-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  void add(const std::vector<float>& pts, int dim) {
    for (std::size_t i = 0; i + std::size_t(dim) <= pts.size(); i += std::size_t(dim)) {
      const double x = pts[i], y = pts[i + 1];
      if (!std::isfinite(x) || !std::isfinite(y)) continue;
      lo[0] = std::min(lo[0], x), hi[0] = std::max(hi[0], x);
      lo[1] = std::min(lo[1], y), hi[1] = std::max(hi[1], y);
    }
  }
  bool empty() const { return !(lo[0] <= hi[0]); }
};

// The last two frames read of one source: drawing frame t needs t and t - 1, and with --every 1 the next
// frame's t - 1 is this frame's t.
class FrameCache {
 public:
  FrameCache(const RolloutFile& file, Source source) : file_(file), source_(source) {}
  // A returned frame stays valid until two other frames have been asked for (least recently used goes).
  const std::vector<float>& get(std::size_t t) {
    for (int i = 0; i < 2; ++i)
      if (t_[i] == t) return x_[last_ = i];
    last_ ^= 1;
    t_[last_] = t;
    file_.read_frame(source_, t, x_[last_]);
    return x_[last_];
  }

 private:
  const RolloutFile& file_;
  Source source_;
  std::size_t t_[2] = {std::size_t(-1), std::size_t(-1)};
  std::vector<float> x_[2];
  int last_ = 1;
};

bool finite_point(const float* p, int dim) {
  for (int d = 0; d < dim; ++d)
    if (!std::isfinite(p[d])) return false;
  return true;
}

// |x_t - x_{t-1}| / dt per particle (frame 0: frame 1's displacement; one frame: zero). NaN where undefined.
void speeds_at(FrameCache& frames, const RolloutFile& file, std::size_t t, std::vector<double>& out) {
  const std::size_t n = file.particles();
  const int dim = file.dim();
  out.assign(n, 0.0);
  if (file.frames() < 2) return;
  const std::size_t t1 = t == 0 ? 1 : t;
  const std::vector<float>& prev = frames.get(t1 - 1);
  const std::vector<float>& cur = frames.get(t1);
  for (std::size_t i = 0; i < n; ++i) {
    double s2 = 0;
    for (int d = 0; d < dim; ++d) {
      const double dx = double(cur[i * dim + d]) - double(prev[i * dim + d]);
      s2 += dx * dx;
    }
    out[i] = std::sqrt(s2) / file.dt();
  }
}

// Half the median nearest-neighbour distance of the fluid particles of `x` (a uniform grid, a sample of at most
// 2000 queries); 0 when it cannot be estimated.
double estimate_radius(const std::vector<float>& x, int dim, const std::vector<std::uint8_t>& fluid) {
  std::vector<std::size_t> idx;
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (std::size_t i = 0; i < fluid.size(); ++i) {
    if (!fluid[i] || !finite_point(&x[i * dim], dim)) continue;
    idx.push_back(i);
    for (int d = 0; d < dim; ++d) lo[d] = std::min(lo[d], double(x[i * dim + d])), hi[d] = std::max(hi[d], double(x[i * dim + d]));
  }
  if (idx.size() < 2) return 0;
  double volume = 1;
  int extent_dims = 0;
  for (int d = 0; d < dim; ++d)
    if (hi[d] > lo[d]) volume *= hi[d] - lo[d], ++extent_dims;
  if (extent_dims == 0) return 0;
  const double cell = std::pow(volume / double(idx.size()), 1.0 / extent_dims);
  auto key = [&](const int* c) { return (std::int64_t(c[0]) * 73856093) ^ (std::int64_t(c[1]) * 19349663) ^ (std::int64_t(c[2]) * 83492791); };
  auto cell_of = [&](std::size_t i, int* c) {
    for (int d = 0; d < 3; ++d) c[d] = d < dim ? int(std::floor((x[i * dim + d] - lo[d]) / cell)) : 0;
  };
  std::unordered_map<std::int64_t, std::vector<std::size_t>> grid;
  for (std::size_t i : idx) {
    int c[3];
    cell_of(i, c);
    grid[key(c)].push_back(i);
  }
  std::vector<double> nearest;
  const std::size_t step = std::max<std::size_t>(1, idx.size() / 2000);
  for (std::size_t q = 0; q < idx.size(); q += step) {
    const std::size_t i = idx[q];
    int c[3];
    cell_of(i, c);
    double best = std::numeric_limits<double>::infinity();
    const int rz = dim == 3 ? 1 : 0;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -rz; dz <= rz; ++dz) {
          const int n[3] = {c[0] + dx, c[1] + dy, c[2] + dz};
          const auto it = grid.find(key(n));
          if (it == grid.end()) continue;
          for (std::size_t j : it->second) {
            if (j == i) continue;
            double d2 = 0;
            for (int d = 0; d < dim; ++d) d2 += std::pow(double(x[i * dim + d]) - double(x[j * dim + d]), 2);
            if (d2 > 0) best = std::min(best, d2);
          }
        }
    if (std::isfinite(best)) nearest.push_back(std::sqrt(best));
  }
  if (nearest.empty()) return 0;
  std::nth_element(nearest.begin(), nearest.begin() + nearest.size() / 2, nearest.end());
  return 0.5 * nearest[nearest.size() / 2];
}

struct Style {
  double font = 12;  // px
  int top = 0, bottom = 0, colour_bar = 0;
};

Style style_for(int width, int height) {
  Style s;
  s.font = std::clamp(height / 24.0, 9.0, 28.0);
  s.top = int(std::lround(1.8 * s.font));
  s.bottom = int(std::lround(1.8 * s.font));
  s.colour_bar = std::min(int(std::lround(5.0 * s.font)), width / 4);
  return s;
}

Layout make_layout(int width, int height, int panels, const Bounds& b, const Style& s) {
  Layout L;
  L.panels = panels;
  const double pad = std::round(0.4 * s.font);
  const double panel_w = double(width - s.colour_bar) / panels;
  for (int p = 0; p < panels; ++p)
    L.plot[std::size_t(p)] = {p * panel_w + pad, double(s.top), (p + 1) * panel_w - pad, double(height - s.bottom)};
  const double ex = b.hi[0] - b.lo[0], ey = b.hi[1] - b.lo[1];
  const double extent = std::max({ex, ey, 1e-9});
  const double w = ex + 2 * kMargin * extent, h = ey + 2 * kMargin * extent;
  const auto& r = L.plot[0];
  L.scale = std::min((r[2] - r[0]) / std::max(w, 1e-9), (r[3] - r[1]) / std::max(h, 1e-9));
  L.world_x = 0.5 * (b.lo[0] + b.hi[0]);
  L.world_y = 0.5 * (b.lo[1] + b.hi[1]);
  return L;
}

struct Scene {
  const RolloutFile& file;
  const Layout& layout;
  const Style& style;
  double speed_max, radius_px;
};

void add_circle(cairo_t* cr, const Layout& L, int panel, const float* p, double r) {
  const auto px = L.to_pixel(panel, p[0], p[1]);
  cairo_new_sub_path(cr);
  cairo_arc(cr, px[0], px[1], r, 0, 2 * M_PI);
}

int colour_bin(double speed, double speed_max) {
  const double f = std::isfinite(speed) ? std::clamp(speed / speed_max, 0.0, 1.0) : 1.0;
  return int(std::lround(f * (kColourBins - 1)));
}

void draw_particles(cairo_t* cr, const Scene& sc, int panel, const std::vector<float>& x,
                    const std::vector<double>& speed) {
  const int dim = sc.file.dim();
  const auto& fluid = sc.file.fluid();
  const auto& bnd = sc.file.boundary();
  const double r = sc.radius_px;
  // Coarser arc flattening than the 0.1 px default: invisible on particle-sized discs, ~30% faster.
  cairo_set_tolerance(cr, 0.3);

  // Boundary behind everything; in 3D as small dots so that the front wall does not cover the fluid.
  const double rb = dim == 3 ? std::max(0.7, r / 3) : r;
  for (std::size_t i = 0; i + std::size_t(dim) <= bnd.size(); i += std::size_t(dim))
    if (finite_point(&bnd[i], dim)) add_circle(cr, sc.layout, panel, &bnd[i], rb);
  set_colour(cr, kBoundaryGrey);
  cairo_fill(cr);

  const std::size_t n = fluid.size();
  if (dim == 3) {
    std::vector<std::size_t> order;
    for (std::size_t i = 0; i < n; ++i)
      if (finite_point(&x[i * 3], 3)) order.push_back(i);
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return x[a * 3 + 2] < x[b * 3 + 2]; });
    for (std::size_t i : order) {
      add_circle(cr, sc.layout, panel, &x[i * 3], r);
      set_colour(cr, fluid[i] ? speed_colour(colour_bin(speed[i], sc.speed_max) / double(kColourBins - 1))
                              : kKinematicGrey);
      cairo_fill(cr);
    }
    return;
  }
  for (std::size_t i = 0; i < n; ++i)
    if (!fluid[i] && finite_point(&x[i * 2], 2)) add_circle(cr, sc.layout, panel, &x[i * 2], r);
  set_colour(cr, kKinematicGrey);
  cairo_fill(cr);
  std::vector<std::vector<std::size_t>> bins(kColourBins);
  for (std::size_t i = 0; i < n; ++i)
    if (fluid[i] && finite_point(&x[i * 2], 2)) bins[std::size_t(colour_bin(speed[i], sc.speed_max))].push_back(i);
  for (int b = 0; b < kColourBins; ++b) {
    if (bins[std::size_t(b)].empty()) continue;
    for (std::size_t i : bins[std::size_t(b)]) add_circle(cr, sc.layout, panel, &x[i * 2], r);
    set_colour(cr, speed_colour(b / double(kColourBins - 1)));
    cairo_fill(cr);
  }
}

void draw_colour_bar(cairo_t* cr, const Scene& sc, int width, int height) {
  const Style& s = sc.style;
  const double x0 = width - s.colour_bar + 0.5 * s.font, bw = 0.8 * s.font;
  const double y0 = s.top + 0.5 * s.font, y1 = height - s.bottom - 0.5 * s.font;
  const int steps = 64;
  for (int i = 0; i < steps; ++i) {
    const double a = y1 - (y1 - y0) * (i + 1) / steps, b = y1 - (y1 - y0) * i / steps;
    cairo_rectangle(cr, x0, a, bw, b - a + 0.5);
    set_colour(cr, speed_colour((i + 0.5) / steps));
    cairo_fill(cr);
  }
  cairo_set_source_rgb(cr, 0, 0, 0);
  const double fs = 0.85 * s.font;
  draw_text(cr, x0 + bw + 0.3 * s.font, y0, format_number(sc.speed_max), fs, 0, 0.5);
  draw_text(cr, x0 + bw + 0.3 * s.font, y1, "0", fs, 0, 0.5);
  draw_text(cr, x0 + 0.5 * bw, s.top - 0.3 * s.font, "speed", fs, 0.5, 1);
}

void draw_frame(cairo_t* cr, const Scene& sc, int width, int height, std::size_t t,
                const std::vector<const std::vector<float>*>& frames, const std::vector<const std::vector<double>*>& speeds) {
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  static const char* const kTitles[2] = {"prediction", "ground truth"};
  for (int p = 0; p < sc.layout.panels; ++p) {
    const auto& r = sc.layout.plot[std::size_t(p)];
    cairo_rectangle(cr, r[0] + 0.5, r[1] + 0.5, r[2] - r[0] - 1, r[3] - r[1] - 1);
    cairo_set_source_rgb(cr, 0.8, 0.8, 0.8);
    cairo_set_line_width(cr, 1);
    cairo_stroke(cr);
    cairo_save(cr);
    cairo_rectangle(cr, r[0], r[1], r[2] - r[0], r[3] - r[1]);
    cairo_clip(cr);
    draw_particles(cr, sc, p, *frames[std::size_t(p)], *speeds[std::size_t(p)]);
    cairo_restore(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    draw_text(cr, 0.5 * (r[0] + r[2]), 0.5 * sc.style.top, kTitles[p], sc.style.font, 0.5, 0.5);
  }
  draw_colour_bar(cr, sc, width, height);
  char text[256];
  std::snprintf(text, sizeof text, "frame %zu / %zu    t = %.3f s%s%s", t, sc.file.frames() - 1, t * sc.file.dt(),
                sc.file.model().empty() ? "" : "    model: ", sc.file.model().c_str());
  cairo_set_source_rgb(cr, 0, 0, 0);
  draw_text(cr, sc.layout.plot[0][0], height - 0.5 * sc.style.bottom, text, 0.9 * sc.style.font, 0, 0.5);
}

void check_options(const RenderOptions& o) {
  const std::string ext = extension_of(o.out_path);
  if (ext != ".gif" && ext != ".mp4" && ext != ".png")
    throw std::runtime_error("output '" + o.out_path + "': expected a .gif, .mp4 or .png file name, found extension '" +
                             ext + "'");
  if (o.width < 64 || o.height < 48 || o.width > 8192 || o.height > 8192)
    throw std::runtime_error("size: expected 64..8192 x 48..8192 pixels, found " + std::to_string(o.width) + "x" +
                             std::to_string(o.height));
  if (ext == ".mp4" && (o.width % 2 || o.height % 2))
    throw std::runtime_error("size: an MP4 needs an even width and height, found " + std::to_string(o.width) + "x" +
                             std::to_string(o.height));
  if (ext != ".png" && o.frame != -1)
    throw std::runtime_error("frame: one frame is drawn only into a .png, found output '" + o.out_path + "'");
  if (o.every < 1) throw std::runtime_error("every: expected >= 1, found " + std::to_string(o.every));
  if (o.max_frames < 1) throw std::runtime_error("max-frames: expected >= 1, found " + std::to_string(o.max_frames));
  if (!(o.fps >= 0) || !std::isfinite(o.fps)) throw std::runtime_error("fps: expected a positive number");
  if (!(o.speed_max >= 0) || !std::isfinite(o.speed_max)) throw std::runtime_error("speed-max: expected >= 0");
  if (!(o.radius >= 0) || !std::isfinite(o.radius)) throw std::runtime_error("radius: expected >= 0");
}

}  // namespace

std::array<double, 2> Layout::to_pixel(int panel, double x, double y) const {
  const auto& r = plot[std::size_t(panel)];
  return {0.5 * (r[0] + r[2]) + (x - world_x) * scale, 0.5 * (r[1] + r[3]) - (y - world_y) * scale};
}

std::vector<std::size_t> select_frames(std::size_t frames, int every, int max_frames) {
  if (frames == 0) return {};
  if (max_frames <= 1) return {frames - 1};
  const std::size_t last = frames - 1, cap = std::size_t(max_frames - 1);
  const std::size_t stride = std::max<std::size_t>(std::size_t(std::max(every, 1)), (last + cap - 1) / cap);
  std::vector<std::size_t> out;
  for (std::size_t t = 0; t <= last; t += stride) out.push_back(t);
  if (out.back() != last) out.push_back(last);
  return out;
}

RenderResult render_rollout(const RenderOptions& o) {
  check_options(o);
  const std::string format = extension_of(o.out_path);
  const bool animation = format != ".png";
  const RolloutFile file(o.rollout_path, o.trajectory);
  const std::size_t T = file.frames();
  const int dim = file.dim();

  RenderResult result;
  if (animation) {
    result.frames = select_frames(T, o.every, o.max_frames);
  } else {
    if (o.frame >= long(T) || o.frame < -1)
      throw std::runtime_error("frame: expected 0.." + std::to_string(T - 1) + " (the trajectory has " +
                               std::to_string(T) + " frames), found " + std::to_string(o.frame));
    result.frames = {o.frame < 0 ? T - 1 : std::size_t(o.frame)};
  }

  std::vector<Source> sources = {Source::prediction};
  if (file.has_ground_truth()) sources.push_back(Source::ground_truth);
  // The ground truth when there is one, else the prediction: it sets the view and the colour scale.
  const Source reference = sources.back();

  // Pass 1: bounds over the walls and every reference frame, so that particles a model throws out of the
  // scene leave the view instead of shrinking it; and the colour scale over the drawn frames.
  Bounds bounds;
  bounds.add(file.boundary(), dim);
  std::vector<char> drawn(T, 0);
  for (std::size_t t : result.frames) drawn[t] = 1;
  double speed_max = 0;
  std::vector<double> speed;
  FrameCache frames(file, reference);
  for (std::size_t t = 0; t < T; ++t) {
    bounds.add(frames.get(t), dim);
    if (!drawn[t]) continue;
    speeds_at(frames, file, t, speed);
    for (std::size_t i = 0; i < speed.size(); ++i)
      if (file.fluid()[i] && std::isfinite(speed[i])) speed_max = std::max(speed_max, speed[i]);
  }
  if (bounds.empty()) bounds.add(std::vector<float>(std::size_t(dim), 0.f), dim);
  result.speed_max = o.speed_max > 0 ? o.speed_max : speed_max > 0 ? speed_max : 1.0;

  const Style style = style_for(o.width, o.height);
  result.layout = make_layout(o.width, o.height, int(sources.size()), bounds, style);
  const auto& plot = result.layout.plot[0];
  double radius = o.radius;
  if (radius == 0) {
    FrameCache first(file, Source::prediction);
    radius = estimate_radius(first.get(0), dim, file.fluid());
  }
  result.radius_px = std::clamp(radius * result.layout.scale, 1.0, 0.05 * std::min(plot[2] - plot[0], plot[3] - plot[1]));

  // Pass 2: draw.
  const Scene scene{file, result.layout, style, result.speed_max, result.radius_px};
  Canvas canvas(o.width, o.height);
  output::write_file(o.out_path, [&](const std::filesystem::path& tmp) {
    std::unique_ptr<AnimationWriter> writer;
    if (animation) {
      const auto& f = result.frames;
      const double stride = f.size() > 1 ? double(f.back() - f.front()) / double(f.size() - 1) : 1.0;
      const double fps = std::clamp(o.fps > 0 ? o.fps : 1.0 / (file.dt() * stride), 1.0, 50.0);
      writer = open_animation(format, tmp.string(), o.width, o.height, fps);
    }
    std::vector<FrameCache> caches;
    for (Source s : sources) caches.emplace_back(file, s);
    std::vector<std::vector<double>> panel_speeds(sources.size());
    std::vector<const std::vector<float>*> frame_ptrs(sources.size());
    std::vector<const std::vector<double>*> speed_ptrs(sources.size());
    output::Progress progress(o.progress && output::Progress::stderr_is_terminal(), output::Progress::Unit::items, "frames");
    for (std::size_t k = 0; k < result.frames.size(); ++k) {
      const std::size_t t = result.frames[k];
      for (std::size_t p = 0; p < sources.size(); ++p) {
        speeds_at(caches[p], file, t, panel_speeds[p]);
        frame_ptrs[p] = &caches[p].get(t);
        speed_ptrs[p] = &panel_speeds[p];
      }
      draw_frame(canvas.cr.get(), scene, o.width, o.height, t, frame_ptrs, speed_ptrs);
      if (writer) {
        cairo_surface_flush(canvas.surface.get());
        writer->add_frame(cairo_image_surface_get_data(canvas.surface.get()),
                          cairo_image_surface_get_stride(canvas.surface.get()));
      }
      progress.update("render", k + 1, result.frames.size());
    }
    progress.finish();
    if (writer) writer->close();
    else write_png(canvas, tmp.string(), o.out_path);
  });
  return result;
}

}  // namespace dmcf::render
