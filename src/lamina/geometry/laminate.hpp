#pragma once
/// The laminate builder's two halves: the lay-up notation parser and the layer
/// plan that says which particle layer of the plate belongs to which ply and
/// which layers are the virtual interlaminar layers (docs/physics.md 1, 4.2, 6).
///
/// Axes as in docs/physics.md 1: z is the thickness, the impacted face is at z = 0,
/// the plate lies in z < 0 and ply 0 is the top (impacted) ply. Angles are in
/// degrees, rotated about z from the x (0-degree) axis.
#include <string>
#include <string_view>
#include <vector>

#include "lamina/core/case.hpp"

namespace lamina {

/// A stacking sequence, expanded ply by ply.
struct Layup {
  std::string notation;        ///< the notation it was parsed from, trimmed
  std::vector<double> angles;  ///< degrees in (-90, 90], top ply first
  bool operator==(const Layup&) const = default;
};

/// Parse a lay-up written in the usual notation, for example
///   "[0_4/90_4]s"   0 four times, 90 four times, mirrored: 16 plies
///   "[0/90]2s"      the group twice, then mirrored: 0/90/0/90/90/0/90/0
///   "[0]16", "[0/90]3", "[0_2/90]", "[0/90]T"  repeated or taken as written
///   "[±45]s", "[+-45]s", "[+/-45]s"  +45/-45 mirrored ("∓45", "-+45": -45/+45)
///   "[0/(±45)_2/90]s"  parenthesised groups with a count
///   "0/90/90/0"     a plain list without brackets
/// Counts follow an angle as "_N", "_{N}" or Unicode subscript digits ("0₄"):
/// "04" is refused because it cannot be told from a 4-degree ply. The suffix
/// after "]" is an optional count (N, _N or subscript) followed by an optional
/// "s" (symmetric), or "T" (total, as written). Whitespace between tokens is
/// ignored. Angles may be negative or decimal and are normalised to (-90, 90]
/// (135 -> -45, -90 -> 90). The bar notation for a middle ply shared by both
/// halves ("[0/90_bar]s", a combining macron) is refused: write the plies out.
/// Throws InputError starting with `key_for_errors` (e.g. "case.toml:
/// laminate.layup"), quoting the notation and the offending text, and showing
/// the expected form.
Layup parse_layup(std::string_view notation, std::string_view key_for_errors);

/// The expanded lay-up, e.g. "0/0/0/0/90/90/90/90/90/90/90/90/0/0/0/0" (angles
/// without trailing zeros, "22.5", "-45").
std::string to_string(const Layup& layup);

/// An angle in degrees as used in names and messages: shortest decimal form,
/// at most 6 decimals, no trailing zeros, never "-0" ("0", "90", "-45", "22.5").
std::string format_angle(double degrees);

/// One particle layer of the plate, top to bottom.
struct LaminateLayer {
  double z;            ///< m, centre of the particle layer (negative; top layer -spacing/2)
  int ply;             ///< 0-based ply (top 0) holding the centre; for an interlayer the ply
                       ///< above its interface
  double angle;        ///< degrees of that ply (for an interlayer: of the ply above)
  bool interlayer;     ///< true: a virtual interlaminar layer (docs/physics.md 4.2)
  int interface = -1;  ///< for interlayers: index into LaminatePlan::interfaces, else -1
};

/// A ply interface that received an interlayer.
struct LaminateInterface {
  int index;           ///< 0 = the topmost interface that has an interlayer
  int ply_above;       ///< 0-based
  int ply_below;       ///< ply_above + 1
  double angle_above;  ///< degrees
  double angle_below;  ///< degrees
  double z_nominal;    ///< m, the interface plane -(ply_above + 1) * ply_thickness
  double z_layer;      ///< m, centre of its interlayer's particle layer
  std::string name;    ///< "angle above/angle below", e.g. "0/90", "45/-45"
};

/// Particle layers of a laminated plate and the interfaces that got interlayers.
struct LaminatePlan {
  std::vector<LaminateLayer> layers;          ///< top to bottom, one per particle layer
  std::vector<LaminateInterface> interfaces;  ///< those that got an interlayer, top to bottom
  double nominal_thickness = 0.0;             ///< m, plies x ply_thickness
  double built_thickness = 0.0;               ///< m, layers x spacing
  std::vector<std::string> warnings;          ///< adjustments beyond 1 %, said with numbers
  int plies = 0;                              ///< number of plies of the lay-up
};

/// Plan the particle layers of a plate of `layup` with plies `ply_thickness`
/// thick on a lattice of `spacing` (both m). The rule:
///  - the plate has n = max(1, round(nominal / spacing)) layers with centres
///    z_k = -(k + 0.5) spacing, as geometry/builders.hpp lays them;
///  - a layer belongs to the ply whose nominal range [-(p+1) t, -p t] holds its
///    centre; a centre on a ply boundary (1e-9 relative) goes to the ply above;
///  - each interface that gets an interlayer (see InterlayerPlacement) takes the
///    layer whose centre is nearest its plane z = -(p+1) t (a tie: the upper
///    layer) and makes it that interface's interlayer.
/// Refuses (InputError starting with `key_for_errors`, saying what to change)
/// when a thickness or the spacing is not positive and finite, when two
/// interfaces would take the same layer, or when a block of plies between
/// interlayers would keep no layer of its own. Warns (LaminatePlan::warnings)
/// when a block's built thickness (its own layers plus half of each adjacent
/// interlayer, times the spacing) or the plate's differs from nominal by more
/// than 1 %. Messages number plies from 1, as papers do.
LaminatePlan plan_laminate(const Layup& layup, double ply_thickness, double spacing,
                           InterlayerPlacement placement, std::string_view key_for_errors);

/// Number of non-interlayer particle layers in each ply (one entry per ply; a
/// ply thinner than the spacing may have none).
std::vector<int> ply_layer_counts(const LaminatePlan& plan);

/// True when every ply angle is 0 or 90 (mod 180): the mirrors x = 0 and y = 0
/// map theta to -theta, so only then does each ply map onto itself and a
/// quarter model stand for the whole plate (docs/physics.md 6).
bool maps_onto_itself_under_mirrors(const Layup& layup);

/// True for every lay-up: a 180-degree rotation about z maps theta to
/// theta + 180, the same fibre direction, so every ply maps onto itself. This
/// is the symmetry a half model with rotational symmetry would use for angles
/// the mirrors do not preserve (docs/physics.md 6).
bool has_rotational_symmetry_180(const Layup& layup);

}  // namespace lamina
