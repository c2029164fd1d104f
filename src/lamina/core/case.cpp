#include "lamina/core/case.hpp"

namespace lamina {

std::string to_string(Symmetry s) {
  switch (s) {
    case Symmetry::full: return "full";
    case Symmetry::half: return "half";
    case Symmetry::quarter: return "quarter";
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

}  // namespace lamina
