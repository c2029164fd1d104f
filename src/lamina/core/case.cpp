#include "lamina/core/case.hpp"

namespace lamina {

std::string to_string(Symmetry s) {
  switch (s) {
    case Symmetry::full:
      return "full";
    case Symmetry::half:
      return "half";
    case Symmetry::quarter:
      return "quarter";
  }
  return "?";
}
std::string to_string(KernelKind k) {
  return k == KernelKind::cubic_spline ? "cubic_spline" : "wendland_c2";
}
std::string to_string(DensityForm f) {
  return f == DensityForm::velocity_gradient ? "velocity_gradient" : "continuity";
}
std::string to_string(EnergyForm f) { return f == EnergyForm::pair ? "pair" : "strain_rate"; }
std::string to_string(Integrator) { return "leapfrog"; }
std::string to_string(ViscositySpeed v) {
  return v == ViscositySpeed::directional ? "directional" : "largest";
}
std::string to_string(ArtificialStressMean m) {
  return m == ArtificialStressMean::particle ? "particle" : "none";
}
std::string to_string(InterlayerPlacement p) {
  return p == InterlayerPlacement::between_angles ? "between_angles" : "every_interface";
}
std::string to_string(DelaminationStrengths d) {
  return d == DelaminationStrengths::interlayer ? "interlayer" : "ply";
}

}  // namespace lamina
