#pragma once
/// Drawing PNG images with cairo: the pieces that the line plots (io/xy_plot)
/// and the damage maps (analysis/damage_maps) share, so that every image of a
/// run has one typeface, one set of type sizes and one rule for ticks. Image
/// surfaces and contexts that free themselves, text placed by its centre line,
/// tick steps and labels, and the PNG encoded and written atomically.
#include <cairo.h>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace lamina::canvas {

struct SurfaceDeleter {
  void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};
struct ContextDeleter {
  void operator()(cairo_t* c) const { cairo_destroy(c); }
};
using Surface = std::unique_ptr<cairo_surface_t, SurfaceDeleter>;
using Context = std::unique_ptr<cairo_t, ContextDeleter>;

/// An sRGB colour.
struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
};
inline constexpr Rgb black{0, 0, 0};

void set_colour(cairo_t* cr, Rgb c);

inline constexpr const char* font_family = "DejaVu Sans";
inline constexpr double title_size = 15.0;  ///< px, titles (bold)
inline constexpr double text_size = 12.0;   ///< px, axis labels, legends
inline constexpr double small_size = 11.0;  ///< px, tick labels, captions
inline constexpr int text_pad = 16;         ///< px from an image's left edge to its text

enum class Anchor { left, centre, right };

void select_font(cairo_t* cr, double size, bool bold);

/// The advance of `text` at this size.
double text_width(cairo_t* cr, const std::string& text, double size, bool bold = false);

/// Text whose capital letters are centred on `middle` (DejaVu's cap height is
/// 0.73 em), so callers place rows by their centre line.
void put_text(cairo_t* cr, double x, double middle, const std::string& text, double size,
              Anchor anchor, Rgb colour = black, bool bold = false);

/// Text rotated to read bottom-up, centred on (x, y): the vertical axis label.
void put_vertical_text(cairo_t* cr, double x, double y, const std::string& text, double size);

/// The smallest of 1, 2, 5 x 10^k that is at least `at_least`.
double nice_step(double at_least);

/// The multiples of `step` in [lo, hi], counted in integers so that no
/// rounding error piles up along an axis.
std::vector<double> ticks(double lo, double hi, double step);

/// A tick label with as many decimals as the step needs, never "-0".
std::string tick_label(double value, double step);

/// A new RGB24 image, not yet painted; IoError if cairo cannot make it.
Surface new_surface(int width, int height);

/// Encode `surface` as PNG and write it to `path` atomically; IoError on failure.
void write_png(cairo_surface_t* surface, const std::filesystem::path& path);

}  // namespace lamina::canvas
