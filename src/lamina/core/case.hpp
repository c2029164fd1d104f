#pragma once
/// The resolved case: every setting of a run, in SI units, with every default
/// filled in. The case-file reader (io/case_reader) builds it and the writer
/// (io/case_writer) writes it back beside the results.
///
/// Defaults live here and in materials/library.cpp, each with its source
/// (physics.md section or the paper's table) beside it.
#include <array>
#include <map>
#include <optional>
#include <string>
#include <variant>
#include <vector>

namespace lamina {

enum class Symmetry { full, half, quarter };
enum class KernelKind { cubic_spline, wendland_c2 };
/// physics.md 3: density from -rho tr(L) (default) or the SPH continuity sum.
enum class DensityForm { velocity_gradient, continuity };
/// physics.md 3: internal energy from the exact pair form (default) or from
/// sigma : D with the corrected velocity gradient.
enum class EnergyForm { pair, strain_rate };
/// physics.md 3: leapfrog kick-drift-kick is the integrator.
enum class Integrator { leapfrog };

struct RunSettings {
  std::string name;               ///< shown in titles and summary.json "case"
  double end_time = 0.0;          ///< s, simulated time at which the run stops
  double output_interval = 0.0;   ///< s, between VTK frames and history rows
  double cfl = 0.3;               ///< physics.md 3: C in dt = C min h/(c+|v|)
  double acceleration_cfl = 0.0;  ///< 0: off; else dt <= C_a sqrt(h/|a|)
  long max_steps = 0;             ///< 0: unlimited; else stop after this many steps
  double progress_interval = 1.0; ///< s of wall time between progress lines

  bool operator==(const RunSettings&) const = default;
};

struct ModelSettings {
  double spacing = 0.0;                 ///< m, lattice spacing dp
  Symmetry symmetry = Symmetry::quarter;
  double smoothing_ratio = 1.2;         ///< physics.md 2: h = 1.2 dp (pinned by tests)
  KernelKind kernel = KernelKind::cubic_spline;
  double skin_ratio = 0.1;              ///< Verlet skin as a fraction of the support 2h

  bool operator==(const ModelSettings&) const = default;
};

struct SphSettings {
  double viscosity_alpha = 1.0;   ///< physics.md 3, Monaghan-Gingold alpha
  double viscosity_beta = 2.0;    ///< physics.md 3, Monaghan-Gingold beta
  bool artificial_stress = true;  ///< Monaghan 2000; Gray, Monaghan & Swift 2001
  double artificial_stress_epsilon = 0.3;
  double artificial_stress_exponent = 4.0;
  bool gradient_correction = true;  ///< Randles-Libersky / Bonet-Lok L = G M^-1
  double correction_min_determinant = 1e-3;  ///< det(M) below this: fall back to M = I
  DensityForm density = DensityForm::velocity_gradient;
  EnergyForm energy = EnergyForm::pair;
  Integrator integrator = Integrator::leapfrog;

  bool operator==(const SphSettings&) const = default;
};

/// Penalty contact between particles of different bodies (physics.md 6 choice):
/// a linear spring that acts only while two particles are closer than
/// distance_ratio x their mean spacing, and only pushes.
struct ContactSettings {
  double stiffness = 1.0;       ///< k = stiffness x M_max x d0 (M: plane-wave modulus)
  double distance_ratio = 1.0;  ///< d0 = distance_ratio x mean spacing
  /// Viscous damping of the normal approach as a fraction of the pair's
  /// critical damping 2 sqrt(k m_i m_j / (m_i + m_j)); its heat goes to the
  /// pair's internal energy. Off by default: with the explicit step the heat
  /// bookkeeping drifts once the ratio exceeds about 0.2 (docs/numerics.md).
  double damping = 0.0;

  bool operator==(const ContactSettings&) const = default;
};

/// Equation of state for the pressure (physics.md 4.3).
struct LinearEos {
  double bulk_modulus = 0.0;  ///< Pa; p = K (rho/rho0 - 1)

  bool operator==(const LinearEos&) const = default;
};
struct MieGruneisenEos {
  double sound_speed = 0.0;     ///< c0, m/s
  double gruneisen = 0.0;       ///< Gamma0
  double hugoniot_slope = 0.0;  ///< s (the paper's xi)

  bool operator==(const MieGruneisenEos&) const = default;
};
using EosSpec = std::variant<LinearEos, MieGruneisenEos>;

/// An isotropic hypoelastic solid with an EOS (physics.md 4.3).
struct MaterialSpec {
  std::string name;
  std::string description;   ///< where the values come from
  double density = 0.0;      ///< rho0, kg/m3
  double shear_modulus = 0.0;  ///< G, Pa (0: a fluid, as in the Hugoniot check)
  EosSpec eos = LinearEos{};

  bool operator==(const MaterialSpec&) const = default;
};

struct ProjectileSpec {
  std::string shape = "sphere";
  double diameter = 0.0;   ///< m
  double velocity = 0.0;   ///< m/s, speed toward the target (moves along -z)
  std::string material;    ///< a name in the library or in [materials]
  double gap = 0.0;        ///< m, surface-to-surface distance at t = 0

  bool operator==(const ProjectileSpec&) const = default;
};

struct TargetSpec {
  std::string shape = "plate";
  /// m, the whole plate (x, y, z); a quarter model builds its x, y >= 0 part.
  std::array<double, 3> size{};
  std::string material;
  double fixed_edge_width = 0.0;  ///< m; particles this close to a lateral edge are held

  bool operator==(const TargetSpec&) const = default;
};

struct OutputSettings {
  bool vtk = true;     ///< particles.pvd and one .vtu per output time
  bool history = true; ///< history.csv

  bool operator==(const OutputSettings&) const = default;
};

struct Case {
  std::string source;  ///< the file it came from ("" when built in code)
  RunSettings run;
  ModelSettings model;
  SphSettings sph;
  ContactSettings contact;
  ProjectileSpec projectile;
  TargetSpec target;
  OutputSettings output;
  /// Materials defined or overridden in the case file, by name; the library
  /// supplies the rest (materials/library.hpp). io/case_reader also copies in
  /// the library materials that the projectile and target use.
  std::map<std::string, MaterialSpec> materials;

  bool operator==(const Case&) const = default;
};

std::string to_string(Symmetry s);
std::string to_string(KernelKind k);
std::string to_string(DensityForm f);
std::string to_string(EnergyForm f);
std::string to_string(Integrator i);

}  // namespace lamina
