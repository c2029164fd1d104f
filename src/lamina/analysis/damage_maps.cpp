#include "lamina/analysis/damage_maps.hpp"

#include <cairo.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <tuple>
#include <utility>

#include "lamina/core/error.hpp"
#include "lamina/damage/chang_chang.hpp"
#include "lamina/io/atomic_file.hpp"
#include "lamina/io/canvas.hpp"
#include "lamina/io/csv_reader.hpp"
#include "lamina/io/xy_plot.hpp"
#include "lamina/particles/store.hpp"
#include "lamina/setup/model.hpp"

namespace lamina {
namespace {

namespace fs = std::filesystem;

using namespace canvas;

constexpr const auto& severity_order = damage_severity_order;

constexpr int max_image_width = 2400;    // px; wider plates get a smaller scale
constexpr double deformed_reach = 2e-3;  // m beyond the faces a deformed section may show

// Layout of a map, px.
constexpr int margin_left = 70;  // tick labels and the rotated axis label
constexpr int margin_right = 28;
constexpr int title_height = 56;  // title and caption lines
constexpr int below_plot = 44;    // tick labels and the axis label
constexpr int legend_row = 22;
constexpr int colour_bar_row = 40;
constexpr int scale_row = 30;
constexpr int bottom_pad = 6;
constexpr int min_width = 600;  // so that a thin section still has room for its legend

std::uint32_t to_pixel(MapColour c) {
  return 0xff000000u | (std::uint32_t{c.r} << 16) | (std::uint32_t{c.g} << 8) | std::uint32_t{c.b};
}

// Beside canvas::set_colour (canvas::Rgb), for the maps' palette.
using canvas::set_colour;
void set_colour(cairo_t* cr, MapColour c) {
  cairo_set_source_rgb(cr, c.r / 255.0, c.g / 255.0, c.b / 255.0);
}

constexpr Rgb caption_grey{0x50, 0x50, 0x50};

// --- numbers -----------------------------------------------------------------

// The 1, 2, 5 x 10^k value just below `value` (itself one of them).
double smaller_nice(double value) {
  const double mantissa = value / std::pow(10.0, std::floor(std::log10(value) + 1e-9));
  return value * (mantissa > 3.0 ? 0.4 : 0.5);
}

// --- views -------------------------------------------------------------------

enum class Selection { front, back, n_section, p_section, all, interface };

struct View {
  std::string name;     // file prefix
  std::string heading;  // after the title
  std::string caption;  // the second line: what is shown
  Selection selection;
  int horizontal;  // axis drawn left to right
  int vertical;    // axis drawn bottom to top
  bool shear;      // colour by shear share instead of by mode
  int interface;   // for Selection::interface
  bool section() const { return vertical == 2; }
};

struct Plate {
  double spacing = 0.0;
  int layers = 1;
  std::array<double, 3> size{};
};

Plate plate_of(const Model& model) {
  Plate p;
  p.spacing = model.setup.model.spacing;
  p.size = model.plate_size;
  if (!(p.spacing > 0.0) || !(p.size[0] > 0.0) || !(p.size[1] > 0.0) || !(p.size[2] > 0.0))
    throw std::invalid_argument("damage maps: the model has no plate (spacing or plate size is 0)");
  p.layers = std::max(1, static_cast<int>(std::lround(p.size[2] / p.spacing)));
  return p;
}

// The particle layer (0 top) of an initial position: layers sit at
// z_k = -(k + 0.5) dp (geometry/builders.hpp).
int layer_of(double z0, double spacing) {
  return static_cast<int>(std::lround(-z0 / spacing - 0.5));
}

std::string mm_on_map(double metres) { return fmt::format("{:.3g}", metres * 1e3); }

std::vector<View> views_of(const Model& model, const Plate& plate) {
  std::vector<View> v;
  v.push_back({"front", "front face",
               fmt::format("top particle layer (z = {} mm), seen from the impact side",
                           mm_on_map(-0.5 * plate.spacing)),
               Selection::front, 0, 1, false, -1});
  v.push_back({"back", "back face",
               fmt::format("bottom particle layer (z = {} mm), seen from the impact side "
                           "(x and y as on the front face)",
                           mm_on_map(-(plate.layers - 0.5) * plate.spacing)),
               Selection::back, 0, 1, false, -1});
  v.push_back({"n_section", "N-section (x = 0)",
               "particles within one spacing of the plane x = 0, normal to the 0-degree fibres",
               Selection::n_section, 1, 2, false, -1});
  v.push_back({"p_section", "P-section (y = 0)",
               "particles within one spacing of the plane y = 0, along the 0-degree fibres",
               Selection::p_section, 0, 2, false, -1});
  v.push_back({"projected", "damage projected through the thickness",
               "each column of particles coloured by the most severe mode found in it (Fig. 8a)",
               Selection::all, 0, 1, false, -1});
  if (model.laminate) {
    const auto& interfaces = model.laminate->interfaces;
    for (const auto& f : interfaces) {
      std::string which = fmt::format("interface {} of {}", f.index + 1, interfaces.size());
      if (interfaces.size() == 2) which = f.index == 0 ? "upper interface" : "lower interface";
      v.push_back({fmt::format("delamination_{}", f.index),
                   fmt::format("delamination at the {} {}", which, f.name),
                   fmt::format("interlayer particles of the {} interface (z = {} mm)", f.name,
                               mm_on_map(f.z_layer)),
                   Selection::interface, 0, 1, false, f.index});
    }
  }
  const std::string shear_caption =
      "damaged particles coloured by the shear part of their most severe mode's criterion "
      "(Eqs. 3-6) at its onset";
  v.push_back({"shear_n_section", "shear share, N-section (x = 0)", shear_caption,
               Selection::n_section, 1, 2, true, -1});
  v.push_back({"shear_p_section", "shear share, P-section (y = 0)", shear_caption,
               Selection::p_section, 0, 2, true, -1});
  return v;
}

bool near_plane(const Vec3& x0, int axis, double spacing) { return std::abs(x0[axis]) < spacing; }

bool selected(const ParticleStore& s, std::size_t i, const View& v, const Plate& plate,
              bool deformed) {
  const Vec3& x0 = s.initial_position[i];
  const double dp = plate.spacing;
  const auto plane_axis = [&] { return v.selection == Selection::n_section ? 0 : 1; };
  if (s.body[i] == 0)  // the projectile only where it can be seen beside the plate
    return deformed && v.section() && near_plane(x0, plane_axis(), dp);
  if (s.body[i] != 1) return false;
  switch (v.selection) {
    case Selection::front:
      return layer_of(x0.z, dp) == 0;
    case Selection::back:
      return layer_of(x0.z, dp) == plate.layers - 1;
    case Selection::n_section:
    case Selection::p_section:
      return near_plane(x0, plane_axis(), dp);
    case Selection::all:
      return true;
    case Selection::interface:
      return s.interface[i] == v.interface;
  }
  return false;
}

// An interface's map shows its delamination alone (Fig. 8b, c).
std::uint8_t shown_flags(const ParticleStore& s, std::size_t i, const View& v) {
  return v.selection == Selection::interface ? s.damage[i] & delamination : s.damage[i];
}

// Drawing order: later ranks paint over earlier ones, so that where images
// overlap (a projected column, two columns of a full model's section) the most
// severe mode shows.
constexpr int rank_count = 2 + damage_mode_count;
int rank_of(const ParticleStore& s, std::size_t i, const View& v) {
  if (s.body[i] == 0) return 0;
  const int mode = most_severe_mode(shown_flags(s, i, v));
  if (mode < 0) return 1;
  const auto at = std::find(severity_order.begin(), severity_order.end(), mode);
  return 1 + damage_mode_count - static_cast<int>(at - severity_order.begin());
}

MapColour colour_of(const ParticleStore& s, std::size_t i, const View& v) {
  if (s.body[i] == 0) return projectile_colour;
  const int mode = most_severe_mode(shown_flags(s, i, v));
  if (mode < 0) return intact_colour;
  if (!v.shear) return damage_mode_colour(mode);
  return shear_share_colour(s.shear_share[i][static_cast<std::size_t>(mode)]);
}

// --- legend ------------------------------------------------------------------

struct LegendItem {
  MapColour colour;
  std::string label;
};

std::vector<LegendItem> legend_items(const View& v, bool deformed) {
  std::vector<LegendItem> items;
  if (v.selection == Selection::interface) {
    items.push_back({intact_colour, "intact interlayer"});
    items.push_back({damage_mode_colour(4), damage_mode_label(4)});
    return items;
  }
  items.push_back({intact_colour, "intact"});
  if (!v.shear)
    for (int mode : severity_order)
      items.push_back({damage_mode_colour(mode), damage_mode_label(mode)});
  if (deformed && v.section()) items.push_back({projectile_colour, "projectile"});
  return items;
}

constexpr int swatch_px = 14;
constexpr int swatch_gap = 6;
constexpr int item_gap = 22;
constexpr int colour_bar_width = 240;

// Lays the legend out from row `top` in an image `width` wide; draws it when
// `draw`. Returns its height.
int legend(cairo_t* cr, const View& v, const std::vector<LegendItem>& items, int top, int width,
           bool draw) {
  int x = text_pad, row = 0;
  const std::string lead =
      v.shear || v.selection == Selection::interface ? "" : "most severe mode:";
  if (!lead.empty()) {
    if (draw) put_text(cr, x, top + 0.5 * legend_row, lead, text_size, Anchor::left);
    x += static_cast<int>(text_width(cr, lead, text_size)) + item_gap / 2;
  }
  for (const auto& item : items) {
    const int w = swatch_px + swatch_gap + static_cast<int>(text_width(cr, item.label, text_size));
    if (x + w > width - text_pad && x > text_pad) {
      ++row;
      x = text_pad;
    }
    const double middle = top + row * legend_row + 0.5 * legend_row;
    if (draw) {
      set_colour(cr, item.colour);
      cairo_rectangle(cr, x, middle - 0.5 * swatch_px, swatch_px, swatch_px);
      cairo_fill_preserve(cr);
      set_colour(cr, black);
      cairo_set_line_width(cr, 0.5);
      cairo_stroke(cr);
      put_text(cr, x + swatch_px + swatch_gap, middle, item.label, text_size, Anchor::left);
    }
    x += w + item_gap;
  }
  int height = (row + 1) * legend_row;
  if (!v.shear) return height;
  // The continuous scale of the shear maps, with its ticks below.
  const std::string label = "shear share of the criterion at onset:";
  const double middle = top + height + 0.5 * legend_row;
  if (draw) {
    put_text(cr, text_pad, middle, label, text_size, Anchor::left);
    const double left = text_pad + text_width(cr, label, text_size) + 10.0;
    for (int k = 0; k < colour_bar_width; ++k) {
      set_colour(cr, shear_share_colour((k + 0.5) / colour_bar_width));
      cairo_rectangle(cr, left + k, middle - 0.5 * swatch_px, 1.0, swatch_px);
      cairo_fill(cr);
    }
    set_colour(cr, black);
    cairo_set_line_width(cr, 1.0);
    cairo_rectangle(cr, left - 0.5, middle - 0.5 * swatch_px - 0.5, colour_bar_width + 1.0,
                    swatch_px + 1.0);
    cairo_stroke(cr);
    for (double t : {0.0, 0.25, 0.5, 0.75, 1.0}) {
      const double x_tick = left + t * colour_bar_width;
      cairo_move_to(cr, x_tick, middle + 0.5 * swatch_px);
      cairo_line_to(cr, x_tick, middle + 0.5 * swatch_px + 4.0);
      cairo_stroke(cr);
      put_text(cr, x_tick, middle + 0.5 * swatch_px + 11.0, tick_label(t, 0.25), small_size,
               Anchor::centre);
    }
    put_text(cr, left + colour_bar_width + 10.0, middle, "0: normal stresses only, 1: shear only",
             small_size, Anchor::left, caption_grey);
  }
  return height + colour_bar_row;
}

// --- frame -------------------------------------------------------------------

std::string title_of(const MapOptions& options, const View& v) {
  return options.title.empty() ? v.heading : options.title + " \u2014 " + v.heading;
}

std::string caption_of(const MapOptions& options, const View& v, const Model& model) {
  std::string c = v.caption;
  c += options.deformed ? "; current positions" : "; initial (undeformed) positions";
  if (!model.setup.planes.empty()) c += "; whole plate, mirrored from the model";
  return c;
}

MapFrame frame_of(const View& v, const Plate& plate, const Model& model, const ParticleStore& s,
                  const std::vector<std::uint32_t>& chosen, const MapOptions& options,
                  cairo_t* measure) {
  if (!(options.pixels_per_mm > 0.0) || !std::isfinite(options.pixels_per_mm))
    throw std::invalid_argument(
        fmt::format("damage maps: pixels_per_mm must be positive, not {}", options.pixels_per_mm));
  MapFrame f;
  f.horizontal_axis = v.horizontal;
  f.vertical_axis = v.vertical;
  const auto extent = [&](int axis) {
    if (axis < 2)
      return std::pair{-0.5 * plate.size[static_cast<std::size_t>(axis)],
                       0.5 * plate.size[static_cast<std::size_t>(axis)]};
    return std::pair{-plate.size[2], 0.0};
  };
  std::tie(f.horizontal_min, f.horizontal_max) = extent(v.horizontal);
  std::tie(f.vertical_min, f.vertical_max) = extent(v.vertical);
  if (options.deformed && v.section()) {
    // Room for a crater's ejecta and the projectile, but bounded: a particle
    // flung far away must not shrink the plate to a line.
    double lo = f.vertical_min, hi = f.vertical_max;
    for (std::uint32_t i : chosen) {
      lo = std::min(lo, s.position[i].z - 0.5 * plate.spacing);
      hi = std::max(hi, s.position[i].z + 0.5 * plate.spacing);
    }
    f.vertical_min = std::max(lo, -plate.size[2] - deformed_reach);
    f.vertical_max = std::min(hi, deformed_reach);
  }
  const double width_mm = (f.horizontal_max - f.horizontal_min) * 1e3;
  const double height_mm = (f.vertical_max - f.vertical_min) * 1e3;
  f.pixels_per_mm =
      std::min(options.pixels_per_mm, (max_image_width - margin_left - margin_right) / width_mm);
  f.plot_width = std::max(1, static_cast<int>(std::ceil(width_mm * f.pixels_per_mm - 1e-6)));
  f.plot_height = std::max(1, static_cast<int>(std::ceil(height_mm * f.pixels_per_mm - 1e-6)));

  const int title_w = static_cast<int>(text_width(measure, title_of(options, v), title_size, true));
  const int caption_w =
      static_cast<int>(text_width(measure, caption_of(options, v, model), small_size));
  f.width = std::max({min_width, margin_left + f.plot_width + margin_right,
                      std::min(max_image_width, std::max(title_w, caption_w) + 2 * text_pad)});
  f.plot_left = std::max(margin_left, (f.width - f.plot_width) / 2);
  f.plot_top = title_height;
  const int legend_h = legend(measure, v, legend_items(v, options.deformed), 0, f.width, false);
  f.height = f.plot_top + f.plot_height + below_plot + legend_h + scale_row + bottom_pad;
  return f;
}

const char* axis_name(int axis) { return axis == 0 ? "x (mm)" : axis == 1 ? "y (mm)" : "z (mm)"; }

void draw_axes(cairo_t* cr, const MapFrame& f) {
  const double left = f.plot_left, top = f.plot_top;
  const double bottom = top + f.plot_height;
  set_colour(cr, black);
  cairo_set_line_width(cr, 1.0);
  cairo_rectangle(cr, left - 0.5, top - 0.5, f.plot_width + 1.0, f.plot_height + 1.0);
  cairo_stroke(cr);
  const double s = f.pixels_per_mm;
  // Ticks at least 60 px apart; a section's thickness axis 18 px (a text
  // row), so that 1.6 mm still gets ticks every 0.5 mm at 40 px/mm.
  const double h_step = nice_step(60.0 / s);
  const double h_lo = f.horizontal_min * 1e3, h_hi = f.horizontal_max * 1e3;
  for (double t : ticks(h_lo, h_hi, h_step)) {
    const double x = std::round(left + (t - h_lo) * s) + 0.5;
    cairo_move_to(cr, x, bottom + 0.5);
    cairo_line_to(cr, x, bottom + 5.0);
    cairo_stroke(cr);
    put_text(cr, x, bottom + 13.0, tick_label(t, h_step), small_size, Anchor::centre);
  }
  put_text(cr, left + 0.5 * f.plot_width, bottom + 32.0, axis_name(f.horizontal_axis), text_size,
           Anchor::centre);
  const double v_step = f.vertical_axis == 2 ? nice_step(18.0 / s) : h_step;
  const double v_lo = f.vertical_min * 1e3, v_hi = f.vertical_max * 1e3;
  for (double t : ticks(v_lo, v_hi, v_step)) {
    const double y = std::round(top + (v_hi - t) * s) + 0.5;
    cairo_move_to(cr, left - 0.5, y);
    cairo_line_to(cr, left - 5.0, y);
    cairo_stroke(cr);
    put_text(cr, left - 8.0, y, tick_label(t, v_step), small_size, Anchor::right);
  }
  put_vertical_text(cr, left - 52.0, top + 0.5 * f.plot_height, axis_name(f.vertical_axis),
                    text_size);
}

// A bar of a round length between 60 and 160 px (shorter if the plot is narrow).
void draw_scale_bar(cairo_t* cr, const MapFrame& f, int top) {
  const double s = f.pixels_per_mm;
  const double longest = std::max(40.0, std::min(160.0, f.plot_width / 3.0));
  double length = nice_step(longest / s);
  while (length * s > longest) length = smaller_nice(length);
  const double px = length * s;
  const double middle = top + 0.5 * scale_row;
  const double left = text_pad;
  set_colour(cr, black);
  cairo_rectangle(cr, left, middle - 2.0, px, 4.0);
  cairo_fill(cr);
  cairo_set_line_width(cr, 1.0);
  for (double x : {left + 0.5, left + px - 0.5}) {
    cairo_move_to(cr, x, middle - 6.0);
    cairo_line_to(cr, x, middle + 6.0);
    cairo_stroke(cr);
  }
  put_text(cr, left + px + 8.0, middle, fmt::format("{:g} mm", length), text_size, Anchor::left);
}

// A 1 x 1 context for measuring text before the image size is known.
Context measuring_context(Surface& holder) {
  holder = new_surface(1, 1);
  return Context(cairo_create(holder.get()));
}

// Particles of one view, in drawing order (see rank_of).
std::vector<std::uint32_t> choose(const ParticleStore& s, const View& v, const Plate& plate,
                                  bool deformed) {
  std::array<std::vector<std::uint32_t>, rank_count> by_rank;
  for (std::size_t i = 0; i < s.owned(); ++i)
    if (selected(s, i, v, plate, deformed))
      by_rank[static_cast<std::size_t>(rank_of(s, i, v))].push_back(static_cast<std::uint32_t>(i));
  std::vector<std::uint32_t> out;
  for (const auto& r : by_rank) out.insert(out.end(), r.begin(), r.end());
  return out;
}

void draw_particles(cairo_surface_t* surface, const MapFrame& f, const View& v, const Plate& plate,
                    const ParticleStore& s, const std::vector<std::uint32_t>& chosen,
                    const std::vector<MirrorPlane>& planes, bool deformed) {
  // Mirror across the planes that are seen edge-on: a plane normal to the
  // viewing direction would map each square onto itself.
  std::vector<unsigned> masks;
  for (unsigned mask = 0; mask < (1u << planes.size()); ++mask) {
    bool visible = true;
    for (std::size_t k = 0; k < planes.size(); ++k)
      if ((mask >> k) & 1u)
        visible = visible && (planes[k].axis == v.horizontal || planes[k].axis == v.vertical);
    if (visible) masks.push_back(mask);
  }
  cairo_surface_flush(surface);
  unsigned char* data = cairo_image_surface_get_data(surface);
  const int stride = cairo_image_surface_get_stride(surface);
  const double half = 0.5 * plate.spacing * 1e3 * f.pixels_per_mm;
  const int col_end = f.plot_left + f.plot_width, row_end = f.plot_top + f.plot_height;
  // Edges rounded down, so that neighbouring lattice squares tile without gaps
  // or overlaps; at least 2 px so that a coarse scale still shows each particle.
  const auto span = [&](double centre, int lo_limit, int hi_limit) {
    int a = static_cast<int>(std::floor(centre - half + 1e-6));
    int b = static_cast<int>(std::floor(centre + half + 1e-6));
    if (b - a < 2) {
      a = static_cast<int>(std::floor(centre)) - 1 + (centre - std::floor(centre) >= 0.5 ? 1 : 0);
      b = a + 2;
    }
    return std::pair{std::max(a, lo_limit), std::min(b, hi_limit)};
  };
  for (std::uint32_t i : chosen) {
    const std::uint32_t colour = to_pixel(colour_of(s, i, v));
    const Vec3 base = deformed ? s.position[i] : s.initial_position[i];
    for (unsigned mask : masks) {
      Vec3 x = base;
      for (std::size_t k = 0; k < planes.size(); ++k)
        if ((mask >> k) & 1u) x = mirror(x, planes[k]);
      const auto [column, row] = f.pixel(x);
      const auto [c0, c1] = span(column, f.plot_left, col_end);
      const auto [r0, r1] = span(row, f.plot_top, row_end);
      for (int r = r0; r < r1; ++r) {
        auto* line =
            reinterpret_cast<std::uint32_t*>(data + static_cast<std::ptrdiff_t>(r) * stride);
        std::fill(line + c0, line + std::max(c0, c1), colour);
      }
    }
  }
  cairo_surface_mark_dirty(surface);
}

void render_view(const View& v, const Plate& plate, const ParticleStore& s, const Model& model,
                 const MapOptions& options, const fs::path& path) {
  Surface scratch;
  Context measure = measuring_context(scratch);
  const auto chosen = choose(s, v, plate, options.deformed);
  const MapFrame f = frame_of(v, plate, model, s, chosen, options, measure.get());

  Surface surface = new_surface(f.width, f.height);
  {
    Context background(cairo_create(surface.get()));
    cairo_set_source_rgb(background.get(), 1.0, 1.0, 1.0);
    cairo_paint(background.get());
  }
  draw_particles(surface.get(), f, v, plate, s, chosen, model.setup.planes, options.deformed);

  Context context(cairo_create(surface.get()));
  cairo_t* cr = context.get();
  put_text(cr, text_pad, 18.0, title_of(options, v), title_size, Anchor::left, black, true);
  put_text(cr, text_pad, 38.0, caption_of(options, v, model), small_size, Anchor::left,
           caption_grey);
  draw_axes(cr, f);
  const int legend_top = f.plot_top + f.plot_height + below_plot;
  const int legend_h = legend(cr, v, legend_items(v, options.deformed), legend_top, f.width, true);
  draw_scale_bar(cr, f, legend_top + legend_h);
  if (cairo_status(cr) != CAIRO_STATUS_SUCCESS)
    throw IoError(fmt::format("{}: drawing failed: {}", path.string(),
                              cairo_status_to_string(cairo_status(cr))));
  cairo_surface_flush(surface.get());
  write_png(surface.get(), path);
}

const View& find_view(const std::vector<View>& views, std::string_view name) {
  for (const auto& v : views)
    if (v.name == name) return v;
  throw std::invalid_argument(fmt::format("damage maps: no view \"{}\"", name));
}

// --- history -----------------------------------------------------------------

std::string series_label(std::string name, std::string_view unit_suffix) {
  if (name.ends_with(unit_suffix)) name.resize(name.size() - unit_suffix.size());
  std::replace(name.begin(), name.end(), '_', ' ');
  return name;
}

}  // namespace

// --- public ------------------------------------------------------------------

MapColour damage_mode_colour(int mode_index) {
  switch (mode_index) {
    case 0:
      return {0xd6, 0x27, 0x28};  // fibre tension
    case 1:
      return {0x94, 0x67, 0xbd};  // fibre compression
    case 2:
      return {0x1f, 0x77, 0xb4};  // matrix cracking
    case 3:
      return {0xff, 0x7f, 0x0e};  // matrix crushing
    case 4:
      return {0x2c, 0xa0, 0x2c};  // delamination
    default:
      return {0, 0, 0};  // black
  }
}

int most_severe_mode(std::uint8_t flags) {
  for (int mode : severity_order)
    if (flags & damage_mode_flag(mode)) return mode;
  return -1;
}

MapColour shear_share_colour(double share) {
  // Viridis (van der Walt & Smith, matplotlib) at nine stops, linearly
  // interpolated: perceptually uniform and readable without colour vision.
  static constexpr std::array<MapColour, 9> stops{{{0x44, 0x01, 0x54},
                                                   {0x48, 0x28, 0x78},
                                                   {0x3e, 0x49, 0x89},
                                                   {0x31, 0x68, 0x8e},
                                                   {0x26, 0x82, 0x8e},
                                                   {0x1f, 0x9e, 0x89},
                                                   {0x35, 0xb7, 0x79},
                                                   {0x6e, 0xce, 0x58},
                                                   {0xfd, 0xe7, 0x25}}};
  if (!std::isfinite(share)) share = 0.0;
  const double t = std::clamp(share, 0.0, 1.0) * static_cast<double>(stops.size() - 1);
  const std::size_t k = std::min(stops.size() - 2, static_cast<std::size_t>(t));
  const double w = t - static_cast<double>(k);
  const auto mix = [&](std::uint8_t a, std::uint8_t b) {
    return static_cast<std::uint8_t>(std::lround((1.0 - w) * a + w * b));
  };
  return {mix(stops[k].r, stops[k + 1].r), mix(stops[k].g, stops[k + 1].g),
          mix(stops[k].b, stops[k + 1].b)};
}

std::array<double, 2> MapFrame::pixel(const Vec3& x) const {
  const double s = pixels_per_mm * 1e3;
  return {plot_left + (x[horizontal_axis] - horizontal_min) * s,
          plot_top + (vertical_max - x[vertical_axis]) * s};
}

std::vector<std::string> damage_map_views(const Model& model) {
  std::vector<std::string> names;
  for (const auto& v : views_of(model, plate_of(model))) names.push_back(v.name);
  return names;
}

MapFrame damage_map_frame(const ParticleStore& store, const Model& model, std::string_view view,
                          const MapOptions& options) {
  const Plate plate = plate_of(model);
  const auto views = views_of(model, plate);
  const View& v = find_view(views, view);
  Surface scratch;
  Context measure = measuring_context(scratch);
  return frame_of(v, plate, model, store, choose(store, v, plate, options.deformed), options,
                  measure.get());
}

std::vector<fs::path> write_damage_maps(const ParticleStore& store, const Model& model,
                                        const fs::path& folder, const std::string& stem,
                                        const MapOptions& options) {
  const Plate plate = plate_of(model);
  ensure_directory(folder);
  std::vector<fs::path> paths;
  for (const auto& v : views_of(model, plate)) {
    paths.push_back(folder / (v.name + "_" + stem + ".png"));
    render_view(v, plate, store, model, options, paths.back());
  }
  return paths;
}

void write_history_plot(const fs::path& csv, const fs::path& png, const std::string& title) {
  const CsvTable table = read_csv(csv);
  const auto time = table.find("time_s");
  if (!time) throw IoError(fmt::format("{}: no time_s column", csv.string()));
  std::vector<double> time_us = table.column(*time);
  for (double& t : time_us) t *= 1e6;

  XyFigure figure{.title = title.empty() ? "history" : title,
                  .panels = {},
                  .empty_note = "history.csv holds no velocity, energy or delaminated-area column"};
  const auto panel = [](std::string y_label, bool include_zero) {
    return XyPanel{.x_label = "time (us)",
                   .y_label = std::move(y_label),
                   .series = {},
                   .include_zero = include_zero};
  };
  if (const auto v = table.find("projectile_velocity_z_m_s")) {
    XyPanel p = panel("projectile velocity along -z (m/s)", false);
    p.series.push_back({"projectile, -v_z", time_us, table.column(*v)});
    for (double& x : p.series.back().y) x = -x;
    figure.panels.push_back(std::move(p));
  }
  XyPanel energies = panel("energy (J), whole system", true);
  XyPanel areas = panel("delaminated area (mm2)", true);
  for (std::size_t k = 0; k < table.columns.size(); ++k) {
    const std::string& name = table.columns[k];
    if (name.ends_with("_energy_J"))
      energies.series.push_back({series_label(name, "_energy_J"), time_us, table.column(k)});
    else if (name.starts_with("delaminated_area") && name.ends_with("_mm2"))
      areas.series.push_back({series_label(name, "_mm2"), time_us, table.column(k)});
  }
  if (!energies.series.empty()) figure.panels.push_back(std::move(energies));
  if (!areas.series.empty()) figure.panels.push_back(std::move(areas));
  write_xy_figure(figure, png);
}

}  // namespace lamina