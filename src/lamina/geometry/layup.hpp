#pragma once
/// The lay-up notation: a stacking sequence such as "[0_4/90_4]s" parsed into
/// its plies, written back, and the symmetries a lay-up allows (docs/physics.md
/// 1, 6). The layer plan built from it is geometry/laminate.hpp.
///
/// Angles are in degrees, rotated about z from the x (0-degree) axis; ply 0
/// is the top (impacted) ply (docs/physics.md 1).
#include <string>
#include <string_view>
#include <vector>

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

/// An angle in degrees as the fibre direction it is, in (-90, 90]: theta and
/// theta + 180 are the same ply (135 -> -45, -90 -> 90), rounded to 1e-9
/// degrees, never -0.
double normalise_angle(double degrees);

/// True when two angles in degrees differ by less than 1e-9.
bool same_angle(double a, double b);

/// True when every ply angle is 0 or 90 (mod 180): the mirrors x = 0 and y = 0
/// map theta to -theta, so only then does each ply map onto itself and a
/// quarter model stand for the whole plate (docs/physics.md 6).
bool maps_onto_itself_under_mirrors(const Layup& layup);

}  // namespace lamina
