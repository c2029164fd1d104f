#include "lamina/io/canvas.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "lamina/core/error.hpp"
#include "lamina/io/atomic_file.hpp"

namespace lamina::canvas {
namespace {

cairo_status_t append_bytes(void* closure, const unsigned char* data, unsigned int length) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

}  // namespace

void set_colour(cairo_t* cr, Rgb c) {
  cairo_set_source_rgb(cr, c.r / 255.0, c.g / 255.0, c.b / 255.0);
}

// --- text --------------------------------------------------------------------

void select_font(cairo_t* cr, double size, bool bold) {
  cairo_select_font_face(cr, font_family, CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
}

double text_width(cairo_t* cr, const std::string& text, double size, bool bold) {
  select_font(cr, size, bold);
  cairo_text_extents_t e;
  cairo_text_extents(cr, text.c_str(), &e);
  return e.x_advance;
}

void put_text(cairo_t* cr, double x, double middle, const std::string& text, double size,
              Anchor anchor, Rgb colour, bool bold) {
  const double w = text_width(cr, text, size, bold);
  const double left = anchor == Anchor::left ? x : anchor == Anchor::centre ? x - 0.5 * w : x - w;
  set_colour(cr, colour);
  cairo_move_to(cr, left, middle + 0.365 * size);
  cairo_show_text(cr, text.c_str());
}

void put_vertical_text(cairo_t* cr, double x, double y, const std::string& text, double size) {
  cairo_save(cr);
  cairo_translate(cr, x, y);
  cairo_rotate(cr, -0.5 * std::numbers::pi);
  put_text(cr, 0.0, 0.0, text, size, Anchor::centre);
  cairo_restore(cr);
}

// --- numbers -----------------------------------------------------------------

double nice_step(double at_least) {
  if (!(at_least > 0.0) || !std::isfinite(at_least)) return 1.0;
  const double decade = std::pow(10.0, std::floor(std::log10(at_least)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * decade >= at_least * (1.0 - 1e-9)) return m * decade;
  return 10.0 * decade;
}

std::vector<double> ticks(double lo, double hi, double step) {
  std::vector<double> out;
  const long first = std::lround(std::ceil(lo / step - 1e-9));
  const long last = std::lround(std::floor(hi / step + 1e-9));
  for (long k = first; k <= last; ++k) out.push_back(static_cast<double>(k) * step);
  return out;
}

std::string tick_label(double value, double step) {
  const int decimals = std::max(0, static_cast<int>(std::ceil(-std::log10(step) - 1e-9)));
  if (std::abs(value) < 0.5 * step) value = 0.0;
  return fmt::format("{:.{}f}", value, decimals);
}

// --- images ------------------------------------------------------------------

Surface new_surface(int width, int height) {
  Surface surface(cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height));
  if (cairo_surface_status(surface.get()) != CAIRO_STATUS_SUCCESS)
    throw IoError(fmt::format("cannot create a {} x {} image: {}", width, height,
                              cairo_status_to_string(cairo_surface_status(surface.get()))));
  return surface;
}

void write_png(cairo_surface_t* surface, const std::filesystem::path& path) {
  std::string bytes;
  const cairo_status_t status = cairo_surface_write_to_png_stream(surface, append_bytes, &bytes);
  if (status != CAIRO_STATUS_SUCCESS)
    throw IoError(fmt::format("{}: cannot encode the image: {}", path.string(),
                              cairo_status_to_string(status)));
  write_file_atomically(path, bytes);
}

}  // namespace lamina::canvas
