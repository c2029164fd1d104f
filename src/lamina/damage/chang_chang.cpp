#include "lamina/damage/chang_chang.hpp"

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <utility>

namespace lamina {
namespace {

constexpr std::string_view mode_names[damage_mode_count] = {
    "fiber_tension", "fiber_compression", "matrix_cracking", "matrix_crushing", "delamination"};

constexpr int fiber_tension_index = 0;
constexpr int fiber_compression_index = 1;
constexpr int matrix_cracking_index = 2;
constexpr int matrix_crushing_index = 3;
constexpr int delamination_index = 4;

std::string check_positive(std::initializer_list<std::pair<const char*, double>> values) {
  for (const auto& [name, v] : values) {
    if (!std::isfinite(v) || v <= 0.0) return std::string(name) + " must be a positive strength";
  }
  return "";
}

/// The factor on each Voigt direction (11, 22, 33, 23, 31, 12) for the modes
/// in `flags`, and the uniform (delamination) factor on everything.
struct Factors {
  double direction[6] = {1.0, 1.0, 1.0, 1.0, 1.0, 1.0};
  double uniform = 1.0;
};

Factors factors(std::uint8_t flags, const Degradation& d) {
  Factors f;
  double e1 = 1.0, matrix = 1.0;
  if (flags & fiber_tension) e1 *= d.fiber_tension_e1;          // Table 4
  if (flags & fiber_compression) e1 *= d.fiber_compression_e1;  // Table 4
  if (flags & matrix_cracking) matrix *= d.matrix_cracking;     // Table 4
  if (flags & matrix_crushing) matrix *= d.matrix_crushing;     // Table 4
  const double follow = d.matrix_degrades_e3_g13 ? matrix : 1.0;
  f.direction[0] = e1;                                     // E1
  f.direction[1] = matrix;                                 // E2
  f.direction[2] = follow;                                 // E3
  f.direction[3] = matrix;                                 // G23
  f.direction[4] = follow;                                 // G13
  f.direction[5] = matrix;                                 // G12
  if (flags & delamination) f.uniform = d.delamination_e;  // Table 4: interlayer E x 0
  return f;
}

/// The degraded normal compliance block; only meaningful for positive factors.
Mat3 degraded_normal_compliance(const EngineeringConstants& c, const Factors& f) {
  const Stiffness s = compliance_matrix(c);
  Mat3 n;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      // Off-diagonal compliance held (see degraded()), diagonal / f_i.
      n.m[i][j] = i == j ? s[i][i] / (f.direction[i] * f.uniform) : s[i][j] / f.uniform;
    }
  return n;
}

}  // namespace

std::string to_string(DamageRole r) {
  switch (r) {
    case DamageRole::none:
      return "none";
    case DamageRole::ply:
      return "ply";
    case DamageRole::interlayer:
      return "interlayer";
    case DamageRole::johnson_cook:
      return "johnson_cook";
  }
  return "?";
}

std::string PlyStrengths::validate() const {
  return check_positive({{"fiber_tension", fiber_tension},
                         {"fiber_compression", fiber_compression},
                         {"transverse_tension", transverse_tension},
                         {"transverse_compression", transverse_compression},
                         {"fiber_shear", fiber_shear},
                         {"longitudinal_shear", longitudinal_shear},
                         {"transverse_shear", transverse_shear}});
}

std::string InterlayerStrengths::validate() const {
  return check_positive({{"tension", tension}, {"compression", compression}, {"shear", shear}});
}

std::string Degradation::validate() const {
  const std::pair<const char*, double> values[] = {{"fiber_tension_e1", fiber_tension_e1},
                                                   {"fiber_compression_e1", fiber_compression_e1},
                                                   {"matrix_cracking", matrix_cracking},
                                                   {"matrix_crushing", matrix_crushing},
                                                   {"delamination_e", delamination_e}};
  for (const auto& [name, v] : values) {
    if (!(v >= 0.0 && v <= 1.0)) return std::string(name) + " must be a factor in [0, 1]";
  }
  return "";
}

std::string_view damage_mode_name(int index) {
  if (index < 0 || index >= damage_mode_count) return "";
  return mode_names[index];
}

std::string damage_mode_label(int index) {
  std::string s(damage_mode_name(index));
  std::replace(s.begin(), s.end(), '_', ' ');
  return s;
}

PlyCriteria ply_criteria(const Sym3& s, const PlyStrengths& p) {
  const double s11 = s.xx, s22 = s.yy, s23 = s.yz, s13 = s.xz, s12 = s.xy;
  PlyCriteria r{};

  // Yashiro et al., Eq. 3: FL = FLt for s11 >= 0, else FLc.
  r.fiber_tension_side = s11 >= 0.0;
  const double fl = r.fiber_tension_side ? p.fiber_tension : p.fiber_compression;
  r.fiber.shear = (s12 * s12 + s13 * s13) / (p.fiber_shear * p.fiber_shear);
  r.fiber.value = (s11 / fl) * (s11 / fl) + r.fiber.shear;

  const double q12 = s12 / p.longitudinal_shear;
  r.matrix_tension_side = s22 >= 0.0;
  if (r.matrix_tension_side) {
    // Yashiro et al., Eq. 4 (matrix cracking).
    const double q23 = s23 / p.transverse_shear;
    r.matrix.shear = q12 * q12 + q23 * q23;
    const double q22 = s22 / p.transverse_tension;
    r.matrix.value = q22 * q22 + r.matrix.shear;
  } else {
    // Yashiro et al., Eq. 5 (matrix crushing), its second term simplified to
    // FTc s22 / (4 FLTs^2) as docs/physics.md 5 writes it.
    const double fc = p.transverse_compression, fs = p.longitudinal_shear;
    r.matrix.shear = q12 * q12;
    const double q = -s22 / fs;
    r.matrix.value = 0.25 * q * q + fc * s22 / (4.0 * fs * fs) - s22 / fc + r.matrix.shear;
  }
  return r;
}

CriterionValue delamination_criterion(const Sym3& s, double tension, double shear_23,
                                      double shear_31, bool compressive_check, double compression) {
  // Yashiro et al., Eq. 6; the s33 term is dropped for s33 < 0 (section 3.2),
  // or replaced by the optional compressive check (docs/physics.md 5).
  const double s33 = s.zz, q23 = s.yz / shear_23, q31 = s.xz / shear_31;
  CriterionValue r;
  r.shear = q23 * q23 + q31 * q31;
  double normal = 0.0;
  if (s33 >= 0.0) {
    normal = (s33 / tension) * (s33 / tension);
  } else if (compressive_check) {
    normal = (s33 / compression) * (s33 / compression);
  }
  r.value = normal + r.shear;
  return r;
}

CriterionValue delamination_criterion(const Sym3& s, const InterlayerStrengths& interlayer,
                                      const PlyStrengths& ply, DelaminationStrengths choice,
                                      bool compressive_check) {
  if (choice == DelaminationStrengths::ply) {
    // Eq. 6 as printed: FTt, FTTs (s23), FLTs (s31); FTc for the optional check.
    return delamination_criterion(s, ply.transverse_tension, ply.transverse_shear,
                                  ply.longitudinal_shear, compressive_check,
                                  ply.transverse_compression);
  }
  // Table 3b: FEt, FEs, FEs; FEc for the optional check.
  return delamination_criterion(s, interlayer.tension, interlayer.shear, interlayer.shear,
                                compressive_check, interlayer.compression);
}

CriterionValue delamination_criterion(const Sym3& s, const DelaminationSettings& settings) {
  return delamination_criterion(s, settings.interlayer, settings.ply, settings.strengths,
                                settings.compressive_check);
}

EngineeringConstants degraded(const EngineeringConstants& intact, std::uint8_t flags,
                              const Degradation& degradation) {
  const Factors f = factors(flags, degradation);
  const double* d = f.direction;
  const double u = f.uniform;
  EngineeringConstants c = intact;
  c.e1 *= d[0] * u;
  c.e2 *= d[1] * u;
  c.e3 *= d[2] * u;
  c.g23 *= d[3] * u;
  c.g13 *= d[4] * u;
  c.g12 *= d[5] * u;
  // S_ij = -nu_ij / E_i held by the per-direction factors (header: choice).
  c.nu12 *= d[0];
  c.nu13 *= d[0];
  c.nu23 *= d[1];
  return c;
}

Stiffness degraded_stiffness(const EngineeringConstants& intact, std::uint8_t flags,
                             const Degradation& degradation) {
  // Undamaged: exactly the intact stiffness, whatever the compiler contracts
  // into fused multiply-adds in the general path below.
  if (flags == 0) return stiffness_matrix(intact);
  const Factors f = factors(flags, degradation);
  Stiffness k{};
  if (f.uniform == 0.0) return k;  // delamination, Table 4: E x 0

  // Normal block: invert the rows and columns with a positive factor; the
  // others tend to zero as their compliance grows without bound.
  bool active[3];
  Factors safe = f;
  for (int i = 0; i < 3; ++i) {
    active[i] = f.direction[i] > 0.0;
    if (!active[i]) safe.direction[i] = 1.0;
  }
  Mat3 n = degraded_normal_compliance(intact, safe);
  for (int i = 0; i < 3; ++i) {
    if (active[i]) continue;
    for (int j = 0; j < 3; ++j) n.m[i][j] = n.m[j][i] = 0.0;
    n.m[i][i] = 1.0;
  }
  const Mat3 inv = inverse(n, determinant(n));
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      k[i][j] = active[i] && active[j] ? 0.5 * (inv.m[i][j] + inv.m[j][i]) : 0.0;
    }
  k[3][3] = intact.g23 * f.direction[3] * f.uniform;  // C44
  k[4][4] = intact.g13 * f.direction[4] * f.uniform;  // C55
  k[5][5] = intact.g12 * f.direction[5] * f.uniform;  // C66
  return k;
}

std::array<Stiffness, 32> degraded_stiffness_table(const EngineeringConstants& intact,
                                                   const Degradation& degradation) {
  std::array<Stiffness, 32> table{};
  for (int flags = 0; flags < 32; ++flags) {
    table[flags] = degraded_stiffness(intact, static_cast<std::uint8_t>(flags), degradation);
  }
  return table;
}

Sym3 zero_stresses(const Sym3& s, std::uint8_t newly_reached) {
  // Yashiro et al., Table 4, "stresses zeroed".
  if (newly_reached & (fiber_tension | fiber_compression)) return Sym3{};
  Sym3 r = s;
  if (newly_reached & matrix_cracking) r.yy = r.xy = 0.0;
  if (newly_reached & matrix_crushing) r.yy = 0.0;
  if (newly_reached & delamination) r.zz = r.yz = r.xz = 0.0;
  return r;
}

double complementary_energy(const Sym3& s, const EngineeringConstants& intact, std::uint8_t flags,
                            const Degradation& degradation) {
  const Factors f = factors(flags, degradation);
  if (f.uniform == 0.0) return 0.0;
  Factors safe = f;
  for (double& v : safe.direction) {
    if (v <= 0.0) v = 1.0;
  }
  const Mat3 n = degraded_normal_compliance(intact, safe);
  const double normal[3] = {s.xx, s.yy, s.zz};
  double w = 0.0;
  for (int i = 0; i < 3; ++i) {
    if (f.direction[i] <= 0.0) continue;
    for (int j = 0; j < 3; ++j) {
      if (f.direction[j] > 0.0) w += normal[i] * n.m[i][j] * normal[j];
    }
  }
  const double shear[3] = {s.yz, s.xz, s.xy};
  const double modulus[3] = {intact.g23, intact.g13, intact.g12};
  for (int k = 0; k < 3; ++k) {
    const double g = modulus[k] * f.direction[3 + k] * f.uniform;
    if (g > 0.0) w += shear[k] * shear[k] / g;
  }
  return 0.5 * w;
}

double keep_compression_only(Sym3& material_stress, const EngineeringConstants& intact,
                             std::uint8_t flags, const Degradation& degradation) {
  const Sym3 before = material_stress;
  Sym3 kept;
  kept.xx = std::min(before.xx, 0.0);
  kept.yy = std::min(before.yy, 0.0);
  kept.zz = std::min(before.zz, 0.0);
  material_stress = kept;
  return complementary_energy(before, intact, flags, degradation) -
         complementary_energy(kept, intact, flags, degradation);
}

DamageUpdate apply_damage(Sym3& stress, std::uint8_t& flags, std::uint8_t newly,
                          const EngineeringConstants& intact, const Degradation& degradation) {
  DamageUpdate update;
  if (newly == 0) return update;
  const Sym3 zeroed = zero_stresses(stress, newly);
  // With the compliance before this degradation (flags not yet updated).
  update.released_energy_density = complementary_energy(stress, intact, flags, degradation) -
                                   complementary_energy(zeroed, intact, flags, degradation);
  update.newly_reached = newly;
  stress = zeroed;
  flags = static_cast<std::uint8_t>(flags | newly);
  return update;
}

std::uint8_t judge_ply(const Sym3& judged, std::uint8_t flags, const PlyStrengths& strengths,
                       float shear_share_out[damage_mode_count]) {
  constexpr std::uint8_t ply_modes =
      fiber_tension | fiber_compression | matrix_cracking | matrix_crushing;
  if ((flags & ply_modes) == ply_modes) return 0;

  // All modes are judged on the incoming stress (and then zeroed together).
  const PlyCriteria c = ply_criteria(judged, strengths);
  std::uint8_t newly = 0;
  if (c.fiber.value >= 1.0) {
    const int index = c.fiber_tension_side ? fiber_tension_index : fiber_compression_index;
    const std::uint8_t mode = damage_mode_flag(index);
    if (!(flags & mode)) {
      newly |= mode;
      shear_share_out[index] = static_cast<float>(c.fiber.shear / c.fiber.value);
    }
  }
  if (c.matrix.value >= 1.0) {
    const int index = c.matrix_tension_side ? matrix_cracking_index : matrix_crushing_index;
    const std::uint8_t mode = damage_mode_flag(index);
    if (!(flags & mode)) {
      newly |= mode;
      shear_share_out[index] = static_cast<float>(c.matrix.shear / c.matrix.value);
    }
  }
  return newly;
}

std::uint8_t judge_interlayer(const Sym3& judged, std::uint8_t flags,
                              const DelaminationSettings& settings,
                              float shear_share_out[damage_mode_count]) {
  if (flags & delamination) return 0;
  const CriterionValue c = delamination_criterion(judged, settings);
  if (!(c.value >= 1.0)) return 0;
  shear_share_out[delamination_index] = static_cast<float>(c.shear / c.value);
  return delamination;
}

DamageUpdate evaluate_ply(Sym3& material_stress, std::uint8_t& flags, const PlyStrengths& strengths,
                          const EngineeringConstants& intact, const Degradation& degradation,
                          float shear_share_out[damage_mode_count]) {
  const std::uint8_t newly = judge_ply(material_stress, flags, strengths, shear_share_out);
  return apply_damage(material_stress, flags, newly, intact, degradation);
}

DamageUpdate evaluate_interlayer(Sym3& stress, std::uint8_t& flags,
                                 const DelaminationSettings& settings,
                                 const EngineeringConstants& intact, const Degradation& degradation,
                                 float shear_share_out[damage_mode_count]) {
  const std::uint8_t newly = judge_interlayer(stress, flags, settings, shear_share_out);
  return apply_damage(stress, flags, newly, intact, degradation);
}

}  // namespace lamina
