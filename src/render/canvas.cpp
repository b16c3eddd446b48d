#include "render/canvas.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

namespace dmcf::render {

Canvas::Canvas(int width, int height)
    : surface(cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height)), cr(cairo_create(surface.get())) {
  if (cairo_surface_status(surface.get()) != CAIRO_STATUS_SUCCESS || cairo_status(cr.get()) != CAIRO_STATUS_SUCCESS)
    throw std::runtime_error("cannot create a " + std::to_string(width) + "x" + std::to_string(height) + " image");
  cairo_select_font_face(cr.get(), "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_font_options_t* fo = cairo_font_options_create();
  cairo_font_options_set_antialias(fo, CAIRO_ANTIALIAS_GRAY);
  cairo_font_options_set_hint_style(fo, CAIRO_HINT_STYLE_SLIGHT);
  cairo_set_font_options(cr.get(), fo);
  cairo_font_options_destroy(fo);
  cairo_set_source_rgb(cr.get(), 1, 1, 1);
  cairo_paint(cr.get());
}

void draw_text(cairo_t* cr, double x, double y, const std::string& text, double font_px, double ax, double ay) {
  cairo_set_font_size(cr, font_px);
  cairo_text_extents_t te;
  cairo_text_extents(cr, text.c_str(), &te);
  cairo_font_extents_t fe;
  cairo_font_extents(cr, &fe);
  // Vertical placement by the font's ascent/descent, so labels of one row share a baseline.
  const double h = fe.ascent + fe.descent;
  cairo_move_to(cr, x - ax * te.x_advance, y - ay * h + fe.ascent);
  cairo_show_text(cr, text.c_str());
}

std::string format_number(double v) {
  char s[32];
  std::snprintf(s, sizeof s, "%.3g", v);
  std::string out = s;
  const auto e = out.find('e');
  if (e != std::string::npos) {
    std::size_t i = e + 1;
    if (i < out.size() && (out[i] == '+' || out[i] == '-')) {
      if (out[i] == '+') out.erase(i, 1);
      else ++i;
    }
    while (i + 1 < out.size() && out[i] == '0') out.erase(i, 1);
  }
  return out;
}

void write_png(const Canvas& canvas, const std::string& file, const std::string& output) {
  cairo_surface_flush(canvas.surface.get());
  const cairo_status_t st = cairo_surface_write_to_png(canvas.surface.get(), file.c_str());
  if (st != CAIRO_STATUS_SUCCESS)
    throw std::runtime_error("output '" + output + "': cannot write PNG: " + cairo_status_to_string(st));
}

std::string extension_of(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext;
}

}  // namespace dmcf::render
