#include "lamina/io/xy_plot.hpp"

#include <cairo.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "lamina/core/error.hpp"
#include "lamina/io/atomic_file.hpp"

namespace lamina {
namespace {

// A "nice" tick step (1, 2 or 5 x 10^n) for about `count` ticks over `span`.
double tick_step(double span, int count) {
  const double raw = span / count;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  for (double f : {1.0, 2.0, 5.0, 10.0})
    if (raw <= f * magnitude) return f * magnitude;
  return 10.0 * magnitude;
}

cairo_status_t append_png(void* closure, const unsigned char* data, unsigned int length) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

// Colour-blind-safe palette (Okabe & Ito 2008).
constexpr double palette[][3] = {{0.0, 0.447, 0.698}, {0.835, 0.369, 0.0}, {0.0, 0.620, 0.451},
                                 {0.800, 0.475, 0.655}, {0.337, 0.706, 0.914}, {0.902, 0.624, 0.0}};

}  // namespace

void write_xy_plot(const XyPlot& plot, const std::filesystem::path& png) {
  const int width = 900, height = 560;
  const double left = 90, right = 30, top = 50, bottom = 70;
  double x0 = std::numeric_limits<double>::max(), x1 = -x0, y0 = x0, y1 = -x0;
  for (const auto& s : plot.series)
    for (std::size_t k = 0; k < s.x.size() && k < s.y.size(); ++k) {
      if (!std::isfinite(s.x[k]) || !std::isfinite(s.y[k])) continue;
      x0 = std::min(x0, s.x[k]);
      x1 = std::max(x1, s.x[k]);
      y0 = std::min(y0, s.y[k]);
      y1 = std::max(y1, s.y[k]);
    }
  if (x0 > x1) { x0 = 0; x1 = 1; y0 = 0; y1 = 1; }
  if (x1 - x0 <= 0) { x0 -= 1; x1 += 1; }
  y0 = std::min(y0, 0.0);  // quantities here start from zero
  if (y1 - y0 <= 0) y1 = y0 + 1;
  const double xs = tick_step(x1 - x0, 6), ys = tick_step(y1 - y0, 6);
  x0 = std::floor(x0 / xs) * xs;
  x1 = std::ceil(x1 / xs) * xs;
  y0 = std::floor(y0 / ys) * ys;
  y1 = std::ceil(y1 / ys) * ys;
  const double pw = width - left - right, ph = height - top - bottom;
  auto px = [&](double x) { return left + (x - x0) / (x1 - x0) * pw; };
  auto py = [&](double y) { return top + ph - (y - y0) / (y1 - y0) * ph; };

  cairo_surface_t* surface = cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height);
  cairo_t* cr = cairo_create(surface);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);

  // Grid, ticks and their labels.
  cairo_set_font_size(cr, 13);
  cairo_text_extents_t ext;
  for (double x = x0; x <= x1 + 1e-9 * xs; x += xs) {
    cairo_set_source_rgb(cr, 0.9, 0.9, 0.9);
    cairo_move_to(cr, px(x), top);
    cairo_line_to(cr, px(x), top + ph);
    cairo_stroke(cr);
    const std::string t = fmt::format("{:g}", x);
    cairo_text_extents(cr, t.c_str(), &ext);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_move_to(cr, px(x) - ext.width / 2, top + ph + 20);
    cairo_show_text(cr, t.c_str());
  }
  for (double y = y0; y <= y1 + 1e-9 * ys; y += ys) {
    cairo_set_source_rgb(cr, 0.9, 0.9, 0.9);
    cairo_move_to(cr, left, py(y));
    cairo_line_to(cr, left + pw, py(y));
    cairo_stroke(cr);
    const std::string t = fmt::format("{:g}", std::abs(y) < 1e-12 * ys ? 0.0 : y);
    cairo_text_extents(cr, t.c_str(), &ext);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_move_to(cr, left - 8 - ext.width, py(y) + ext.height / 2);
    cairo_show_text(cr, t.c_str());
  }
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 1.5);
  cairo_rectangle(cr, left, top, pw, ph);
  cairo_stroke(cr);

  // Axis labels and title.
  cairo_set_font_size(cr, 15);
  cairo_text_extents(cr, plot.x_label.c_str(), &ext);
  cairo_move_to(cr, left + pw / 2 - ext.width / 2, height - 22);
  cairo_show_text(cr, plot.x_label.c_str());
  cairo_save(cr);
  cairo_text_extents(cr, plot.y_label.c_str(), &ext);
  cairo_move_to(cr, 28, top + ph / 2 + ext.width / 2);
  cairo_rotate(cr, -M_PI / 2);
  cairo_show_text(cr, plot.y_label.c_str());
  cairo_restore(cr);
  cairo_set_font_size(cr, 17);
  cairo_text_extents(cr, plot.title.c_str(), &ext);
  cairo_move_to(cr, left + pw / 2 - ext.width / 2, 30);
  cairo_show_text(cr, plot.title.c_str());

  // Series: lines with a marker at each point, and the legend.
  cairo_set_font_size(cr, 13);
  for (std::size_t k = 0; k < plot.series.size(); ++k) {
    const auto& s = plot.series[k];
    const auto& c = palette[k % 6];
    cairo_set_source_rgb(cr, c[0], c[1], c[2]);
    cairo_set_line_width(cr, 2.5);
    bool started = false;
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.y[i])) continue;
      if (!started) cairo_move_to(cr, px(s.x[i]), py(s.y[i]));
      else cairo_line_to(cr, px(s.x[i]), py(s.y[i]));
      started = true;
    }
    cairo_stroke(cr);
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.y[i])) continue;
      cairo_arc(cr, px(s.x[i]), py(s.y[i]), 4.5, 0, 2 * M_PI);
      cairo_fill(cr);
    }
    const double ly = top + 20 + 20 * static_cast<double>(k);
    cairo_rectangle(cr, left + 15, ly - 9, 22, 10);
    cairo_fill(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_move_to(cr, left + 44, ly);
    cairo_show_text(cr, s.label.c_str());
  }

  std::string bytes;
  const cairo_status_t status = cairo_surface_write_to_png_stream(surface, append_png, &bytes);
  cairo_destroy(cr);
  cairo_surface_destroy(surface);
  if (status != CAIRO_STATUS_SUCCESS)
    throw IoError(fmt::format("{}: cannot encode the plot: {}", png.string(),
                              cairo_status_to_string(status)));
  write_file_atomically(png, bytes);
}

}  // namespace lamina
