#include "lamina/damage/failure.hpp"

namespace lamina {

DegradationModel make_degradation(const EngineeringConstants& intact, const Degradation& factors,
                                  bool ply) {
  DegradationModel d{.intact = intact, .factors = factors};
  constexpr std::size_t fibre_modes = DamageMode::fiber_tension | DamageMode::fiber_compression;
  for (std::size_t f = 0; f < d.compression_only.size(); ++f) {
    // Where Table 4 is silent (docs/numerics.md, "Debris"): a fully failed
    // ply particle carries compression only, and a ply particle with broken
    // fibres keeps its density, as does one with an open matrix crack
    // (docs/laminate.md); all only for the plies.
    d.compression_only[f] = ply && factors.failed_ply_compression_only &&
                            fully_failed_ply(static_cast<std::uint8_t>(f));
    d.density_floor[f] =
        d.compression_only[f] || (ply && factors.failed_fiber_density_floor && (f & fibre_modes)) ||
        (ply && factors.open_crack_density_floor && (f & DamageMode::matrix_cracking));
  }
  return d;
}

}  // namespace lamina
