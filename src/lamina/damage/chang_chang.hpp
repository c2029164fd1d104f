#pragma once
/// The modified Chang-Chang failure criteria of Yashiro et al. (section 3.2,
/// Eqs. 3-6, Tables 3-4; docs/physics.md 5) and the degradation that follows a
/// mode's first onset. Everything here works on one particle's stress in its
/// material frame (axes 1 fibre, 2 transverse, 3 thickness; Sym3 xx = s11,
/// yy = s22, zz = s33, yz = s23, xz = s31 = s13, xy = s12) and allocates nothing.
#include <array>
#include <cstdint>
#include <string>
#include <string_view>

#include "lamina/core/case.hpp"
#include "lamina/core/tensor.hpp"
#include "lamina/materials/orthotropic.hpp"

namespace lamina {

/// Which failure criteria a material is judged by (docs/physics.md 5; the
/// case key `damage` of an orthotropic or a Johnson-Cook material).
enum class DamageRole {
  none,          ///< no damage
  ply,           ///< fibre and matrix modes, Yashiro et al. Eqs. 3-5
  interlayer,    ///< delamination only, Eq. 6
  johnson_cook,  ///< ductile failure, Johnson & Cook 1985 (damage/johnson_cook_failure.hpp)
};
/// "none", "ply", "interlayer", "johnson_cook": the case values.
std::string to_string(DamageRole r);

/// Ply strengths, Pa (Yashiro et al., Table 3a): the one place Table 3a is
/// written; the library's T700S/#2521R takes these defaults.
struct PlyStrengths {
  double fiber_tension = 2100e6;          ///< FLt, Table 3a
  double fiber_compression = 1500e6;      ///< FLc, Table 3a
  double transverse_tension = 84e6;       ///< FTt, Table 3a
  double transverse_compression = 248e6;  ///< FTc, Table 3a
  double fiber_shear = 450e6;             ///< FLTf (fibre criterion, Eq. 3), Table 3a
  double longitudinal_shear = 400e6;      ///< FLTs (matrix criteria, Eqs. 4-5), Table 3a
  double transverse_shear = 400e6;        ///< FTTs (Eq. 4), Table 3a

  /// The case keys of the seven, in this order (setup/case_schema.cpp).
  static constexpr std::array<std::string_view, 7> keys = {
      "fiber_tension_strength",      "fiber_compression_strength",
      "transverse_tension_strength", "transverse_compression_strength",
      "fiber_shear_strength",        "longitudinal_shear_strength",
      "transverse_shear_strength"};
  /// Every strength zero: "not given", what a material without a base starts
  /// from in a case (the reader then asks for all seven before a ply role).
  static constexpr PlyStrengths not_given() { return {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0}; }
  /// Empty when every strength is positive and finite, else what is wrong.
  std::string validate() const;
  bool operator==(const PlyStrengths&) const = default;
};

/// Interlaminar-layer strengths, Pa (Yashiro et al., Table 3b): the one place
/// Table 3b is written; the library's epoxy takes these defaults.
struct InterlayerStrengths {
  double tension = 90e6;       ///< FEt, Table 3b
  double compression = 150e6;  ///< FEc, Table 3b (used only by the optional compressive check)
  double shear = 50e6;         ///< FEs, Table 3b

  /// The case keys of the three (setup/case_schema.cpp).
  static constexpr std::array<std::string_view, 3> keys = {
      "tension_strength", "compression_strength", "shear_strength"};
  /// Every strength zero: "not given" (PlyStrengths::not_given()).
  static constexpr InterlayerStrengths not_given() { return {0.0, 0.0, 0.0}; }
  /// Empty when every strength is positive and finite, else what is wrong.
  std::string validate() const;
  bool operator==(const InterlayerStrengths&) const = default;
};

/// Damage modes as bit flags of a particle's permanent damage state.
enum DamageMode : std::uint8_t {
  fiber_tension = 1,
  fiber_compression = 2,
  matrix_cracking = 4,
  matrix_crushing = 8,
  delamination = 16,
};
inline constexpr int damage_mode_count = 5;

/// The flag of mode `index` (0 fiber_tension ... 4 delamination).
constexpr std::uint8_t damage_mode_flag(int index) {
  return static_cast<std::uint8_t>(1u << index);
}

/// "fiber_tension", "fiber_compression", "matrix_cracking", "matrix_crushing",
/// "delamination" for index 0..4 (the output keys); "" for any other index.
std::string_view damage_mode_name(int index);

/// The name as a reader sees it on maps and pages: "fiber tension" ...
/// "delamination" (underscores as spaces).
std::string damage_mode_label(int index);

/// One criterion's left-hand side and the part of it that its shear terms
/// contribute; shear / value is the shear share of the paper's Fig. 7.
struct CriterionValue {
  double value = 0.0;
  double shear = 0.0;
};

/// The ply criteria at one stress state.
struct PlyCriteria {
  CriterionValue fiber;             ///< Eq. 3
  bool fiber_tension_side = true;   ///< s11 >= 0: FL = FLt and a failure is fibre tension
  CriterionValue matrix;            ///< Eq. 4 if matrix_tension_side, else Eq. 5
  bool matrix_tension_side = true;  ///< s22 >= 0 (s22 = 0 counts as cracking)
};

/// Yashiro et al., Eqs. 3-5 on the material-frame stress s:
/// fibre (Eq. 3): (s11/FL)^2 + (s12^2 + s13^2)/FLTf^2, FL = FLt if s11 >= 0 else FLc;
/// matrix cracking (Eq. 4, s22 >= 0): (s22/FTt)^2 + (s12/FLTs)^2 + (s23/FTTs)^2;
/// matrix crushing (Eq. 5, s22 < 0):
///   1/4 (-s22/FLTs)^2 + FTc s22 / (4 FLTs^2) - s22/FTc + (s12/FLTs)^2
/// (docs/physics.md 5; equals 1 at s22 = -FTc without shear). The shear parts are
/// the s12, s13, s23 terms. A mode is reached when its value is >= 1.
PlyCriteria ply_criteria(const Sym3& s, const PlyStrengths& strengths);

/// Yashiro et al., Eq. 6: (s33/tension)^2 + (s23/shear_23)^2 + (s31/shear_31)^2,
/// the first term dropped if s33 < 0; with compressive_check, a compressive
/// s33 contributes (s33/compression)^2 instead (docs/physics.md 5, choice; off by
/// default). The shear part is the s23 and s31 terms. s33, s23^2 + s31^2 and
/// hence the value (for shear_23 = shear_31) do not change under a rotation
/// about axis 3, so ply and laminate frames give the same answer.
CriterionValue delamination_criterion(const Sym3& s, double tension, double shear_23,
                                      double shear_31, bool compressive_check, double compression);

/// Everything that selects the delamination criterion of an interlayer.
struct DelaminationSettings {
  InterlayerStrengths interlayer{};  ///< Table 3b
  PlyStrengths ply{};                ///< Table 3a, used with DelaminationStrengths::ply
  DelaminationStrengths strengths = DelaminationStrengths::interlayer;
  /// Add (s33/FEc)^2 for compressive s33 (with the ply strengths: FTc); not in Eq. 6.
  bool compressive_check = false;
};

/// Eq. 6 with the strengths that `choice` selects: interlayer FEt, FEs, FEs
/// (compression FEc), or ply FTt, FTTs for s23, FLTs for s31 (compression FTc).
CriterionValue delamination_criterion(const Sym3& s, const InterlayerStrengths& interlayer,
                                      const PlyStrengths& ply, DelaminationStrengths choice,
                                      bool compressive_check);
/// The same with the settings in one aggregate.
CriterionValue delamination_criterion(const Sym3& s, const DelaminationSettings& settings);

/// Stiffness degradation factors (Yashiro et al., Table 4; fitted by the
/// authors to allow "stress recovery"): the one place Table 4 is written. A
/// material's factors are case keys (`*_degradation`); the three choices
/// below come from [laminate] (make_material sets them). Each factor multiplies its moduli from
/// the mode's onset on; factors of different reached modes that act on the
/// same modulus multiply together (fibre tension and compression: E1 x 0.07 x
/// 0.14; cracking and crushing: E2 x 0.2 x 0.4), each applied once however
/// long the mode stays.
struct Degradation {
  double fiber_tension_e1 = 0.07;      ///< E1, Table 4
  double fiber_compression_e1 = 0.14;  ///< E1, Table 4
  double matrix_cracking = 0.2;        ///< E2, G12, G23, Table 4
  double matrix_crushing = 0.4;        ///< E2, G12, G23, Table 4
  double delamination_e = 0.0;         ///< interlayer E (hence G), Table 4
  /// Choice, off by default (case key laminate.matrix_degrades_e3_g13): the
  /// matrix modes also degrade E3 with E2 and G13 with G12. Table 4 lists
  /// E2, G12 and G23 only, and false degrades exactly those three. (The
  /// paper's compliance, Eq. 2, writes S33 = 1/E2 and S55 = 1/G12, so one may
  /// read "E2, G12" as covering E3 and G13 too; that reading removes the
  /// crater's through-thickness support and is offered, not the default.)
  bool matrix_degrades_e3_g13 = false;
  /// Choice where Table 4 is silent, on by default (case key
  /// laminate.failed_ply_compression_only): a ply particle that has reached
  /// every ply mode (fully_failed_ply()) carries compression only;
  /// see keep_compression_only(). false gives Table 4's residual stiffness in
  /// tension too.
  bool failed_ply_compression_only = LaminateSpec{}.failed_ply_compression_only;
  /// Choice where the paper is silent, on by default (case key
  /// laminate.failed_fiber_density_floor): a ply particle with a fibre mode
  /// reached keeps its density at or above rho0 (or its value at failure);
  /// its stress still follows Table 4 (solver/material_update.hpp).
  bool failed_fiber_density_floor = LaminateSpec{}.failed_fiber_density_floor;
  /// With laminate.matrix_cracks_open (not a key of its own): a matrix-cracked
  /// ply particle, whose pairs across its crack are cut, keeps its density
  /// at or above rho0 (or its value at cracking), as a broken-fibre one does
  /// (docs/laminate.md, "Matrix cracks that open").
  bool open_crack_density_floor = LaminateSpec{}.matrix_cracks_open;

  /// The case keys of the five factors, in this order (setup/case_schema.cpp).
  static constexpr std::array<std::string_view, 5> keys = {
      "fiber_tension_degradation", "fiber_compression_degradation", "matrix_cracking_degradation",
      "matrix_crushing_degradation", "delamination_degradation"};
  /// Empty when every factor is in [0, 1], else what is wrong.
  std::string validate() const;
  bool operator==(const Degradation&) const = default;
};

/// The engineering constants after the modes in `flags`.
/// Moduli: each direction's factor is the product of the factors of its
/// reached modes (Table 4). Poisson ratios (choice, the paper is silent): the
/// per-direction factors keep the coupling compliances S_ij = -nu_ij/E_i
/// unchanged, i.e. nu_ij -> f_i nu_ij, as in Matzenmiller, Lubliner & Taylor
/// (1995) and the usual ply-discount damage laws; only the diagonal of S
/// grows, so S stays positive definite for any factor in (0, 1]. (Keeping
/// the ratios instead makes S indefinite for Table 1 after fibre tension and
/// compression together.) Delamination scales the whole set uniformly (nu
/// unchanged), as an isotropic E x factor does. A zero factor gives a zero
/// modulus (and nu_ij = 0); such a set fails validate(), use degraded_stiffness().
EngineeringConstants degraded(const EngineeringConstants& intact, std::uint8_t flags,
                              const Degradation& degradation);

/// The stiffness after the modes in `flags`: stiffness_matrix(degraded(...))
/// when every factor is positive; the exact limit otherwise: a zero normal
/// factor removes that row and column (the rest is the inverse of the
/// remaining block of S), a zero shear factor zeroes that shear term, and
/// delamination with factor 0 (Table 4) gives the zero matrix.
Stiffness degraded_stiffness(const EngineeringConstants& intact, std::uint8_t flags,
                             const Degradation& degradation);

/// degraded_stiffness() for every flag combination, indexed by flags (0..31):
/// built once per material so the solver looks the stiffness up per particle.
std::array<Stiffness, 32> degraded_stiffness_table(const EngineeringConstants& intact,
                                                   const Degradation& degradation);

/// s with the components of Table 4 set to zero for the modes in
/// `newly_reached`: fibre tension or compression all six; matrix cracking s22
/// and s12; matrix crushing s22; delamination s33, s23, s31.
Sym3 zero_stresses(const Sym3& s, std::uint8_t newly_reached);

/// The complementary energy density 1/2 s : S : s, J/m3, with the compliance
/// S of the state `flags` (degraded() of `intact`). Directions whose modulus
/// is zero (infinite compliance; their stress is zero there) are left out.
double complementary_energy(const Sym3& s, const EngineeringConstants& intact, std::uint8_t flags,
                            const Degradation& degradation);

/// A ply particle has reached every ply mode (fibre tension and compression,
/// matrix cracking and crushing): the criteria have nothing left to judge in
/// it (evaluate_ply returns at once). The narrowest reading of "fully failed":
/// one fibre and one matrix mode would do for tension, but the paper fitted
/// Table 4's residual moduli to its experiments with them carrying stress,
/// and taking tension from every particle with one of each changed the
/// coarse 600 m/s case far more (residual velocity +50 %, delaminated area
/// -37 %) than this does (+7 %, +2 %); docs/numerics.md, "Debris".
constexpr bool fully_failed_ply(std::uint8_t flags) {
  constexpr std::uint8_t all =
      fiber_tension | fiber_compression | matrix_cracking | matrix_crushing;
  return (flags & all) == all;
}

/// A fully failed ply particle's stress (material frame) made compression
/// only: the shears are zeroed and each normal stress is clamped at zero from
/// above, so the result is negative semi-definite. Table 4 keeps residual
/// moduli so that broken material can load up again ("stress recovery"); in
/// compression it still does, but in tension those moduli let a particle whose
/// fibres and matrix are both broken pull with several GPa while it separates
/// into debris (at 1200 m/s a top-ply particle held 5 GPa at an eighth of its
/// density; docs/numerics.md). A fully damaged solid keeps compression and
/// loses tension and shear, as in Benz & Asphaug (1995, Comput. Phys. Commun.
/// 87, 253) for fully damaged rock. Returns the complementary energy density
/// removed (J/m3, the compliance of `flags`), for the damage_released diagnostic.
double keep_compression_only(Sym3& material_stress, const EngineeringConstants& intact,
                             std::uint8_t flags, const Degradation& degradation);

/// What one damage evaluation of one particle did.
struct DamageUpdate {
  std::uint8_t newly_reached = 0;  ///< modes reached at this evaluation
  /// The complementary energy density 1/2 s:S:s removed by the zeroing, J/m3,
  /// with the compliance before this degradation. Signed: after a partial
  /// zeroing (matrix modes, delamination) Poisson coupling can make it
  /// slightly negative; the energy balance needs the signed value.
  double released_energy_density = 0.0;
};

/// The judging half of evaluate_ply: the modes not yet in `flags` that the
/// material-frame stress `judged` reaches (Eqs. 3-5, as evaluate_ply judges
/// them), with shear_share_out[mode index] written for each; nothing else
/// changes. The solver judges on a stress other than the one it degrades
/// with laminate.failure_stress = "kernel_average" (solver/failure_stress.hpp).
std::uint8_t judge_ply(const Sym3& judged, std::uint8_t flags, const PlyStrengths& strengths,
                       float shear_share_out[damage_mode_count]);

/// The judging half of evaluate_interlayer: DamageMode::delamination where
/// `flags` lacks it and `judged` reaches Eq. 6 (shear_share_out[4] written),
/// else 0.
std::uint8_t judge_interlayer(const Sym3& judged, std::uint8_t flags,
                              const DelaminationSettings& settings,
                              float shear_share_out[damage_mode_count]);

/// The applying half of evaluate_ply and evaluate_interlayer: zero the
/// Table 4 components of the modes in `newly` (zero_stresses) in `stress`,
/// add them to `flags`, and report the complementary energy the zeroing
/// released, with the compliance before this degradation. Nothing for
/// newly = 0.
DamageUpdate apply_damage(Sym3& stress, std::uint8_t& flags, std::uint8_t newly,
                          const EngineeringConstants& intact, const Degradation& degradation);

/// One ply particle's damage step, called every step on its material-frame
/// stress (docs/physics.md 5). Every mode not yet in `flags` is judged on the
/// stress as it comes in (Eqs. 3-5; fibre tension or compression by the sign
/// of s11, matrix cracking or crushing by the sign of s22); the modes whose
/// value is >= 1 are added to `flags` (permanently), the stress components of
/// Table 4 of all of them are zeroed once, and shear_share_out[mode index] is
/// set to that criterion's shear / value (other entries are left as they
/// are). Modes already in `flags` are not judged again, but the flags are
/// independent: a particle with fibre tension failure can later reach fibre
/// compression (and the two E1 factors then multiply), likewise cracking and
/// crushing. After this call the caller uses degraded_stiffness(intact,
/// flags, degradation) (or the table) when newly_reached != 0.
DamageUpdate evaluate_ply(Sym3& material_stress, std::uint8_t& flags, const PlyStrengths& strengths,
                          const EngineeringConstants& intact, const Degradation& degradation,
                          float shear_share_out[damage_mode_count]);

/// One interlaminar particle's damage step (Eq. 6 only; "Eq. (6) is applied
/// only to particles in the interlaminar layer", section 3.2): on first
/// reaching delamination, s33, s23 and s31 are zeroed, the flag set and
/// shear_share_out[4] written; `intact` is the layer's (epoxy) set.
DamageUpdate evaluate_interlayer(Sym3& stress, std::uint8_t& flags,
                                 const DelaminationSettings& settings,
                                 const EngineeringConstants& intact, const Degradation& degradation,
                                 float shear_share_out[damage_mode_count]);

}  // namespace lamina
