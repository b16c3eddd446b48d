// Small cairo helpers shared by the rollout frames and the metric plots.
#pragma once

#include <cairo.h>

#include <memory>
#include <string>
#include <vector>

#include "render/render.h"

namespace dmcf::render {

struct SurfaceDeleter {
  void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};
struct ContextDeleter {
  void operator()(cairo_t* c) const { cairo_destroy(c); }
};
using Surface = std::unique_ptr<cairo_surface_t, SurfaceDeleter>;
using Context = std::unique_ptr<cairo_t, ContextDeleter>;

// An opaque RGB image surface with a context that draws text in DejaVu Sans, grey-antialiased (no colour
// fringes, which a fixed GIF palette could not hold).
struct Canvas {
  Canvas(int width, int height);
  Surface surface;
  Context cr;
};

inline void set_colour(cairo_t* cr, const Rgb& c) { cairo_set_source_rgb(cr, c.r, c.g, c.b); }

// Draws `text` with its anchor at (x, y): ax = 0 left, 0.5 centre, 1 right; ay the same from top to bottom.
void draw_text(cairo_t* cr, double x, double y, const std::string& text, double font_px, double ax, double ay);

// "%.3g" without a trailing exponent's leading zeros ("1e-05" -> "1e-5").
std::string format_number(double v);

// Writes the canvas as PNG to `file`; throws naming `output`, the file the caller writes.
void write_png(const Canvas& canvas, const std::string& file, const std::string& output);

// The lower-case extension with its dot ("" when none).
std::string extension_of(const std::string& path);

}  // namespace dmcf::render
