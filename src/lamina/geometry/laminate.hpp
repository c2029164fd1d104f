#pragma once
/// The layer plan of a laminate: which particle layer of the plate belongs to
/// which ply and which layers are the virtual interlaminar layers
/// (docs/physics.md 1, 4.2, 6). The lay-up it is planned from is
/// geometry/layup.hpp, included here.
///
/// Axes as in docs/physics.md 1: z is the thickness, the impacted face is at z = 0,
/// the plate lies in z < 0 and ply 0 is the top (impacted) ply. Angles are in
/// degrees, rotated about z from the x (0-degree) axis.
#include <string>
#include <string_view>
#include <vector>

#include "lamina/core/case.hpp"
#include "lamina/geometry/layup.hpp"

namespace lamina {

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

}  // namespace lamina
