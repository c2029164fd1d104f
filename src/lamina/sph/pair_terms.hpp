#pragma once
/// The terms of one SPH pair, written once (docs/physics.md 3): the momentum
/// equation's bracket and its product with the kernel gradient, the energy
/// equation's pair power, the Monaghan-Gingold viscosity Pi_ij with the
/// per-pair wave speed c_ij, and the artificial stress's pair term. Each is an
/// inline function of the pair's geometry and the two particles' values, in
/// the evaluator style of HOOMD-blue: the reference operators
/// (sph/operators.cpp, compute_forces and compute_artificial_stress_mean) and
/// the optimised loops (sph/pair_loops.cpp: the force loop's SIMD pass over a
/// row's pairs, its packing, the mean-free pass) both call them, and a later
/// backend (solver/backend.hpp) can too.
///
/// They are templates on the arithmetic type T and on the tensor types: `V`
/// is any type with members x, y, z and `S` any with xx, yy, zz, yz, xz, xy
/// (Voigt order), so Vec3 and Sym3 serve the double paths (the reference's
/// particle values and the optimised loop's SIMD lanes alike: the compiler
/// vectorises the lanes after inlining), and a float or SIMD-lane type can
/// serve another backend. Each is always_inline: the force loop's SIMD pass
/// must see them inlined before it is vectorised and before its own
/// inlining is decided (GCC's early inliner would leave the larger ones as
/// calls, and the pass then came out as a separate function).
///
/// What they hold is the arithmetic both paths do in the same order, so
/// that each path gives today's bits. Where the two paths associate a term
/// differently, each keeps its own form beside the call, and says so:
///   - mu_ij: the reference divides h v_ij . x_ij by r^2 + 0.01 h^2; the
///     loop multiplies v_ij . x_ij by h / (r^2 + 0.01 h^2), formed for the
///     row's pairs from one division shared with 1 / r and 1 / rho_ij
///     (pair_loops.cpp, RowPairs::gather). Both call viscosity_softened_r2.
///   - the mass weights: the reference adds m_j T and 1/2 m_j (..) to i
///     alone; the loop forms the mass-free products once and weights them
///     by m_j for i and by m_i for j.
///   - the kernel gradient and the artificial stress's f_ij = W(r) / W(dp):
///     the reference's Kernel::derivative(r, h) / r and Kernel::value
///     ratio, the loop's kernel in q = r / h with the powers of h (and, at
///     one resolution, 1 / W(dp)) hoisted.
/// The velocity gradient's pair products are not here: the loop forms
/// V_j (u (x) f d) and the reference (V_j u) (x) f d, the same numbers to
/// round-off, not bit for bit. Nor do the explicit SIMD lanes of
/// pair_loops.cpp (sph/simd.hpp) call them: those pack the pairs' geometry
/// (d, r^2, h_ij) and sum the gradient, none of the terms here; the force
/// loop's SIMD pass is code that the compiler vectorises for the target's
/// width, and calls them.
#include <cmath>

#include "lamina/core/tensor.hpp"

namespace lamina {

/// The artificial viscosity's eta^2 / h^2: mu_ij = h v_ij . x_ij / (r^2 +
/// eta^2), eta^2 = 0.01 h^2, which keeps mu finite as r -> 0 (Monaghan &
/// Gingold 1983; docs/physics.md 3).
inline constexpr double viscosity_eta2_over_h2 = 0.01;

namespace pair_terms {

/// A pair mean (a + b) / 2: h_ij, dp_ij, rho_ij and c_ij (docs/physics.md 3:
/// "h, c and rho are pair means").
template <class T>
[[gnu::always_inline]] inline T mean(T a, T b) {
  return T(0.5) * (a + b);
}

/// a . b of two three-vectors (x, y, z in that order).
template <class V>
[[gnu::always_inline]] inline auto dot(const V& a, const V& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}

/// A divisor given as its reciprocal: over(a, Reciprocal{1 / b}) multiplies
/// where over(a, b) divides (the optimised loop forms its reciprocals for a
/// row's pairs as SIMD lanes, the reference divides per pair).
template <class T>
struct Reciprocal {
  T value;
};
template <class T>
[[gnu::always_inline]] inline T over(T a, T b) {
  return a / b;
}
template <class T>
[[gnu::always_inline]] inline T over(T a, Reciprocal<T> b) {
  return a * b.value;
}

// --- The momentum equation (docs/physics.md 3, "Momentum") ---------------

/// The bracket's stress part, sigma_i / rho_i^2 + sigma_j / rho_j^2, from
/// each particle's sigma / rho^2 (or with the mean-free artificial stress,
/// sigma / rho^2 - <f^n> R: compute_artificial_stress_mean).
template <class S>
[[gnu::always_inline]] inline S stress_bracket(const S& a_i, const S& a_j) {
  return {a_i.xx + a_j.xx, a_i.yy + a_j.yy, a_i.zz + a_j.zz,
          a_i.yz + a_j.yz, a_i.xz + a_j.xz, a_i.xy + a_j.xy};
}

/// T = [..] . grad_i W_ij, the bracket times the kernel gradient g:
/// dv_i/dt = sum_j m_j T (docs/physics.md 3, "Momentum"); j gains -m_i T.
template <class S, class V>
[[gnu::always_inline]] inline V bracket_times_gradient(const S& a, const V& g) {
  return {a.xx * g.x + a.xy * g.y + a.xz * g.z, a.xy * g.x + a.yy * g.y + a.yz * g.z,
          a.xz * g.x + a.yz * g.y + a.zz * g.z};
}

/// A particle's stress as the corrected momentum equation takes it
/// (sph.momentum = corrected; Bonet & Lok 1999): P = sigma M^-T / rho, with
/// M^-1 the correction its velocity gradient was taken with
/// (ParticleStore::gradient_correction), so that P . g = sigma . (M^-T g) /
/// rho acts through the particle's own corrected kernel gradient M^-T g.
/// Formed once a particle (not a pair), so in the tensor types themselves.
[[gnu::always_inline]] inline Mat3 corrected_stress(const Sym3& sigma, const Mat3& correction,
                                                    double inv_rho) {
  return inv_rho * (to_mat(sigma) * transpose(correction));
}

/// The corrected momentum equation's stress part of T (Bonet & Lok 1999):
/// dv_i/dt = sum_j m_j / (rho_i rho_j) (sigma_i M_i^-T + sigma_j M_j^-T) .
/// grad_i W_ij = sum_j m_j (P_i / rho_j + P_j / rho_i) . g, with P =
/// corrected_stress of each particle and g = grad_i W_ij. Antisymmetric in
/// the pair (g changes sign), so momentum is conserved exactly; and the
/// power of i's stress over its pairs, sum_j m_j (v_j - v_i) . P_i g /
/// rho_j, is sigma_i : L_i / rho_i with L_i the corrected velocity gradient
/// (sph/operators.hpp): exactly the stress power the strain_rate energy form
/// books for i. `M` is any type read as p(r, c): Mat3, or the optimised
/// loop's FlatMat3 (sph/pair_loops.cpp).
template <class M, class V, class T>
[[gnu::always_inline]] inline V corrected_stress_times_gradient(const M& p_i, const M& p_j,
                                                                const V& g, T inv_rho_i,
                                                                T inv_rho_j) {
  V t;
  t.x = inv_rho_j * (p_i(0, 0) * g.x + p_i(0, 1) * g.y + p_i(0, 2) * g.z) +
        inv_rho_i * (p_j(0, 0) * g.x + p_j(0, 1) * g.y + p_j(0, 2) * g.z);
  t.y = inv_rho_j * (p_i(1, 0) * g.x + p_i(1, 1) * g.y + p_i(1, 2) * g.z) +
        inv_rho_i * (p_j(1, 0) * g.x + p_j(1, 1) * g.y + p_j(1, 2) * g.z);
  t.z = inv_rho_j * (p_i(2, 0) * g.x + p_i(2, 1) * g.y + p_i(2, 2) * g.z) +
        inv_rho_i * (p_j(2, 0) * g.x + p_j(2, 1) * g.y + p_j(2, 2) * g.z);
  return t;
}

// --- The energy equation (docs/physics.md 3, "Internal energy") ----------

/// The pair's power u . T with u = v_ij and T = bracket_times_gradient: the
/// pair form de_i/dt = -1/2 sum_j m_j v_ij . T. With u = v_ij and T =
/// grad_i W_ij it is the strain_rate form's viscous heating
/// 1/2 sum_j m_j Pi_ij v_ij . grad_i W_ij (times Pi_ij / 2).
template <class V>
[[gnu::always_inline]] inline auto pair_power(const V& u, const V& t) {
  return dot(u, t);
}

/// Particle i's share of the pair's work in the own_stress form
/// (docs/physics.md 3): de_i/dt = sum_j m_j [-v_ij . (B_i . grad_i W_ij) +
/// 1/2 Pi_ij v_ij . grad_i W_ij], with B_i = sigma_i / rho_i^2 (less the
/// mean-free shift) + f_ij^n R_i, i's own part of the momentum bracket (`own`),
/// and g = grad_i W_ij. Particle j's share is the same with B_j (u and g
/// both change sign), so the two add to the pair form's whole pair work
/// -v_ij . T and the books close exactly as they do with it (Libersky &
/// Petschek 1991's energy equation, sigma_i / rho_i^2 : sum_j m_j v_ij (x)
/// grad_i W_ij, with the viscous heat shared equally). A particle that
/// carries no stress gains only viscous heat: its internal energy cannot be
/// driven down by its neighbours' stress.
template <class V, class S, class T>
[[gnu::always_inline]] inline T own_stress_power(const V& u, const S& own, const V& g, T visc) {
  return T(0.5) * visc * dot(u, g) - dot(u, bracket_times_gradient(own, g));
}

// --- The artificial viscosity (docs/physics.md 3, "Artificial viscosity") --

/// r^2 + 0.01 h^2, the denominator of mu_ij = h v_ij . x_ij / (r^2 + 0.01 h^2)
/// (Monaghan & Gingold 1983).
template <class T>
[[gnu::always_inline]] inline T viscosity_softened_r2(T r2, T h) {
  return r2 + T(viscosity_eta2_over_h2) * h * h;
}

/// A particle's c_max^2 - |a|^2: the part of its directional wave speed
/// (below) that does not depend on the pair (docs/numerics.md, "The
/// viscosity's wave speed in a ply"), `axis` its wave_axis.
template <class T, class V>
[[gnu::always_inline]] inline T wave_speed_base(T c_max, const V& axis) {
  return c_max * c_max - (axis.x * axis.x + axis.y * axis.y + axis.z * axis.z);
}

/// A particle's longitudinal wave speed along the pair direction d
/// (docs/numerics.md): c(d)^2 = c_max^2 - |a|^2 + (a . d)^2 / r^2, from
/// `base` = wave_speed_base, `a_along_d` = a . d (dot(axis, d)) and
/// `inv_r2` = 1 / r^2.
template <class T>
[[gnu::always_inline]] inline T directional_wave_speed(T base, T a_along_d, T inv_r2) {
  return std::sqrt(base + a_along_d * a_along_d * inv_r2);
}

/// Pi_ij = (-alpha c_ij mu_ij + beta mu_ij^2) / rho_ij (Monaghan & Gingold
/// 1983; docs/physics.md 3), c_ij the mean of both particles'
/// directional_wave_speed along the pair. `rho_ij` is the pair's mean
/// density, or its Reciprocal.
template <class T, class Rho>
[[gnu::always_inline]] inline T monaghan_viscosity(T mu, T c_ij, T alpha, T beta, Rho rho_ij) {
  return over(-alpha * c_ij * mu + beta * mu * mu, rho_ij);
}

/// The bracket's viscous part: [..] - Pi_ij I.
template <class S, class T>
[[gnu::always_inline]] inline void subtract_viscosity(S& a, T pi) {
  a.xx -= pi;
  a.yy -= pi;
  a.zz -= pi;
}

// --- The artificial stress (docs/physics.md 3, "Artificial stress") ------

/// f_ij^4, f_ij = W(r) / W(dp) (Monaghan 2000; Gray, Monaghan & Swift
/// 2001): the default exponent n = 4, as two squares, without pow().
template <class T>
[[gnu::always_inline]] inline T artificial_stress_fourth_power(T f) {
  return (f * f) * (f * f);
}

/// f_ij^n, the default n = 4 (`fourth_power`) by artificial_stress_fourth_power.
template <class T>
[[gnu::always_inline]] inline T artificial_stress_power(T f, T exponent, bool fourth_power) {
  return fourth_power ? artificial_stress_fourth_power(f) : std::pow(f, exponent);
}

/// The bracket's artificial stress: [..] + f_ij^n (R_i + R_j), `fn` = f_ij^n.
template <class S, class T>
[[gnu::always_inline]] inline void add_artificial_stress(S& a, T fn, const S& r_i, const S& r_j) {
  a.xx += fn * (r_i.xx + r_j.xx);
  a.yy += fn * (r_i.yy + r_j.yy);
  a.zz += fn * (r_i.zz + r_j.zz);
  a.yz += fn * (r_i.yz + r_j.yz);
  a.xz += fn * (r_i.xz + r_j.xz);
  a.xy += fn * (r_i.xy + r_j.xy);
}

/// i's own part of the bracket's artificial stress: [..] + f_ij^n R_i (the
/// own_stress energy form's B_i, own_stress_power).
template <class S, class T>
[[gnu::always_inline]] inline void add_own_artificial_stress(S& a, T fn, const S& r_i) {
  a.xx += fn * r_i.xx;
  a.yy += fn * r_i.yy;
  a.zz += fn * r_i.zz;
  a.yz += fn * r_i.yz;
  a.xz += fn * r_i.xz;
  a.xy += fn * r_i.xy;
}

}  // namespace pair_terms

/// A particle's longitudinal wave speed along the pair direction d (any
/// length, r^2 = d . d), m/s, for the artificial viscosity's c_ij
/// (docs/numerics.md): c^2 = c_max^2 - |a|^2 + (a . d)^2 / r^2 with c_max the
/// particle's sound_speed and a its wave_axis. For an isotropic particle
/// (a = 0) it is c_max exactly (sqrt of a rounded square is the number); for
/// a ply it is sqrt(C11/rho) = 9.39 km/s along the fibre and sqrt(C22/rho) =
/// 2.70 km/s in every direction across it, and in between at most 15 % above
/// (never below) the Christoffel quasi-longitudinal speed
/// (tests/unit/test_sph_choices.cpp). `inv_r2` is 1 / r^2.
[[gnu::always_inline]] inline double directional_wave_speed(double c_max, const Vec3& a,
                                                            const Vec3& d, double inv_r2) {
  return pair_terms::directional_wave_speed(pair_terms::wave_speed_base(c_max, a),
                                            pair_terms::dot(a, d), inv_r2);
}

}  // namespace lamina
