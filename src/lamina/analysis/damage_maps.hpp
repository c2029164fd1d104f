#pragma once
/// The paper's damage maps as PNG images (Yashiro et al., Figs. 5-8;
/// docs/physics.md 7) and a plot of the run's history.
///
/// Every map shows the whole plate: a quarter or half model is mirrored
/// across its symmetry planes. One filled square per particle, light grey
/// when intact, else the colour of its most severe mode (fibre tension >
/// fibre compression > delamination > matrix crushing > matrix cracking),
/// with a legend, axes in mm, a scale bar and a title. The squares are
/// written straight into the pixel buffer, without antialiasing, so that a
/// particle's pixels carry exactly its colour (the tests read them back) and
/// a 184k-particle frame renders in milliseconds; cairo draws the text and
/// lines.
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "lamina/core/tensor.hpp"
#include "lamina/damage/chang_chang.hpp"

namespace lamina {

class ParticleStore;
struct Model;

struct MapOptions {
  std::string title;          ///< e.g. "600 m/s, 0.8 us after contact"; the view name is added
  double pixels_per_mm = 40;  ///< reduced where the image would be wider than ~2400 px
  /// false: particles at their initial positions (the paper's maps are drawn
  /// on the undeformed plate); true: at their current positions.
  bool deformed = false;
};

/// An sRGB colour.
struct MapColour {
  std::uint8_t r = 0, g = 0, b = 0;
  bool operator==(const MapColour&) const = default;
};

/// Fixed palette (Tableau 10, readable with the common colour-vision
/// deficiencies): fibre tension #d62728, fibre compression #9467bd, matrix
/// cracking #1f77b4, matrix crushing #ff7f0e, delamination #2ca02c, for mode
/// index 0..4 (damage/chang_chang.hpp); black for any other index.
MapColour damage_mode_colour(int mode_index);
inline constexpr MapColour intact_colour{0xd4, 0xd4, 0xd4};
inline constexpr MapColour projectile_colour{0x55, 0x55, 0x55};

/// The mode indices (damage/chang_chang.hpp), most severe first: a broken
/// fibre outranks everything, delamination the matrix modes, crushing
/// (compressive, under the projectile) cracking. The maps, their legend and
/// view.py rank the modes so.
inline constexpr std::array<int, damage_mode_count> damage_severity_order{0, 1, 4, 3, 2};

/// The mode index (0..4) of the most severe mode in `flags`, -1 if none.
int most_severe_mode(std::uint8_t flags);

/// The continuous scale of the shear-share maps (viridis): 0 dark violet,
/// 1 yellow; values outside [0, 1] are clamped.
MapColour shear_share_colour(double share);

/// Where a view puts the plate in its image: the plot area and the map from
/// plate coordinates (m) to pixels.
struct MapFrame {
  int width = 0;                ///< px, whole image
  int height = 0;               ///< px
  double pixels_per_mm = 0.0;   ///< the scale used (after the width cap)
  int horizontal_axis = 0;      ///< 0 x, 1 y, 2 z
  int vertical_axis = 1;        ///< 0 x, 1 y, 2 z
  double horizontal_min = 0.0;  ///< m, at the plot's left edge
  double horizontal_max = 0.0;  ///< m, at its right edge
  double vertical_min = 0.0;    ///< m, at its bottom edge
  double vertical_max = 0.0;    ///< m, at its top edge
  int plot_left = 0;            ///< px, column of horizontal_min
  int plot_top = 0;             ///< px, row of vertical_max
  int plot_width = 0;           ///< px
  int plot_height = 0;          ///< px

  /// (column, row) in pixels of a point in the plate frame (m); the pixel
  /// that holds it is (floor(column), floor(row)).
  std::array<double, 2> pixel(const Vec3& x) const;
};

/// The views of this model, in the order write_damage_maps writes them:
/// front, back, n_section, p_section, projected, delamination_<i> for each
/// laminate interface, shear_n_section, shear_p_section.
std::vector<std::string> damage_map_views(const Model& model);

/// The frame of one view (one of damage_map_views); std::invalid_argument
/// for an unknown view. With options.deformed the sections grow to hold the
/// current positions (at most 2 mm beyond the plate's faces).
MapFrame damage_map_frame(const ParticleStore& store, const Model& model, std::string_view view,
                          const MapOptions& options);

/// Write every view of damage_map_views as `<folder>/<view>_<stem>.png`
/// (e.g. front_t0.80us.png), each atomically; returns the paths in that
/// order. Target particles are body 1, the projectile body 0 (drawn dark grey
/// in the sections when options.deformed). Selections use the initial
/// positions: front and back are the top and bottom particle layers, the
/// N-section (x = 0) and P-section (y = 0) the particles within one spacing of
/// the plane, seen as y-z and x-z. The shear maps colour each damaged particle
/// by the shear share of its most severe mode (the mode the other maps show;
/// Fig. 7). IoError if a file can't be written.
std::vector<std::filesystem::path> write_damage_maps(const ParticleStore& store, const Model& model,
                                                     const std::filesystem::path& folder,
                                                     const std::string& stem,
                                                     const MapOptions& options);

/// Plot the run's history.csv as a PNG: the projectile's velocity along -z
/// (m/s), the energies (every column named *_energy_J, J) and, where the
/// columns exist, the delaminated area (delaminated_area*_mm2, mm2), each
/// against time (us) in its own panel. Columns are looked up by name and
/// missing ones skipped. IoError if the CSV can't be read or is malformed, or
/// the PNG can't be written.
void write_history_plot(const std::filesystem::path& csv, const std::filesystem::path& png,
                        const std::string& title);

}  // namespace lamina
