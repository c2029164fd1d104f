#pragma once
/// The settings of a resolved case: every setting of a run but its
/// materials, in SI units, with every default filled in. The whole case
/// (setup/case.hpp: these settings and the materials, whose parameter structs
/// live with their models in materials/ and damage/) is what the case-file
/// reader (setup/case_reader) builds and the writer (setup/case_writer)
/// writes back beside the results.
///
/// Defaults live here and with each plug-in's parameter struct, each with its
/// source (docs/physics.md section or the paper's table) beside it.
#include <array>
#include <optional>
#include <string>
#include <vector>

namespace lamina {

enum class Symmetry { full, half, quarter };
/// The mirror plane of a half model (docs/case-format.md, model.mirror_plane):
/// x = 0 (the model keeps x > 0) or y = 0 (keeps y > 0).
enum class MirrorAxis { x, y };
/// The plane an oblique projectile's velocity is turned in from -z
/// (docs/case-format.md, projectile.obliquity_plane).
enum class ObliquityPlane { xz, yz };
/// The nose of a cylindrical projectile (docs/case-format.md, projectile.nose).
enum class NoseShape { flat, hemispherical, conical };
/// How a rigid wall acts on the particles (docs/case-format.md, target.wall;
/// docs/numerics.md, "Rigid wall"): a penalty spring per particle that only
/// pushes, or the wall as a mirror plane (image particles across z = 0, SPH's
/// ghost-particle wall), which also holds in tension.
enum class WallModel { penalty, mirror };
enum class KernelKind { cubic_spline, wendland_c2 };
/// docs/physics.md 3: density from -rho tr(L) (default) or the SPH continuity sum.
enum class DensityForm { velocity_gradient, continuity };
/// docs/physics.md 3: internal energy from the exact pair form (default: each
/// particle of a pair takes half the pair's work), from the same pair work
/// shared by each particle's own stress (own_stress; exact too), or from
/// sigma : D with the corrected velocity gradient (strain_rate).
enum class EnergyForm { pair, strain_rate, own_stress };
/// The wave speed in the artificial viscosity's c_ij (docs/numerics.md):
/// each particle's longitudinal speed along the pair (default), or its
/// largest speed for every pair (lamina's earlier form; for ablations).
enum class ViscositySpeed { directional, largest };
/// A switch on the artificial viscosity (docs/numerics.md): none (default), or
/// Balsara's (1995, J. Comput. Phys. 121, 357), which scales each pair's
/// Pi_ij by the mean of both particles' |div v| / (|div v| + |curl v| +
/// 1e-4 c / h), so that a shear flow, the isochoric flow of a metal at yield
/// among them, is not damped as a compression is.
enum class ViscositySwitch { none, balsara };
/// The stress term of the momentum equation (docs/numerics.md, "The
/// corrected momentum equation"): the symmetric form sum_j m_j (sigma_i /
/// rho_i^2 + sigma_j / rho_j^2) . grad_i W_ij (standard, default), or Bonet &
/// Lok's (1999, Comput. Methods Appl. Mech. Engrg. 180, 97) corrected form
/// sum_j m_j / (rho_i rho_j) (sigma_i M_i^-T + sigma_j M_j^-T) . grad_i W_ij,
/// each particle's stress acting through the corrected kernel gradient its
/// own velocity gradient is taken with, so that its stress power is exactly
/// sigma_i : D_i / rho_i (sph.energy = strain_rate books it so).
enum class MomentumForm { standard, corrected };
/// The artificial stress's pair term (docs/numerics.md): (R_i + R_j)(f^n -
/// <f^n>) with each particle's own kernel-gradient-weighted mean of f^n over
/// its neighbours (default), or Monaghan's (R_i + R_j) f^n (`none`, the form
/// before; for ablations).
enum class ArtificialStressMean { particle, none };
/// docs/physics.md 3: leapfrog kick-drift-kick is the integrator.
enum class Integrator { leapfrog };

struct RunSettings {
  std::string name;                ///< shown in titles and summary.json "case"
  double end_time = 0.0;           ///< s, simulated time at which the run stops
  double output_interval = 0.0;    ///< s, between VTK frames and history rows
  double cfl = 0.3;                ///< docs/physics.md 3: C in dt = C min h/(c+|v|)
  double acceleration_cfl = 0.0;   ///< 0: off; else dt <= C_a sqrt(h/|a|)
  long max_steps = 0;              ///< 0: unlimited; else stop after this many steps
  double progress_interval = 1.0;  ///< s of wall time between progress lines
  /// Stop as unstable when |E - E0| / E0 exceeds this (0: never). 10 %: far
  /// above the 0.3-0.5 % of the reference runs (docs/numerics.md), so only a
  /// run that is going wrong trips it.
  double energy_error_limit = 0.1;
  /// m; a particle farther than this outside the initial bounding box of the
  /// model stops the run as unstable. 0: automatic, the box's largest side
  /// plus the largest initial speed x end_time.
  double bounds_margin = 0.0;
  /// Stop as soon as the impact's outcome is decided (analysis/outcome.hpp:
  /// perforated and flying on at a steady speed, rebounded, or stopped),
  /// end_time being then the latest the run may go; what `lamina ballistic`
  /// runs its members with. Off: the run goes to end_time.
  bool stop_at_outcome = false;

  bool operator==(const RunSettings&) const = default;
};

struct ModelSettings {
  double spacing = 0.0;  ///< m, lattice spacing dp
  Symmetry symmetry = Symmetry::quarter;
  double smoothing_ratio = 1.2;  ///< docs/physics.md 2: h = 1.2 dp (pinned by tests)
  KernelKind kernel = KernelKind::cubic_spline;
  /// Verlet skin as a fraction of the support 2h. 0.15: with h = 1.2 dp the
  /// listing distance 2h (1 + skin) = 2.76 dp stays below the cubic
  /// lattice's next shell of neighbours at sqrt(8) dp = 2.83 dp, so the lists
  /// hold no more entries than at 0.1 (none lie between 2.45 and 2.83 dp),
  /// while the lists last longer between rebuilds (paper-coarse: 34 instead
  /// of 51 rebuilds; docs/performance.md).
  double skin_ratio = 0.15;
  /// A full model's lattice with a particle column on x = 0 and a row on
  /// y = 0 (odd counts; plate and ball), instead of straddling both planes at
  /// +-dp/2 as the mirror planes of a quarter or half model need. The
  /// experiment of issue 19 that tells a plate's own peak on the impact line
  /// from the lattice's (docs/validation.md); only with symmetry = "full".
  bool lattice_on_axis = false;
  /// The half model's mirror plane; only with symmetry = "half". y = 0: the
  /// plane of the half model before the key existed (run/report.cpp's
  /// "mirror plane y = 0"), so that existing cases build the same model.
  MirrorAxis mirror_plane = MirrorAxis::y;

  bool operator==(const ModelSettings&) const = default;
};

struct SphSettings {
  double viscosity_alpha = 1.0;   ///< docs/physics.md 3, Monaghan-Gingold alpha
  double viscosity_beta = 2.0;    ///< docs/physics.md 3, Monaghan-Gingold beta
  bool artificial_stress = true;  ///< Monaghan 2000; Gray, Monaghan & Swift 2001
  /// 0.33 with the mean-free term (the default), which holds the softest
  /// zero-energy mode as Monaghan's 0.3 does with his term (docs/numerics.md);
  /// a case that chooses artificial_stress_mean = none and gives no epsilon
  /// gets Monaghan's (monaghan_epsilon).
  double artificial_stress_epsilon = 0.33;
  static constexpr double monaghan_epsilon = 0.3;  ///< Monaghan 2000; Gray, Monaghan & Swift 2001
  double artificial_stress_exponent = 4.0;
  /// The mean-free pair term (R_i + R_j)(f^n - <f^n>): a uniform tension
  /// transmitted within 2 % of C, where Monaghan's published term (none) is
  /// 9 % soft (issue 19; docs/numerics.md).
  ArtificialStressMean artificial_stress_mean = ArtificialStressMean::particle;
  bool gradient_correction = true;           ///< Randles-Libersky / Bonet-Lok L = G M^-1
  double correction_min_determinant = 1e-3;  ///< det(M) below this: fall back to M = I
  DensityForm density = DensityForm::velocity_gradient;
  EnergyForm energy = EnergyForm::pair;
  Integrator integrator = Integrator::leapfrog;
  ViscositySpeed viscosity_speed = ViscositySpeed::directional;
  ViscositySwitch viscosity_switch = ViscositySwitch::none;
  MomentumForm momentum = MomentumForm::standard;

  bool operator==(const SphSettings&) const = default;
};

/// Penalty contact between particles of different bodies (docs/physics.md 6 choice):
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

/// Where virtual interlaminar layers go (docs/physics.md 4.2).
enum class InterlayerPlacement {
  between_angles,   ///< at every interface between plies of different angle (the paper's)
  every_interface,  ///< at every ply interface, same angle or not
};
/// Which strengths Eq. 6 uses (docs/physics.md 5, choice).
enum class DelaminationStrengths {
  interlayer,  ///< FEt, FEs, FEs of Table 3b (default: Eq. 6 is for interlayer particles)
  ply,         ///< FTt, FTTs, FLTs as printed in Eq. 6 (Table 3a)
};

/// The stress the failure criteria (Eqs. 3-6) are judged on (docs/numerics.md,
/// "The stress failure is judged on"): each particle's own (the paper's,
/// default), or the Shepard average of the trial stress over its neighbours
/// of the same material (for the ablation and convergence study; the
/// degradation still acts on the particle's own stress).
enum class FailureStress { particle, kernel_average };
/// (Here rather than in case.cpp beside the others: one enum, one line.)
inline std::string to_string(FailureStress f) {
  return f == FailureStress::particle ? "particle" : "kernel_average";
}

/// A laminated target (docs/physics.md 1, 4.1, 4.2, 5): plies of the ply material
/// at the lay-up's angles, with interlaminar layers between them.
struct LaminateSpec {
  std::string layup;           ///< notation such as "[0_4/90_4]s"; empty: no laminate
  double ply_thickness = 0.0;  ///< m
  std::string ply_material = "t700s_2521r";
  std::string interlayer_material = "epoxy";
  InterlayerPlacement interlayers = InterlayerPlacement::between_angles;
  bool damage = true;            ///< judge the criteria of docs/physics.md 5
  bool nonlinear_shear = false;  ///< Appendix, Eq. 7
  DelaminationStrengths delamination_strengths = DelaminationStrengths::interlayer;
  bool delamination_compression = false;  ///< add (s33/FEc)^2 in compression (not in Eq. 6)
  /// Matrix cracking and crushing also degrade E3 and G13 (not in Table 4,
  /// which lists E2, G12 and G23; damage/chang_chang.hpp, Degradation).
  bool matrix_degrades_e3_g13 = false;
  /// A delaminated interlayer cuts the pairs that couple the plies across it
  /// from tension and shear, and carries compression as contact
  /// (docs/laminate.md, "Delamination that opens").
  bool delamination_opens = true;
  /// A matrix-cracked ply particle cuts the pairs across its crack from
  /// tension and shear, and carries compression as contact (docs/laminate.md,
  /// "Matrix cracks that open"). An extension the paper does not have: off
  /// by default.
  bool matrix_cracks_open = false;
  /// The stress the criteria are judged on (FailureStress); the one default.
  FailureStress failure_stress = FailureStress::particle;
  /// A ply particle that has reached every ply mode carries
  /// compression only, no tension or shear (where Table 4 is silent;
  /// damage/chang_chang.hpp, keep_compression_only; docs/numerics.md).
  bool failed_ply_compression_only = true;
  /// A ply particle whose fibres have failed (fibre tension or compression
  /// reached) keeps its density at or above rho0 (or its value at failure):
  /// a receding neighbourhood is a crack opening, not a dilating material
  /// (docs/numerics.md, "Debris").
  bool failed_fiber_density_floor = true;

  bool present() const { return !layup.empty(); }
  bool operator==(const LaminateSpec&) const = default;
};

/// The projectile (docs/case-format.md, [projectile]): a sphere or a cylinder
/// whose axis lies along its velocity, nose first.
struct ProjectileSpec {
  std::string shape = "sphere";  ///< "sphere" or "cylinder"
  double diameter = 0.0;         ///< m, of the sphere or of the cylinder
  double velocity = 0.0;         ///< m/s, speed toward the target (along -z turned by obliquity)
  std::string material;          ///< a name in the library or in [materials]
  double gap = 0.0;              ///< m, surface-to-surface distance at t = 0, along z
  /// Degrees from the plate normal, in [0, 90); the velocity is -z turned by
  /// this angle in obliquity_plane. 0: normal impact, the paper's (Yashiro et
  /// al., section 2).
  double obliquity = 0.0;
  /// xz: the velocity gains a +x component (the mirror plane y = 0 survives).
  ObliquityPlane obliquity_plane = ObliquityPlane::xz;
  /// m, a cylinder's overall length, nose included; 0 for a sphere (refused with one).
  double length = 0.0;
  /// A cylinder's nose; flat by default: the right-circular-cylinder fragment
  /// simulator of armour testing (STANAG 4569, AEP-55) has a flat face.
  NoseShape nose = NoseShape::flat;
  /// Degrees, a conical nose's full cone angle in (0, 180); no default (a
  /// conical nose needs it), 0 otherwise.
  double nose_angle = 0.0;

  /// The unit vector of the velocity: -z turned by the obliquity in its plane.
  std::array<double, 3> direction() const;
  /// m/s, the speed toward the plate along -z: velocity x cos(obliquity); the
  /// gap closes at it (first contact at gap / approach_speed()).
  double approach_speed() const { return velocity * -direction()[2]; }

  bool operator==(const ProjectileSpec&) const = default;
};

struct TargetSpec {
  /// "plate" (particles of target.material or of the laminate) or
  /// "rigid_wall": a frictionless rigid plane z = 0, no particles
  /// (docs/numerics.md, "Rigid wall").
  std::string shape = "plate";
  /// m, the whole plate (x, y, z); a quarter model builds its x, y >= 0 part.
  std::array<double, 3> size{};
  std::string material;
  double fixed_edge_width = 0.0;  ///< m; particles this close to a lateral edge are held
  /// A rigid wall's model (shape "rigid_wall" only).
  WallModel wall = WallModel::penalty;

  bool operator==(const TargetSpec&) const = default;
};

struct OutputSettings {
  bool vtk = true;      ///< particles.pvd and one .vtu per output time
  bool history = true;  ///< history.csv
  bool maps = true;     ///< damage maps (PNG) at map_times, and the history plot
  /// s after first contact: the paper's 0.4, 0.8, 2.0 and 4.0 us (docs/physics.md 1).
  std::vector<double> map_times = {0.4e-6, 0.8e-6, 2.0e-6, 4.0e-6};
  bool deformed_maps = false;  ///< draw particles where they are, not on the initial lattice

  bool operator==(const OutputSettings&) const = default;
};

/// Checkpoints (docs/outputs.md): the whole state needed to go on, in HDF5,
/// under <out>/checkpoints/, written after every interval_steps steps or
/// interval_wall seconds of wall time, whichever comes first, and when the
/// run is interrupted or goes unstable.
struct CheckpointSettings {
  long interval_steps = 0;        ///< 0: not by step count
  double interval_wall = 1800.0;  ///< s of wall-clock time; 0: not by wall time
  long keep = 2;                  ///< how many of the newest checkpoints to keep (>= 1)
  bool on_interrupt = true;       ///< write one when SIGINT / SIGTERM stops the run

  bool operator==(const CheckpointSettings&) const = default;
};

std::string to_string(Symmetry s);
std::string to_string(MirrorAxis a);
std::string to_string(ObliquityPlane p);
std::string to_string(NoseShape n);
std::string to_string(WallModel w);
std::string to_string(KernelKind k);
std::string to_string(DensityForm f);
std::string to_string(EnergyForm f);
std::string to_string(ViscositySpeed v);
std::string to_string(ViscositySwitch v);
std::string to_string(MomentumForm m);
std::string to_string(ArtificialStressMean m);
std::string to_string(Integrator i);
std::string to_string(InterlayerPlacement p);
std::string to_string(DelaminationStrengths d);

}  // namespace lamina
