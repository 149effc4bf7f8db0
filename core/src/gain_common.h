// What the LQR and LQI solvers share: the checks on their weights and period, the rotation
// shortcut (when K(theta) = K(0) T(theta)^T) and closed-form eigenvalues of small closed loops.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <complex>

#include "ddrive/core/types.h"

namespace ddrive::detail {

// @throws std::invalid_argument naming what is wrong with Q or R (check_state_weight(),
//         check_input_weight()) or dt [s] when it is not finite and positive.
void check_weights_and_period(const StateMatrix& q, const InputWeight& r, double dt);

// T^T Q T = Q for every T = blockdiag(Rot(theta), I) exactly when Q's xy block is q I with no
// xy-theta terms: then A(theta) = T A(0) T^T, B(theta) = T B(0) and K(theta) = K(0) T^T.
inline bool rotation_invariant(const StateMatrix& q) {
  return q(0, 0) == q(1, 1) && q(0, 1) == 0.0 && q(0, 2) == 0.0 && q(1, 2) == 0.0;
}
// Rotation invariant and R diagonal: at theta = 0 the problem splits into the part V drives
// and the part omega drives.
inline bool decoupled(const StateMatrix& q, const InputWeight& r) {
  return rotation_invariant(q) && r(0, 1) == 0.0;
}

// T = blockdiag(Rot(theta), I_{N-2}), N x N.
template <int N>
Eigen::Matrix<double, N, N> frame_rotation(double theta) {
  Eigen::Matrix<double, N, N> t = Eigen::Matrix<double, N, N>::Identity();
  const double c = std::cos(theta);
  const double s = std::sin(theta);
  t(0, 0) = c;
  t(0, 1) = -s;
  t(1, 0) = s;
  t(1, 1) = c;
  return t;
}

// The eigenvalues of [[m00, m01], [m10, m11]] from its characteristic polynomial:
// lambda = tr / 2 +- sqrt((tr / 2)^2 - det).
inline std::array<std::complex<double>, 2> eigenvalues_2x2(double m00, double m01, double m10,
                                                           double m11) {
  const double half_trace = 0.5 * (m00 + m11);
  const double discriminant = half_trace * half_trace - (m00 * m11 - m01 * m10);
  const std::complex<double> root = std::sqrt(std::complex<double>(discriminant, 0.0));
  return {half_trace + root, half_trace - root};
}

template <std::size_t N>
double largest_magnitude(const std::array<std::complex<double>, N>& values) {
  double largest = 0.0;
  for (const std::complex<double>& value : values) largest = std::max(largest, std::abs(value));
  return largest;
}

// The largest |eigenvalue| in closed form (an eigensolver costs more than the rest of the
// gain): the quadratic's roots for 2x2, Cardano's for 3x3; NaN when m is not finite.
double spectral_radius_2x2(const Eigen::Matrix2d& m);
double spectral_radius_3x3(const Eigen::Matrix3d& m);

}  // namespace ddrive::detail
