#pragma once
/// Small fixed-size vector and tensor types used throughout the solver.
///
/// Vec3 is a position / velocity, Mat3 a general second-order tensor (the
/// velocity gradient, rotations), Sym3 a symmetric one (stress, rate of
/// deformation) stored in Voigt order xx, yy, zz, yz, xz, xy.
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>

namespace lamina {

struct Vec3 {
  double x = 0.0, y = 0.0, z = 0.0;

  constexpr double operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  constexpr double& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
  constexpr Vec3& operator+=(const Vec3& o) {
    x += o.x;
    y += o.y;
    z += o.z;
    return *this;
  }
  constexpr Vec3& operator-=(const Vec3& o) {
    x -= o.x;
    y -= o.y;
    z -= o.z;
    return *this;
  }
  constexpr Vec3& operator*=(double s) {
    x *= s;
    y *= s;
    z *= s;
    return *this;
  }
};

constexpr Vec3 operator+(Vec3 a, const Vec3& b) { return a += b; }
constexpr Vec3 operator-(Vec3 a, const Vec3& b) { return a -= b; }
constexpr Vec3 operator-(const Vec3& a) { return {-a.x, -a.y, -a.z}; }
constexpr Vec3 operator*(double s, Vec3 a) { return a *= s; }
constexpr Vec3 operator*(Vec3 a, double s) { return a *= s; }
constexpr double dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }
constexpr Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

/// General 3x3 tensor, row-major: m[i][j].
struct Mat3 {
  std::array<std::array<double, 3>, 3> m{};

  static constexpr Mat3 identity() {
    Mat3 r;
    r.m[0][0] = r.m[1][1] = r.m[2][2] = 1.0;
    return r;
  }
  constexpr double operator()(int i, int j) const { return m[i][j]; }
  constexpr double& operator()(int i, int j) { return m[i][j]; }
  constexpr Mat3& operator+=(const Mat3& o) {
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) m[i][j] += o.m[i][j];
    return *this;
  }
  constexpr Mat3& operator*=(double s) {
    for (auto& row : m)
      for (auto& v : row) v *= s;
    return *this;
  }
};

constexpr Mat3 operator+(Mat3 a, const Mat3& b) { return a += b; }
constexpr Mat3 operator*(double s, Mat3 a) { return a *= s; }
constexpr Mat3 operator*(const Mat3& a, const Mat3& b) {
  Mat3 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      r.m[i][j] = a.m[i][0] * b.m[0][j] + a.m[i][1] * b.m[1][j] + a.m[i][2] * b.m[2][j];
  return r;
}
constexpr Vec3 operator*(const Mat3& a, const Vec3& v) {
  return {a.m[0][0] * v.x + a.m[0][1] * v.y + a.m[0][2] * v.z,
          a.m[1][0] * v.x + a.m[1][1] * v.y + a.m[1][2] * v.z,
          a.m[2][0] * v.x + a.m[2][1] * v.y + a.m[2][2] * v.z};
}
constexpr Mat3 transpose(const Mat3& a) {
  Mat3 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.m[i][j] = a.m[j][i];
  return r;
}
/// a (x) b, the dyadic product: (a (x) b)_ij = a_i b_j.
constexpr Mat3 outer(const Vec3& a, const Vec3& b) {
  Mat3 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.m[i][j] = a[i] * b[j];
  return r;
}
constexpr double trace(const Mat3& a) { return a.m[0][0] + a.m[1][1] + a.m[2][2]; }
constexpr double determinant(const Mat3& a) {
  return a.m[0][0] * (a.m[1][1] * a.m[2][2] - a.m[1][2] * a.m[2][1]) -
         a.m[0][1] * (a.m[1][0] * a.m[2][2] - a.m[1][2] * a.m[2][0]) +
         a.m[0][2] * (a.m[1][0] * a.m[2][1] - a.m[1][1] * a.m[2][0]);
}
/// Inverse by cofactors; the caller checks the determinant first.
constexpr Mat3 inverse(const Mat3& a, double det) {
  Mat3 r;
  const double s = 1.0 / det;
  r.m[0][0] = (a.m[1][1] * a.m[2][2] - a.m[1][2] * a.m[2][1]) * s;
  r.m[0][1] = (a.m[0][2] * a.m[2][1] - a.m[0][1] * a.m[2][2]) * s;
  r.m[0][2] = (a.m[0][1] * a.m[1][2] - a.m[0][2] * a.m[1][1]) * s;
  r.m[1][0] = (a.m[1][2] * a.m[2][0] - a.m[1][0] * a.m[2][2]) * s;
  r.m[1][1] = (a.m[0][0] * a.m[2][2] - a.m[0][2] * a.m[2][0]) * s;
  r.m[1][2] = (a.m[0][2] * a.m[1][0] - a.m[0][0] * a.m[1][2]) * s;
  r.m[2][0] = (a.m[1][0] * a.m[2][1] - a.m[1][1] * a.m[2][0]) * s;
  r.m[2][1] = (a.m[0][1] * a.m[2][0] - a.m[0][0] * a.m[2][1]) * s;
  r.m[2][2] = (a.m[0][0] * a.m[1][1] - a.m[0][1] * a.m[1][0]) * s;
  return r;
}
/// Rotation by angle (radians) about the unit axis (Rodrigues' formula).
inline Mat3 rotation(const Vec3& axis, double angle) {
  const double c = std::cos(angle), s = std::sin(angle), t = 1.0 - c;
  const double x = axis.x, y = axis.y, z = axis.z;
  Mat3 r;
  r.m = {{{t * x * x + c, t * x * y - s * z, t * x * z + s * y},
          {t * x * y + s * z, t * y * y + c, t * y * z - s * x},
          {t * x * z - s * y, t * y * z + s * x, t * z * z + c}}};
  return r;
}

/// Symmetric tensor in Voigt order xx, yy, zz, yz, xz, xy.
struct Sym3 {
  double xx = 0.0, yy = 0.0, zz = 0.0, yz = 0.0, xz = 0.0, xy = 0.0;

  constexpr double operator()(int i, int j) const {
    if (i == j) return i == 0 ? xx : (i == 1 ? yy : zz);
    const int k = i + j;  // 1: xy, 2: xz, 3: yz
    return k == 1 ? xy : (k == 2 ? xz : yz);
  }
  constexpr double voigt(int k) const { return const_cast<Sym3*>(this)->voigt(k); }
  constexpr double& voigt(int k) {
    switch (k) {
      case 0:
        return xx;
      case 1:
        return yy;
      case 2:
        return zz;
      case 3:
        return yz;
      case 4:
        return xz;
      default:
        return xy;
    }
  }
  constexpr Sym3& operator+=(const Sym3& o) {
    xx += o.xx;
    yy += o.yy;
    zz += o.zz;
    yz += o.yz;
    xz += o.xz;
    xy += o.xy;
    return *this;
  }
  constexpr Sym3& operator*=(double s) {
    xx *= s;
    yy *= s;
    zz *= s;
    yz *= s;
    xz *= s;
    xy *= s;
    return *this;
  }
  static constexpr Sym3 isotropic(double v) { return {v, v, v, 0.0, 0.0, 0.0}; }
};

constexpr Sym3 operator+(Sym3 a, const Sym3& b) { return a += b; }
constexpr Sym3 operator-(Sym3 a, const Sym3& b) {
  return {a.xx - b.xx, a.yy - b.yy, a.zz - b.zz, a.yz - b.yz, a.xz - b.xz, a.xy - b.xy};
}
constexpr Sym3 operator*(double s, Sym3 a) { return a *= s; }
constexpr double trace(const Sym3& a) { return a.xx + a.yy + a.zz; }
constexpr Vec3 operator*(const Sym3& a, const Vec3& v) {
  return {a.xx * v.x + a.xy * v.y + a.xz * v.z, a.xy * v.x + a.yy * v.y + a.yz * v.z,
          a.xz * v.x + a.yz * v.y + a.zz * v.z};
}
/// a : b, the double contraction.
constexpr double contract(const Sym3& a, const Sym3& b) {
  return a.xx * b.xx + a.yy * b.yy + a.zz * b.zz + 2.0 * (a.yz * b.yz + a.xz * b.xz + a.xy * b.xy);
}
constexpr Sym3 symmetric_part(const Mat3& a) {
  return {a.m[0][0],
          a.m[1][1],
          a.m[2][2],
          0.5 * (a.m[1][2] + a.m[2][1]),
          0.5 * (a.m[0][2] + a.m[2][0]),
          0.5 * (a.m[0][1] + a.m[1][0])};
}
constexpr Mat3 to_mat(const Sym3& s) {
  Mat3 r;
  r.m = {{{s.xx, s.xy, s.xz}, {s.xy, s.yy, s.yz}, {s.xz, s.yz, s.zz}}};
  return r;
}
constexpr Sym3 deviator(const Sym3& s) {
  const double p = trace(s) / 3.0;
  return {s.xx - p, s.yy - p, s.zz - p, s.yz, s.xz, s.xy};
}
/// Q s Q^T: the tensor s, given in the frame whose axes are Q's columns,
/// expressed in the global frame.
constexpr Sym3 rotate(const Mat3& q, const Sym3& s) {
  const Mat3 r = q * to_mat(s) * transpose(q);
  return symmetric_part(r);
}
/// Q^T s Q: the global tensor s expressed in the frame whose axes are Q's columns.
constexpr Sym3 rotate_back(const Mat3& q, const Sym3& s) { return rotate(transpose(q), s); }

/// Second invariant of the deviator, J2 = 1/2 S:S.
constexpr double j2(const Sym3& s) {
  const Sym3 d = deviator(s);
  return 0.5 * contract(d, d);
}
constexpr double determinant(const Sym3& s) { return determinant(to_mat(s)); }

/// Eigen decomposition of a symmetric tensor by cyclic Jacobi rotations:
/// s = V diag(values) V^T, the columns of V the eigenvectors.
struct Eigen3 {
  Vec3 values;
  Mat3 vectors;
};
Eigen3 eigen(const Sym3& s);

/// The positive part V max(Lambda, 0) V^T of a symmetric tensor (its tensile
/// principal components), as eigen() would give it, without iterations:
/// definite tensors by Sylvester's criterion (with a margin for rounding);
/// otherwise the eigenvalue farthest from the other two, as a root of the
/// characteristic cubic in its trigonometric form (Smith 1961, Comm. ACM 4(4)
/// 168) found by Newton's method, and its eigenvector, by the cross product
/// of two rows of s - lambda I; the other two then follow from the deflated
/// tensor in closed form, accurate to round-off even where they nearly
/// coincide. Falls back to eigen() only where no eigenvector can be formed
/// (NaN, underflow). The artificial stress needs it for every particle in
/// tension each step (Monaghan 2000; Gray, Monaghan & Swift 2001; docs/physics.md 3).
Sym3 positive_part(const Sym3& s);

/// Component-wise c ? a : b, which the compiler turns into blends in a SIMD
/// loop (a ternary on the whole struct stays a branch).
constexpr Vec3 select(bool c, const Vec3& a, const Vec3& b) {
  return {c ? a.x : b.x, c ? a.y : b.y, c ? a.z : b.z};
}
constexpr Sym3 select(bool c, const Sym3& a, const Sym3& b) {
  return {c ? a.xx : b.xx, c ? a.yy : b.yy, c ? a.zz : b.zz,
          c ? a.yz : b.yz, c ? a.xz : b.xz, c ? a.xy : b.xy};
}

namespace detail {

/// positive_part_lanes on a tensor of about unit size (see there).
[[gnu::always_inline]] inline Sym3 positive_part_of_scaled(const Sym3& s, bool& determined) {
  // Definite tensors need no eigenvalues (leading principal minors), and
  // get exactly s or zero where the general form below would leave
  // round-off (a zero that is not exact sends the force loop through the
  // artificial-stress term for nothing). The
  // minors' rounding errors are below about 3 eps |s|^2 and 24 eps |s|^3
  // (|s| the Frobenius norm); a minor is trusted only beyond 1e-13 times
  // that power of |s|, so that a tensor with small eigenvalues of either
  // sign (whose determinant rounding can flip) takes the general form.
  const double n2 = contract(s, s);
  const double d2 = s.xx * s.yy - s.xy * s.xy, d3 = determinant(s);
  const bool definite = (d2 > 1e-13 * n2) & (d3 * d3 > 1e-26 * (n2 * n2 * n2));
  const bool compressive = definite & (s.xx < 0.0) & (d3 < 0.0);
  const bool tensile = definite & (s.xx > 0.0) & (d3 > 0.0);
  // Eigenvalues of s = m I + K: m + 2 sqrt(p) t with t a root of the
  // Chebyshev cubic 4 t^3 - 3 t = c3, where p = K:K / 6 and
  // c3 = det(K) / (2 p^1.5) (the trigonometric solution's t = cos(phi + 2 pi k / 3)).
  const double m = trace(s) / 3.0;
  const Sym3 k{s.xx - m, s.yy - m, s.zz - m, s.yz, s.xz, s.xy};
  const double p = contract(k, k) / 6.0;
  const bool isotropic = p == 0.0;
  const double ps = isotropic ? 1.0 : p;
  const double sp = std::sqrt(ps);
  const double c3 = std::min(std::max(determinant(k) / (2.0 * ps * sp), -1.0), 1.0);
  // The eigenvalue farthest from the other two: the largest where c3 >= 0,
  // the smallest otherwise; at least sqrt(3) sp from both. Its t is the
  // root in [cos(pi / 6), 1] of 4 t^3 - 3 t = |c3| (with the sign of c3),
  // where the cubic's slope is at least 6: Newton's method from the least-
  // squares quadratic in |c3| (error below 5.4e-4) converges to round-off in
  // three steps (5e-7, 4e-13, 1e-16), without the acos, sin and cos of the
  // trigonometric solution.
  const double u = std::abs(c3);
  double t = 0.8665611728572028 + u * (0.15959016718090013 - 0.026568778219297002 * u);
  t -= (t * (4.0 * t * t - 3.0) - u) / (12.0 * t * t - 3.0);
  t -= (t * (4.0 * t * t - 3.0) - u) / (12.0 * t * t - 3.0);
  t -= (t * (4.0 * t * t - 3.0) - u) / (12.0 * t * t - 3.0);
  const double l = m + std::copysign(2.0 * sp * t, c3);
  // Its unit eigenvector: the rows of s - l I span the plane normal to it
  // (l is well separated), so the longest cross product of two rows is along it.
  const Vec3 r0{s.xx - l, s.xy, s.xz}, r1{s.xy, s.yy - l, s.yz}, r2{s.xz, s.yz, s.zz - l};
  const Vec3 c01 = cross(r0, r1), c02 = cross(r0, r2), c12 = cross(r1, r2);
  const double q01 = dot(c01, c01), q02 = dot(c02, c02), q12 = dot(c12, c12);
  const bool use02 = q02 > q01;
  const Vec3 c0 = select(use02, c02, c01);
  const double q0 = use02 ? q02 : q01;
  const bool use12 = q12 > q0;
  const Vec3 c = select(use12, c12, c0);
  const double q = use12 ? q12 : q0;
  const bool found = q > 0x1p-1000;  // keeps 1 / sqrt(q) finite; false for NaN
  const Vec3 v = (1.0 / std::sqrt(found ? q : 1.0)) * c;
  // Deflating l leaves the other two in the plane normal to v:
  // P = s - l v v^T holds them, with their mean mu = (tr s - l) / 2 and
  // half-difference r = |P - mu (I - v v^T)| / sqrt(2), both accurate to
  // round-off however close the two are (where the cubic's roots are not:
  // they are uncertain by sqrt(machine epsilon) near a double root). With
  // the pair l+- = mu +- r and eigenvectors w+-, P - l- (I - v v^T) =
  // 2 r w+ w+^T, so P's positive part, where the pair lies across zero, is
  // l+ / (2 r) times that: the pair's own eigenvectors (undetermined as the
  // two meet) are never needed.
  const Sym3 vv{v.x * v.x, v.y * v.y, v.z * v.z, v.y * v.z, v.x * v.z, v.x * v.y};
  const Sym3 plane = Sym3{1.0, 1.0, 1.0, 0.0, 0.0, 0.0} - vv;  // I - v v^T
  const Sym3 pp = s - l * vv;
  const double mu = 0.5 * (trace(s) - l);
  const Sym3 d = pp - mu * plane;
  const double r = std::sqrt(0.5 * contract(d, d));
  const double hi = mu + r, lo = mu - r;
  const Sym3 own = std::max(l, 0.0) * vv;
  const Sym3 across = own + (hi / (2.0 * (r > 0.0 ? r : 1.0))) * (pp - lo * plane);
  const Sym3 general = select(lo >= 0.0, own + pp, select(hi <= 0.0, own, across));
  // Gershgorin's discs bound the eigenvalues exactly: where they all lie on
  // one side of zero, the answer is exactly s or zero (the general form
  // would leave round-off there, and a zero that is not exact makes the
  // force loop take the artificial-stress term for nothing).
  const double axy = std::abs(s.xy), axz = std::abs(s.xz), ayz = std::abs(s.yz);
  const bool below =
      std::max(std::max(s.xx + axy + axz, s.yy + axy + ayz), s.zz + axz + ayz) <= 0.0;
  const bool above =
      std::min(std::min(s.xx - axy - axz, s.yy - axy - ayz), s.zz - axz - ayz) >= 0.0;
  determined = compressive | tensile | isotropic | below | above | found;
  const bool all = tensile | above | (isotropic & (m > 0.0));
  const bool none = compressive | below | (isotropic & !(m > 0.0));
  return select(all, s, select(none, Sym3{}, general));
}

}  // namespace detail

/// positive_part without branches, so that a loop over particles runs as
/// SIMD lanes: every case is computed and the answer selected.
/// compute_artificial_stress (sph/operators.cpp) calls it over a chunk of
/// particles copied into six arrays, which GCC vectorises (under `#pragma
/// omp simd` it does not: the returned struct becomes a per-lane array it
/// cannot store). `determined` is false where positive_part would need
/// eigen() (the result is then meaningless); call positive_part for those.
[[gnu::always_inline]] inline Sym3 positive_part_lanes(const Sym3& s, bool& determined) {
  // The form's test for an eigenvector (`found`, q > 2^-1000) is absolute, and
  // q grows as |s|^4: unscaled, every tensor under about 1e-75 Pa would
  // fall back to Jacobi, and the edge of a stress wave holds many (about
  // 10,000 particles a step early in the paper case, at 1e-100 to 1e-80 Pa).
  // Every other quantity is homogeneous in s, so the form runs on s times
  // 2^-e, 2^e the binary order of its largest component: an exact scaling,
  // so the answer is bit for bit the unscaled one wherever that was
  // determined and no intermediate under- or overflowed (any |s| from about
  // 1e-50 to 1e50).
  const double amax = std::max(std::max(std::max(std::abs(s.xx), std::abs(s.yy)), std::abs(s.zz)),
                               std::max(std::max(std::abs(s.yz), std::abs(s.xz)), std::abs(s.xy)));
  constexpr std::uint64_t exponent_bits = 0x7ff0000000000000ULL;
  const std::uint64_t order = std::bit_cast<std::uint64_t>(amax) & exponent_bits;
  // Zero, subnormal, infinite or NaN: left unscaled.
  const bool scalable = order != 0 && order != exponent_bits;
  const double scale = scalable ? std::bit_cast<double>(order) : 1.0;
  return scale * detail::positive_part_of_scaled((1.0 / scale) * s, determined);
}

}  // namespace lamina
