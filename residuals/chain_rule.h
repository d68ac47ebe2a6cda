// Cheaper Jacobians for functors whose expensive part reads few inputs: a
// function f of an input vector x (a posture, say) evaluated with Jets over
// x's K entries instead of over all of the functor's parameters, then
// composed with the derivatives of x by the chain rule,
//
//   y = f(x(p)):   y.a = f(x.a),   y.v = sum_i df/dx_i x_i.v.
//
// The derivatives are the same as Ceres' autodiff of f(x(p)) up to round-off;
// a Jet over 21 parameters then costs the model's work once over 5 entries.
// For a scalar type other than ceres::Jet (double; the second-order jets of
// src/hessian_jet.h) f is evaluated directly.
#ifndef BIPED_RESIDUALS_CHAIN_RULE_H_
#define BIPED_RESIDUALS_CHAIN_RULE_H_

#include "Eigen/Core"
#include "ceres/jet.h"

namespace biped {

// f(x) for f: K entries -> one value; f is generic in its scalar type.
template <int K, typename T, typename F>
T ComposeScalar(const F& f, const Eigen::Matrix<T, K, 1>& x) {
  return f(x);
}
template <int K, int N, typename F>
ceres::Jet<double, N> ComposeScalar(const F& f, const Eigen::Matrix<ceres::Jet<double, N>, K, 1>& x) {
  using Inner = ceres::Jet<double, K>;
  Eigen::Matrix<Inner, K, 1> seeded;
  for (int i = 0; i < K; ++i) seeded(i) = Inner(x(i).a, i);
  const Inner y = f(seeded);
  ceres::Jet<double, N> out(y.a);
  for (int i = 0; i < K; ++i) out.v += y.v[i] * x(i).v;
  return out;
}

}  // namespace biped

#endif  // BIPED_RESIDUALS_CHAIN_RULE_H_
