// The closed-form positive part of a symmetric tensor (core/tensor.hpp), used
// by the artificial stress, against the Jacobi eigen decomposition it
// replaces: random tensors of every sign pattern, and the repeated and
// nearly repeated eigenvalues where the closed form is least accurate.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "lamina/core/tensor.hpp"

namespace lamina {
namespace {

Sym3 by_jacobi(const Sym3& s) {
  const Eigen3 e = eigen(s);
  return rotate(e.vectors, Sym3{std::max(e.values.x, 0.0), std::max(e.values.y, 0.0),
                                std::max(e.values.z, 0.0), 0, 0, 0});
}

double norm(const Sym3& s) { return std::sqrt(contract(s, s)); }

// s = Q diag(l) Q^T with Q a rotation by `angle` about `axis`.
Sym3 with_eigenvalues(double l1, double l2, double l3, Vec3 axis, double angle) {
  axis = (1.0 / std::sqrt(dot(axis, axis))) * axis;
  const double c = std::cos(angle), s = std::sin(angle), t = 1.0 - c;
  Mat3 q;
  q.m = {{{c + axis.x * axis.x * t, axis.x * axis.y * t - axis.z * s,
           axis.x * axis.z * t + axis.y * s},
          {axis.y * axis.x * t + axis.z * s, c + axis.y * axis.y * t,
           axis.y * axis.z * t - axis.x * s},
          {axis.z * axis.x * t - axis.y * s, axis.z * axis.y * t + axis.x * s,
           c + axis.z * axis.z * t}}};
  return rotate(q, Sym3{l1, l2, l3, 0, 0, 0});
}

void expect_positive_part(const Sym3& s, double expected_trace) {
  const Sym3 p = positive_part(s), j = by_jacobi(s);
  const double scale = std::max(norm(s), 1e-300);
  EXPECT_LE(norm(p - j), 1e-12 * scale)
      << s.xx << " " << s.yy << " " << s.zz << " " << s.yz << " " << s.xz << " " << s.xy;
  EXPECT_NEAR(trace(p), expected_trace, 1e-12 * scale);
}

TEST(TensorTest, PositivePartOfKnownEigenvaluesKeepsTheTensileOnes) {
  const Vec3 axis{0.3, -0.5, 0.8};
  // Every count of positive eigenvalues, with the stress magnitudes of an impact.
  expect_positive_part(with_eigenvalues(3e8, 1e8, 2e7, axis, 0.7), 4.2e8);
  expect_positive_part(with_eigenvalues(3e8, 1e8, -2e8, axis, 0.7), 4e8);
  expect_positive_part(with_eigenvalues(3e8, -1e8, -2e8, axis, 0.7), 3e8);
  expect_positive_part(with_eigenvalues(-3e8, -1e8, -2e8, axis, 0.7), 0.0);
  // Repeated eigenvalues, where one eigenvector is not determined.
  expect_positive_part(with_eigenvalues(2e8, 2e8, -1e8, axis, 1.1), 4e8);
  expect_positive_part(with_eigenvalues(2e8, -1e8, -1e8, axis, 1.1), 2e8);
  expect_positive_part(with_eigenvalues(5e7, 5e7, 5e7, axis, 1.1), 1.5e8);
  expect_positive_part(Sym3{-4e7, -4e7, -4e7, 0, 0, 0}, 0.0);
  expect_positive_part(Sym3{}, 0.0);
  // Nearly repeated and nearly zero eigenvalues.
  expect_positive_part(with_eigenvalues(2e8, 2e8 * (1 + 1e-9), -1e8, axis, 0.4),
                       4e8 * (1 + 0.5e-9));
  expect_positive_part(with_eigenvalues(1e8, 1e4, -1e4, axis, 0.4), 1e8 + 1e4);
  expect_positive_part(with_eigenvalues(3e4, -3e4, -3e8, axis, 0.4), 3e4);
  // A double eigenvalue at or within round-off of zero, across which the
  // tensile part changes form (uniaxial and plane states, common in a plate
  // far from the impact): the eigenvector asked for is not determined there.
  for (const double tiny : {0.0, 1e-30, 1e-17, 1e-14, 1e-11}) {
    expect_positive_part(with_eigenvalues(3e8, tiny * 3e8, -tiny * 3e8, axis, 0.9),
                         3e8 * (1 + tiny));
    expect_positive_part(with_eigenvalues(3e8, 2e8, tiny * 2e8, axis, 0.9), 5e8 * (1 + 0.4 * tiny));
    expect_positive_part(with_eigenvalues(-3e8, tiny * 3e8, -tiny * 3e8, axis, 0.9), tiny * 3e8);
    expect_positive_part(with_eigenvalues(3e8, -2e8, -tiny * 2e8, axis, 0.9), 3e8);
  }
  expect_positive_part(Sym3{3e8, 0, 0, 0, 0, 0}, 3e8);
  expect_positive_part(Sym3{-3e8, 0, 0, 0, 0, 0}, 0.0);
  expect_positive_part(Sym3{3e8, 2e8, 0, 0, 0, 0}, 5e8);
  expect_positive_part(Sym3{0, 0, 0, 0, 0, 2e8}, 2e8);  // pure shear: +-2e8 and 0
  // Axis-aligned (diagonal) tensors.
  expect_positive_part(Sym3{1e8, -2e8, 3e7, 0, 0, 0}, 1.3e8);
}

// Components uniform in (-1, 1) times a size between 1e4 and 1e10 Pa.
Sym3 random_stress(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double scale = std::pow(10.0, 4.0 + 6.0 * (0.5 + 0.5 * u(rng)));
  return {scale * u(rng), scale * u(rng), scale * u(rng),
          scale * u(rng), scale * u(rng), scale * u(rng)};
}

TEST(TensorTest, PositivePartAgreesWithJacobiOnRandomTensors) {
  std::mt19937_64 rng(12345);
  for (int k = 0; k < 20000; ++k) {
    const Sym3 s = random_stress(rng);
    const Sym3 p = positive_part(s), j = by_jacobi(s);
    ASSERT_LE(norm(p - j), 1e-12 * norm(s)) << "tensor " << k;
  }
}

TEST(TensorTest, PositivePartIsExactNearADoubleEigenvalueAtZero) {
  // Two eigenvalues within 1e-18 to 1e-4 of the third's size of zero, of
  // either sign, in random orientations: the closed-form eigenvalues of such
  // a pair are uncertain by sqrt(machine epsilon), which the positive part
  // must not inherit.
  std::mt19937_64 rng(777);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 20000; ++k) {
    const double big = (u(rng) > 0.0 ? 1.0 : -1.0) * 1e8 * (1.5 + u(rng));
    const double tiny = std::pow(10.0, -11.0 + 7.0 * u(rng)) * std::abs(big);
    const Sym3 s = with_eigenvalues(big, tiny * u(rng), tiny * u(rng), Vec3{u(rng), u(rng), u(rng)},
                                    3.2 * u(rng));
    const Sym3 p = positive_part(s), j = by_jacobi(s);
    ASSERT_LE(norm(p - j), 1e-12 * norm(s)) << "tensor " << k;
  }
}

// The edge of a stress wave holds tensors of 1e-100 Pa and less, which the
// branch-free form once left to Jacobi (its eigenvector test is absolute):
// it scales them by a power of two first, so they are determined, with the
// positive part of the tensor at ordinary size scaled back.
TEST(TensorTest, PositivePartOfTinyTensorsNeedsNoFallback) {
  std::mt19937_64 rng(4242);
  for (int k = 0; k < 5000; ++k) {
    const Sym3 s = random_stress(rng);
    bool determined = false;
    const Sym3 p = positive_part_lanes(s, determined);
    ASSERT_TRUE(determined) << "tensor " << k;
    for (int e : {-120, -250, -300, -1000}) {
      const Sym3 tiny = std::ldexp(1.0, e) * s;
      bool tiny_determined = false;
      const Sym3 q = positive_part_lanes(tiny, tiny_determined);
      ASSERT_TRUE(tiny_determined) << "tensor " << k << " times 2^" << e;
      // The same arithmetic on the same scaled tensor; GCC may contract
      // multiply-adds differently where it inlines the form twice, as here,
      // so equal to a few units in the last place, not bit for bit.
      const Sym3 back = std::ldexp(1.0, -e) * q;
      ASSERT_LE(norm(back - p), 4e-16 * norm(s)) << "tensor " << k << " times 2^" << e;
    }
    // Not a power of two: the same to round-off, and Jacobi's answer.
    const Sym3 small = 1e-90 * s;
    bool small_determined = false;
    const Sym3 q = positive_part_lanes(small, small_determined);
    ASSERT_TRUE(small_determined) << "tensor " << k;
    ASSERT_LE(norm(q - by_jacobi(small)), 1e-12 * norm(small)) << "tensor " << k;
  }
}

}  // namespace
}  // namespace lamina
