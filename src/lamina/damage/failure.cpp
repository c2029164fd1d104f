#include "lamina/damage/failure.hpp"

namespace lamina {

DegradationModel make_degradation(const EngineeringConstants& intact, const Degradation& factors,
                                  bool ply) {
  DegradationModel d{.intact = intact, .factors = factors};
  constexpr std::size_t fibre_modes = DamageMode::fiber_tension | DamageMode::fiber_compression;
  for (std::size_t f = 0; f < d.compression_only.size(); ++f) {
    // Where Table 4 is silent (docs/numerics.md, "Debris"): a fully failed
    // ply particle carries compression only, and a ply particle with broken
    // fibres keeps its density; both only for the plies.
    d.compression_only[f] = ply && factors.failed_ply_compression_only &&
                            fully_failed_ply(static_cast<std::uint8_t>(f));
    d.density_floor[f] =
        d.compression_only[f] || (ply && factors.failed_fiber_density_floor && (f & fibre_modes));
  }
  return d;
}

}  // namespace lamina
