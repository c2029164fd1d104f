#include "lamina/geometry/laminate.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>

#include <fmt/format.h>

#include "lamina/core/error.hpp"

namespace lamina {
namespace {

// A length in metres as a number of millimetres, at most 4 decimals (4
// significant digits below 0.01 mm, so that a mistyped unit still shows).
std::string mm_in_message(double metres) {
  const double millimetres = metres * 1e3;
  if (millimetres != 0.0 && std::abs(millimetres) < 0.01) return fmt::format("{:.4g}", millimetres);
  std::string s = fmt::format("{:.4f}", millimetres);
  while (s.back() == '0') s.pop_back();
  if (s.back() == '.') s.pop_back();
  return s == "-0" ? "0" : s;
}

// Plies p..q (0-based) as messages name them, from 1.
std::string describe_block(double angle, int first, int last) {
  if (first == last) return fmt::format("the {}-degree ply {}", format_angle(angle), first + 1);
  return fmt::format("the {}-degree block of plies {}-{}", format_angle(angle), first + 1,
                     last + 1);
}

}  // namespace

LaminatePlan plan_laminate(const Layup& layup, double ply_thickness, double spacing,
                           InterlayerPlacement placement, std::string_view key_for_errors) {
  const auto fail = [&](const std::string& what) {
    throw InputError(fmt::format("{}: {}", key_for_errors, what));
  };
  if (layup.angles.empty()) fail("the lay-up has no plies; give one such as \"[0_4/90_4]s\"");
  if (!(ply_thickness > 0.0) || !std::isfinite(ply_thickness))
    fail(fmt::format("the ply thickness must be a positive length such as \"0.1 mm\", not {} m",
                     ply_thickness));
  if (!(spacing > 0.0) || !std::isfinite(spacing))
    fail(
        fmt::format("the particle spacing must be a positive length such as \"0.089 mm\", "
                    "not {} m",
                    spacing));

  const int plies = static_cast<int>(layup.angles.size());
  const double t = ply_thickness;
  const double nominal = plies * t;
  const long rounded = std::max(1L, std::lround(nominal / spacing));
  // Far beyond any model that fits in memory; almost surely a unit typed wrong.
  constexpr long max_layers = 100000;
  if (rounded > max_layers)
    fail(
        fmt::format("a spacing of {} mm gives {} particle layers through the {} mm plate "
                    "(at most {}); check the units of the spacing and ply thickness",
                    mm_in_message(spacing), rounded, mm_in_message(nominal), max_layers));
  const int n = static_cast<int>(rounded);

  LaminatePlan plan;
  plan.plies = plies;
  plan.nominal_thickness = nominal;
  plan.built_thickness = n * spacing;

  // Ply of each layer: the nominal range holding its centre, the ply above on a tie.
  for (int k = 0; k < n; ++k) {
    const double depth = (k + 0.5) * spacing;
    const double c = depth / t;
    int p = static_cast<int>(std::floor(c));
    const double nearest = std::round(c);
    if (std::abs(c - nearest) <= 1e-9 * std::max(1.0, c)) p = static_cast<int>(nearest) - 1;
    p = std::clamp(p, 0, plies - 1);
    plan.layers.push_back({.z = -depth,
                           .ply = p,
                           .angle = layup.angles[static_cast<std::size_t>(p)],
                           .interlayer = false});
  }

  // Each interface that gets an interlayer takes the layer nearest its plane
  // (docs/physics.md 4.2: one particle layer thick, a choice), the upper one on a tie.
  struct Claim {
    int ply_above;
    int layer;
  };
  std::vector<Claim> claims;
  for (int p = 0; p + 1 < plies; ++p) {
    const double above = layup.angles[static_cast<std::size_t>(p)];
    const double below = layup.angles[static_cast<std::size_t>(p) + 1];
    // Compared modulo 180: 0 and 180 are the same fibre direction, no interface.
    if (placement == InterlayerPlacement::between_angles &&
        same_angle(normalise_angle(above), normalise_angle(below)))
      continue;
    const double plane = (p + 1) * t;
    const long lo = static_cast<long>(std::floor(plane / spacing - 0.5));
    const double distance_lo = plane - (static_cast<double>(lo) + 0.5) * spacing;
    const double distance_hi = (static_cast<double>(lo) + 1.5) * spacing - plane;
    const long k = distance_lo <= distance_hi + 1e-9 * spacing ? lo : lo + 1;
    claims.push_back({p, static_cast<int>(std::clamp(k, 0L, static_cast<long>(n - 1)))});
  }

  const auto interface_name = [&](int ply_above) {
    return fmt::format("{}/{}", format_angle(layup.angles[static_cast<std::size_t>(ply_above)]),
                       format_angle(layup.angles[static_cast<std::size_t>(ply_above) + 1]));
  };

  // Blocks: the runs of plies between interlayers (same-angle blocks for
  // between_angles, single plies for every_interface). The advice in the
  // refusals: a spacing of a third of the thinnest block leaves more than half
  // a spacing between its own layer and either interface, so always works.
  int thinnest_block = plies;
  {
    int first = 0;
    for (std::size_t j = 0; j <= claims.size(); ++j) {
      const int last = j < claims.size() ? claims[j].ply_above : plies - 1;
      thinnest_block = std::min(thinnest_block, last - first + 1);
      first = last + 1;
    }
  }
  const double advised = std::floor(thinnest_block * t / 3.0 * 1e7) / 1e7;  // down to 0.1 um
  const std::string advice = fmt::format(
      "make the spacing finer (at most {} mm, a third of the thinnest block of {} mm, always "
      "works) or the plies thicker",
      mm_in_message(advised), mm_in_message(thinnest_block * t));

  for (std::size_t j = 1; j < claims.size(); ++j) {
    if (claims[j].layer != claims[j - 1].layer) continue;
    fail(fmt::format(
        "a spacing of {} mm is too coarse for plies of {} mm: the interfaces {} "
        "(plies {}/{}) and {} (plies {}/{}) would both take the particle layer at "
        "z = {} mm as their interlayer; {}",
        mm_in_message(spacing), mm_in_message(t), interface_name(claims[j - 1].ply_above),
        claims[j - 1].ply_above + 1, claims[j - 1].ply_above + 2,
        interface_name(claims[j].ply_above), claims[j].ply_above + 1, claims[j].ply_above + 2,
        mm_in_message(plan.layers[claims[j].layer].z), advice));
  }

  for (std::size_t j = 0; j < claims.size(); ++j) {
    const int p = claims[j].ply_above;
    const int k = claims[j].layer;
    auto& layer = plan.layers[static_cast<std::size_t>(k)];
    layer.ply = p;
    layer.angle = layup.angles[static_cast<std::size_t>(p)];
    layer.interlayer = true;
    layer.interface = static_cast<int>(j);
    plan.interfaces.push_back({.index = static_cast<int>(j),
                               .ply_above = p,
                               .ply_below = p + 1,
                               .angle_above = layup.angles[static_cast<std::size_t>(p)],
                               .angle_below = layup.angles[static_cast<std::size_t>(p) + 1],
                               .z_nominal = -(p + 1) * t,
                               .z_layer = layer.z,
                               .name = interface_name(p)});
  }

  const auto off_by_more_than_one_percent = [](double built, double target) {
    return std::abs(built - target) > 0.01 * target;
  };
  const auto percent = [](double built, double target) {
    return fmt::format("{:+.1f} %", 100.0 * (built - target) / target);
  };

  int first_ply = 0;
  int previous_interlayer = -1;
  for (std::size_t j = 0; j <= claims.size(); ++j) {
    const bool last_block = j == claims.size();
    const int last_ply = last_block ? plies - 1 : claims[j].ply_above;
    const int next_interlayer = last_block ? n : claims[j].layer;
    const int own_layers = next_interlayer - previous_interlayer - 1;
    const int adjacent_interlayers = (j > 0 ? 1 : 0) + (last_block ? 0 : 1);
    const double angle = layup.angles[static_cast<std::size_t>(first_ply)];
    const double block_nominal = (last_ply - first_ply + 1) * t;
    const std::string block = describe_block(angle, first_ply, last_ply);
    if (own_layers <= 0)
      fail(
          fmt::format("a spacing of {} mm is too coarse for plies of {} mm: {} ({} mm) keeps "
                      "no particle layer besides {}; {}",
                      mm_in_message(spacing), mm_in_message(t), block, mm_in_message(block_nominal),
                      adjacent_interlayers == 1 ? "its interlayer" : "its interlayers", advice));
    const double block_built = (own_layers + 0.5 * adjacent_interlayers) * spacing;
    if (off_by_more_than_one_percent(block_built, block_nominal))
      plan.warnings.push_back(fmt::format(
          "{} ({} mm) is built {} mm thick ({}): {} particle layers of {} mm plus half of {}",
          block, mm_in_message(block_nominal), mm_in_message(block_built),
          percent(block_built, block_nominal), own_layers, mm_in_message(spacing),
          adjacent_interlayers == 1 ? "its interlayer" : "each of its 2 interlayers"));
    first_ply = last_ply + 1;
    previous_interlayer = next_interlayer;
  }

  if (off_by_more_than_one_percent(plan.built_thickness, nominal))
    plan.warnings.push_back(fmt::format(
        "the plate is built {} mm thick ({} particle layers of {} mm) instead of its nominal {} "
        "mm ({} plies of {} mm) ({})",
        mm_in_message(plan.built_thickness), n, mm_in_message(spacing), mm_in_message(nominal),
        plies, mm_in_message(t), percent(plan.built_thickness, nominal)));
  return plan;
}

std::vector<int> ply_layer_counts(const LaminatePlan& plan) {
  std::vector<int> counts(static_cast<std::size_t>(plan.plies), 0);
  for (const auto& layer : plan.layers)
    if (!layer.interlayer) ++counts[static_cast<std::size_t>(layer.ply)];
  return counts;
}

}  // namespace lamina
