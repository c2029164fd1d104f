#pragma once
/// Orthotropic linear elasticity of a CFRP ply in rate form (docs/physics.md 4.1;
/// Yashiro et al., Eqs. 1-2 and Table 1), the isotropic interlaminar layer
/// (docs/physics.md 4.2) and the optional nonlinear in-plane shear law of the
/// paper's Appendix (Eq. 7).
///
/// Voigt order throughout: 11, 22, 33, 23, 31, 12 (Yashiro et al., Eq. 1),
/// with ENGINEERING shear strains (gamma_23 = 2 eps_23, ...), so that the
/// stiffness is C = S^-1 with C44 = G23, C55 = G13, C66 = G12. Sym3 holds
/// tensor components; stress_rate() does the factor 2 for the strain side.
#include <array>
#include <string>
#include <string_view>

#include "lamina/core/tensor.hpp"

namespace lamina {

/// The nine engineering constants of an orthotropic material in its own axes
/// 1 (fibre), 2 (transverse, in plane), 3 (through thickness); SI (Pa).
/// nu_ij is the major Poisson ratio: the compliance term is S_ij = -nu_ij / E_i.
/// A transversely isotropic ply (the paper's Eq. 2) has e3 = e2, g13 = g12,
/// nu13 = nu12.
struct EngineeringConstants {
  double e1 = 0.0, e2 = 0.0, e3 = 0.0;
  double g12 = 0.0, g13 = 0.0, g23 = 0.0;
  double nu12 = 0.0, nu13 = 0.0, nu23 = 0.0;

  bool operator==(const EngineeringConstants&) const = default;

  /// An isotropic material: all three E equal, G = E / (2 (1 + nu)).
  static constexpr EngineeringConstants isotropic(double e, double nu) {
    const double g = e / (2.0 * (1.0 + nu));
    return {e, e, e, g, g, g, nu, nu, nu};
  }

  /// Empty when usable; otherwise what is wrong: every modulus must be
  /// positive and finite and the compliance of docs/physics.md 4.1 positive
  /// definite (for an isotropic set: -1 < nu < 0.5; for Table 1:
  /// nu12^2 < E1/E2 and the 3x3 determinant condition). Degraded sets with a
  /// zero modulus are refused here; use degraded_stiffness() (damage/) for them.
  std::string validate() const;
};

/// The 6x6 stiffness (or compliance) in the Voigt order above, row-major.
using Stiffness = std::array<std::array<double, 6>, 6>;

/// The parameters of the orthotropic strength model (case keys e1 ... nu23
/// of a `model = "orthotropic"` material): a transversely isotropic set about
/// axis 1 (Yashiro et al., Table 1 and Eq. 2: E3 = E2, G13 = G12, nu13 = nu12),
/// Pa. No defaults: a material gives its own or takes a library base.
struct OrthotropicElastic {
  static constexpr std::string_view name = "orthotropic";  ///< the case value of `model`
  /// The model it builds (OrthotropicStrength) carries the whole stress in material axes.
  static constexpr bool material_axes = true;
  /// Its case keys (the schema takes them from here).
  static constexpr std::array<std::string_view, 6> keys = {"e1",  "e2",   "g12",
                                                           "g23", "nu12", "nu23"};
  double e1 = 0.0, e2 = 0.0, g12 = 0.0, g23 = 0.0;  ///< Pa
  double nu12 = 0.0, nu23 = 0.0;

  /// The nine constants, E3 = E2, G13 = G12, nu13 = nu12 (Eq. 2).
  constexpr EngineeringConstants constants() const {
    return {.e1 = e1,
            .e2 = e2,
            .e3 = e2,
            .g12 = g12,
            .g13 = g12,
            .g23 = g23,
            .nu12 = nu12,
            .nu13 = nu12,
            .nu23 = nu23};
  }
  /// An isotropic layer in this model: E1 = E2 = E, G = E / (2 (1 + nu)).
  static constexpr OrthotropicElastic isotropic(double e, double nu) {
    const double g = e / (2.0 * (1.0 + nu));
    return {.e1 = e, .e2 = e, .g12 = g, .g23 = g, .nu12 = nu, .nu23 = nu};
  }
  /// Empty when usable, else what is wrong (EngineeringConstants::validate()).
  std::string validate() const { return constants().validate(); }

  bool operator==(const OrthotropicElastic&) const = default;
};

/// T700S/#2521R, Yashiro et al., Table 1 (rho 1600 kg/m3 is the material's,
/// not part of this set): the one place these numbers are written. The
/// paper's Eq. 2 is transversely isotropic in the compliance terms (S22 =
/// S33, S55 = S66, S12 = S13) but keeps its own G23: 3.8 GPa, not E2 / (2 (1 +
/// nu23)) = 3.57 GPa.
inline constexpr OrthotropicElastic t700s_2521r_elastic() {
  return {.e1 = 139e9,    // Table 1
          .e2 = 9.85e9,   // Table 1 (= E3, Eq. 2: S33 = 1/E2)
          .g12 = 5.25e9,  // Table 1 (= G13, Eq. 2: S55 = S66 = 1/G12)
          .g23 = 3.8e9,   // Table 1
          .nu12 = 0.25,   // Table 1 (= nu13, Eq. 2: S13 = S12)
          .nu23 = 0.38};  // Table 1
}
/// Table 1 as nine constants.
inline constexpr EngineeringConstants t700s_2521r_constants() {
  return t700s_2521r_elastic().constants();
}

/// The interlaminar layer's epoxy: E 2.65 GPa, nu 0.36 (Yashiro et al.,
/// section 3.1; docs/physics.md 4.2), computed like the plies.
inline constexpr OrthotropicElastic epoxy_elastic() {
  return OrthotropicElastic::isotropic(2.65e9, 0.36);
}
inline constexpr EngineeringConstants epoxy_constants() { return epoxy_elastic().constants(); }

/// The compliance S of docs/physics.md 4.1 (Yashiro et al., Eq. 2), generalised to
/// nine constants: S11 = 1/E1, S22 = 1/E2, S33 = 1/E3, S12 = -nu12/E1,
/// S13 = -nu13/E1, S23 = -nu23/E2, S44 = 1/G23, S55 = 1/G13, S66 = 1/G12.
/// Requires positive moduli (validate()).
Stiffness compliance_matrix(const EngineeringConstants& c);

/// C = S^-1 (Yashiro et al., Eq. 1 solved for the stress rate). Requires a
/// set that passes validate(); with Table 1 it gives C11 141.0, C22 = C33
/// 11.63, C12 = C13 4.03, C23 4.49 GPa (docs/physics.md 4.1).
Stiffness stiffness_matrix(const EngineeringConstants& c);

/// sigma_dot = C : D in Voigt form (Yashiro et al., Eq. 1): the tensor shear
/// rates of D are turned into engineering rates (2 D_23, 2 D_31, 2 D_12).
/// Both tensors are in the frame in which C is given.
Sym3 stress_rate(const Stiffness& c, const Sym3& strain_rate);

/// The 6x6 product a b (used for S C = I checks and frame changes).
Stiffness multiply(const Stiffness& a, const Stiffness& b);

/// The stiffness in laminate axes of a material whose axes 1, 2, 3 are the
/// columns of q (C_ijkl = q_ip q_jq q_kr q_ls C'_pqrs), by the Bond matrix M of
/// the stress transformation: C = M C' M^T.
Stiffness rotate_stiffness(const Stiffness& material, const Mat3& q);

/// Quasi-longitudinal (fastest) plane-wave speed along `direction`, m/s: the
/// square root of the largest eigenvalue of the Christoffel tensor
/// Gamma_ik = C_ijkl n_j n_l divided by rho. `global` must be in the same axes
/// as `direction` (rotate_stiffness()); `direction` need not be unit length.
/// Along the fibre of Table 1 this is sqrt(C11 / rho) = 9.39 km/s.
double longitudinal_wave_speed(const Stiffness& global, double rho, Vec3 direction);

/// The rotation whose columns are the material axes 1, 2, 3 of a ply at
/// `angle_deg` in laminate coordinates: the fibre axis turned by the angle
/// about z from x (docs/physics.md 1), axis 3 = z.
Mat3 ply_axes(double angle_deg);

/// Nonlinear in-plane shear stress (Yashiro et al., Appendix, Eq. 7, after
/// Wisnom and Haberle): tau = 71.41 + 3.66 g - 91.52 exp(-g) + 20.11 exp(-2 g)
/// with tau in MPa and g the engineering shear strain in percent. Here gamma
/// is the engineering shear strain as a fraction and the result is in Pa; the
/// curve is applied to |gamma| and given gamma's sign (tau is odd). tau(0) = 0
/// to the printed digits.
double nonlinear_shear_stress(double gamma);

/// d tau / d gamma of nonlinear_shear_stress(), Pa (even in gamma). The
/// initial tangent is 3.66 + 91.52 - 2 x 20.11 = 54.96 MPa per percent =
/// 5.496 GPa, 4.7 % above G12 = 5.25 GPa of Table 1 ("almost the same as the
/// in-plane shear modulus", Appendix); asymptotically 0.366 GPa.
double nonlinear_shear_tangent(double gamma);

}  // namespace lamina
