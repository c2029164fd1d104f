#pragma once
/// Small fixed-size vector and tensor types used throughout the solver.
///
/// Vec3 is a position / velocity, Mat3 a general second-order tensor (the
/// velocity gradient, rotations), Sym3 a symmetric one (stress, rate of
/// deformation) stored in Voigt order xx, yy, zz, yz, xz, xy.
#include <array>
#include <cmath>

namespace lamina {

struct Vec3 {
  double x = 0.0, y = 0.0, z = 0.0;

  constexpr double operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  constexpr double& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
  constexpr Vec3& operator+=(const Vec3& o) { x += o.x; y += o.y; z += o.z; return *this; }
  constexpr Vec3& operator-=(const Vec3& o) { x -= o.x; y -= o.y; z -= o.z; return *this; }
  constexpr Vec3& operator*=(double s) { x *= s; y *= s; z *= s; return *this; }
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
  constexpr double voigt(int k) const {
    switch (k) {
      case 0: return xx;
      case 1: return yy;
      case 2: return zz;
      case 3: return yz;
      case 4: return xz;
      default: return xy;
    }
  }
  constexpr double& voigt(int k) {
    switch (k) {
      case 0: return xx;
      case 1: return yy;
      case 2: return zz;
      case 3: return yz;
      case 4: return xz;
      default: return xy;
    }
  }
  constexpr Sym3& operator+=(const Sym3& o) {
    xx += o.xx; yy += o.yy; zz += o.zz; yz += o.yz; xz += o.xz; xy += o.xy;
    return *this;
  }
  constexpr Sym3& operator*=(double s) {
    xx *= s; yy *= s; zz *= s; yz *= s; xz *= s; xy *= s;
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
  return {a.m[0][0], a.m[1][1], a.m[2][2], 0.5 * (a.m[1][2] + a.m[2][1]),
          0.5 * (a.m[0][2] + a.m[2][0]), 0.5 * (a.m[0][1] + a.m[1][0])};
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
/// tension each step (Monaghan 2000; Gray, Monaghan & Swift 2001; physics.md 3).
Sym3 positive_part(const Sym3& s);

}  // namespace lamina
