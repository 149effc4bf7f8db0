// The structure-preserving doubling iteration, for any fixed size (internal to core).
// See riccati.cc for the algorithm and its reference.
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>
#include <cmath>

#include "ddrive/core/riccati.h"

namespace ddrive::detail {

template <int N>
struct DoublingResult {
  Eigen::Matrix<double, N, N> h;  // the DARE solution once converged
  bool converged = false;
  int iterations = 0;
};

// From A_0 = A, G_0 = B R^{-1} B^T and H_0 = Q:
//   W       = I + G_k H_k
//   A_{k+1} = A_k W^{-1} A_k
//   G_{k+1} = G_k + A_k W^{-1} G_k A_k^T
//   H_{k+1} = H_k + A_k^T H_k W^{-1} A_k
// until ||H_{k+1} - H_k||_F <= tolerance ||H_{k+1}||_F.
template <int N>
DoublingResult<N> structured_doubling(Eigen::Matrix<double, N, N> ak,
                                      Eigen::Matrix<double, N, N> gk,
                                      Eigen::Matrix<double, N, N> hk,
                                      const DareOptions& options) noexcept {
  using Matrix = Eigen::Matrix<double, N, N>;
  DoublingResult<N> result;
  for (int iteration = 1; iteration <= options.max_iterations; ++iteration) {
    Matrix w = Matrix::Identity();
    w.noalias() += gk * hk;
    // W = I + G H with G, H >= 0 has real eigenvalues >= 1, so det W >= 1: Eigen's closed-form
    // inverse (cofactors, up to 4x4) is safe and cheapest; larger sizes solve by LU.
    Matrix w_inv_a;
    Matrix w_inv_g;
    if constexpr (N <= 4) {
      const Matrix w_inv = w.inverse();
      w_inv_a.noalias() = w_inv * ak;
      w_inv_g.noalias() = w_inv * gk;
    } else {
      const Eigen::PartialPivLU<Matrix> w_lu(w);
      w_inv_a = w_lu.solve(ak);
      w_inv_g = w_lu.solve(gk);
    }

    Matrix h_next = hk;
    h_next.noalias() += ak.transpose() * hk * w_inv_a;  // H + A^T H W^{-1} A
    Matrix g_next = gk;
    g_next.noalias() += ak * w_inv_g * ak.transpose();  // G + A W^{-1} G A^T
    Matrix a_next;
    a_next.noalias() = ak * w_inv_a;  // A W^{-1} A

    const double change = (h_next - hk).norm();
    const double size = h_next.norm();
    // Keep the iterates symmetric: rounding would otherwise let them drift apart.
    hk = 0.5 * (h_next + h_next.transpose());
    gk = 0.5 * (g_next + g_next.transpose());
    ak = a_next;
    result.iterations = iteration;
    if (!std::isfinite(size)) break;
    if (change <= options.tolerance * size) {
      result.converged = true;
      break;
    }
  }
  result.h = hk;
  return result;
}

}  // namespace ddrive::detail
