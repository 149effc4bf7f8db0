#include "gain_common.h"

#include <Eigen/LU>
#include <algorithm>
#include <stdexcept>

#include "ddrive/core/angle.h"
#include "ddrive/core/riccati.h"

namespace ddrive::detail {

void check_weights_and_period(const StateMatrix& q, const InputWeight& r, double dt) {
  if (auto problem = check_state_weight(q)) throw std::invalid_argument(*problem);
  if (auto problem = check_input_weight(r)) throw std::invalid_argument(*problem);
  if (!std::isfinite(dt) || dt <= 0.0)
    throw std::invalid_argument("dt must be finite and positive");
}

double spectral_radius_2x2(const Eigen::Matrix2d& m) {
  if (!m.allFinite()) return std::nan("");
  const double half_trace = 0.5 * m.trace();
  const double discriminant = half_trace * half_trace - m.determinant();
  if (discriminant >= 0.0) {
    const double root = std::sqrt(discriminant);
    return std::max(std::abs(half_trace + root), std::abs(half_trace - root));
  }
  return std::sqrt(m.determinant());  // a complex pair: |lambda|^2 = det
}

double spectral_radius_3x3(const Eigen::Matrix3d& m) {
  if (!m.allFinite()) return std::nan("");
  // lambda^3 + b lambda^2 + c lambda + d = 0 with b = -tr, c = the sum of the principal 2x2
  // minors, d = -det; lambda = t - b / 3 gives t^3 + p t + q = 0.
  const double b = -m.trace();
  const double c = m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0) + m(0, 0) * m(2, 2) - m(0, 2) * m(2, 0) +
                   m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1);
  const double d = -m.determinant();
  const double p = c - b * b / 3.0;
  const double q = 2.0 * b * b * b / 27.0 - b * c / 3.0 + d;
  const double shift = -b / 3.0;
  const double discriminant = 0.25 * q * q + p * p * p / 27.0;
  if (discriminant > 0.0) {
    // One real root and a complex pair.
    const double root = std::sqrt(discriminant);
    const double u = std::cbrt(-0.5 * q + root);
    const double v = std::cbrt(-0.5 * q - root);
    const double real = u + v + shift;
    const double pair_re = -0.5 * (u + v) + shift;
    const double pair_im = 0.5 * std::sqrt(3.0) * (u - v);
    return std::max(std::abs(real), std::hypot(pair_re, pair_im));
  }
  // Three real roots (p <= 0).
  if (p == 0.0) return std::abs(shift);
  const double radius = 2.0 * std::sqrt(-p / 3.0);
  const double cosine = std::clamp(3.0 * q / (p * radius), -1.0, 1.0);
  const double phi = std::acos(cosine) / 3.0;
  double largest = 0.0;
  for (int k = 0; k < 3; ++k) {
    largest = std::max(largest, std::abs(radius * std::cos(phi - 2.0 * kPi * k / 3.0) + shift));
  }
  return largest;
}

}  // namespace ddrive::detail
