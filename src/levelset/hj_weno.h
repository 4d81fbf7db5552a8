// One-sided derivatives for Hamilton-Jacobi equations and Godunov's monotone Hamiltonian for
// H(grad phi) = F |grad phi| (internal to lm_levelset; used by the PDE morph engine).
//
// All derivatives here work on differences of neighbouring samples divided by the voxel size, i.e. in
// "per voxel" units where a signed distance has |grad| = 1. weno5 is written for float and for GCC/Clang
// vector types alike (only + - * / with float constants), so the engine evaluates a block row of 8
// samples at once.
#pragma once
#include <algorithm>

namespace lm::detail {

// HJ-WENO5 (Jiang & Peng, SIAM J. Sci. Comput. 21, 2000; Osher & Fedkiw, ch. 3.4): the fifth-order
// weighted combination of the three third-order ENO candidates of a one-sided derivative, from the five
// consecutive differences v1..v5. For the left-biased derivative D- at sample i,
// v_k = (phi[i+k-3] - phi[i+k-4]) / h, k = 1..5; for the right-biased D+, v_k = (phi[i+4-k] - phi[i+3-k]) / h
// (the same formula applied to the mirrored stencil).
//
// The linear weights 0.1, 0.6, 0.3 are divided by (S_k + eps)^2 with S_k the smoothness indicators;
// eps = 1e-6 as in Jiang & Peng for O(1) derivatives (a signed distance has |grad| = 1 in these units).
// The normalised weights are formed with one division: w_k = c_k prod_{j != k} q_j / sum, with
// q_k = (S_k + eps)^2 >= 1e-12, so the products stay far from float underflow.
template <class T>
[[gnu::always_inline]] inline T weno5(const T& v1, const T& v2, const T& v3, const T& v4, const T& v5) {
  constexpr float kEps = 1e-6f;
  const T a = v1 - 2.0f * v2 + v3, b = v2 - 2.0f * v3 + v4, c = v3 - 2.0f * v4 + v5;
  const T e = v1 - 4.0f * v2 + 3.0f * v3, f = v2 - v4, g = 3.0f * v3 - 4.0f * v4 + v5;
  const T s1 = (13.0f / 12.0f) * a * a + 0.25f * e * e + kEps;
  const T s2 = (13.0f / 12.0f) * b * b + 0.25f * f * f + kEps;
  const T s3 = (13.0f / 12.0f) * c * c + 0.25f * g * g + kEps;
  const T q1 = s1 * s1, q2 = s2 * s2, q3 = s3 * s3;
  const T a1 = 0.1f * q2 * q3, a2 = 0.6f * q1 * q3, a3 = 0.3f * q1 * q2;
  const T p1 = (1.0f / 3.0f) * v1 - (7.0f / 6.0f) * v2 + (11.0f / 6.0f) * v3;
  const T p2 = (-1.0f / 6.0f) * v2 + (5.0f / 6.0f) * v3 + (1.0f / 3.0f) * v4;
  const T p3 = (1.0f / 3.0f) * v3 + (5.0f / 6.0f) * v4 - (1.0f / 6.0f) * v5;
  return (a1 * p1 + a2 * p2 + a3 * p3) / (a1 + a2 + a3);
}

// Godunov's scheme for F |grad phi| along one axis, from the one-sided derivatives dm = D- phi and
// dp = D+ phi: the squared upwind derivative (Osher & Fedkiw eq. 6.3 generalised to a sign of F).
//   F > 0 (the front moves towards +grad phi): max(max(dm, 0)^2, min(dp, 0)^2)
//   F < 0:                                     max(min(dm, 0)^2, max(dp, 0)^2)
inline float godunovSq(float dm, float dp, bool positiveSpeed) {
  const float up = positiveSpeed ? std::max(dm, 0.0f) : std::min(dm, 0.0f);
  const float dn = positiveSpeed ? std::min(dp, 0.0f) : std::max(dp, 0.0f);
  return std::max(up * up, dn * dn);
}

// The same without a branch, for float or vector T: with sg = +1 where F > 0 and -1 where F < 0,
// |upwind derivative| = max(sg dm, -sg dp, 0), so godunovUpwind^2 == godunovSq.
template <class T>
[[gnu::always_inline]] inline T maxOf(const T& a, const T& b) {
  return a > b ? a : b;
}
template <class T>
[[gnu::always_inline]] inline T godunovUpwind(const T& dm, const T& dp, const T& sg) {
  return maxOf(maxOf(sg * dm, -sg * dp), T{});
}

}  // namespace lm::detail
