#pragma once
/// The orthotropic strength model with the nonlinear in-plane shear of
/// Yashiro et al., Appendix (Eq. 7; case key laminate.nonlinear_shear, for
/// the plies): the shears 12 and 31 follow the tangent of Eq. 7 while
/// |gamma| exceeds its largest value so far, and its initial stiffness below
/// that (unloading and reloading). The tangent replaces G12 in proportion to
/// the damage state's C66 / G12, so a matrix degradation (Table 4) still
/// applies.
#include <cmath>
#include <cstdint>

#include "lamina/materials/orthotropic.hpp"
#include "lamina/materials/orthotropic_update.hpp"
#include "lamina/materials/strength.hpp"

namespace lamina {

struct NonlinearShearStrength {
  static constexpr bool material_axes = true;
  OrthotropicStrength linear;  ///< the stiffness per damage state (Eq. 1 with Table 4)
  double g12 = 0.0;            ///< the intact G12 (Table 1) that Eq. 7's tangent stands for
  /// Eq. 7's tangent at gamma = 0 (5.496 GPa), used while unloading.
  double initial_tangent = nonlinear_shear_tangent(0.0);

  StrengthStep step(const StrengthState& state, const Mat3& l, double dt,
                    std::uint8_t flags) const {
    // First the linear step (Eq. 1) with this damage state's stiffness ...
    const Stiffness& c = linear.stiffness[flags];
    const OrthotropicStep r = orthotropic_step(c, state.axes, state.stress, l, dt);
    StrengthStep next{r.axes, r.stress};
    const Sym3& d = r.strain_rate;
    // ... then the in-plane shears 12 and 31 take Eq. 7's tangent instead of
    // C66 and C55 (history: gamma_12, gamma_31, then their largest |values|).
    auto& g = state.history;
    const double ratio = c[5][5] / g12;
    for (int comp = 0; comp < 2; ++comp) {
      const double rate = 2.0 * (comp == 0 ? d.xy : d.xz);  // engineering shear rate
      g[comp] += dt * rate;
      const bool loading = std::abs(g[comp]) >= g[2 + comp];
      if (loading) g[2 + comp] = std::abs(g[comp]);
      const double tangent = loading ? nonlinear_shear_tangent(g[comp]) : initial_tangent;
      (comp == 0 ? next.stress.xy : next.stress.xz) +=
          dt * (ratio * tangent - c[comp == 0 ? 5 : 4][comp == 0 ? 5 : 4]) * rate;
    }
    return next;
  }
  bool keeps_density(std::uint8_t flags) const { return linear.keeps_density(flags); }
  double shear_wave_modulus() const { return 0.0; }
};

static_assert(StrengthModel<NonlinearShearStrength>);

}  // namespace lamina
