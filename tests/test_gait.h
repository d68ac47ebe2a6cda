// A periodic gait built by hand from the model, for the tests that need a
// gait before (or without) the optimizer's: one step from the post-impact
// posture R qf to the paper's pre-impact posture qf (Table 2, projected),
//
//   q(t) = H(t) + b sin^2(pi t / T),
//
// H the cubic Hermite curve with H(0) = R qf, H(T) = qf, H'(T) = v_minus
// and H'(0) = v_plus, the rate the impact map gives at (qf, v_minus); the
// sin^2 bump (zero value and slope at both ends) lifts the swing foot.
// So x(0) = Delta(x(N)) holds exactly (eq. 21), and u = M qdd + h is the
// torque that makes it an exact solution of eq. 1.  It is not optimal, and
// not a gait the PD can walk on for long: only a smooth, periodic reference.
#ifndef BIPED_TESTS_TEST_GAIT_H_
#define BIPED_TESTS_TEST_GAIT_H_

#include <cmath>

#include "biped/gait.h"
#include "biped/io.h"
#include "biped/model.h"

namespace biped {
namespace testing {

struct TestGaitShape {
  double T = 0.8;
  int N = 50;
  // Bump on q at mid-step and the pre-impact rates.  Found by a random
  // search (once, by hand) for a step inside Table 2's box whose swing foot
  // clears the ground by > 2 cm away from its ends and lands at ~0.5 m/s,
  // whose old stance foot lifts off after the impact, with f1v > 500 N,
  // |f1h| / f1v < 0.25 and small torques (|u1| < 35, |u_i| < 100 N*m).
  Vec5<double> bump = (Vec5<double>() << 0.2, -0.21, -0.25, 0.25, 0.35).finished();
  Vec5<double> v_end = (Vec5<double>() << 1.76, -1.01, -0.55, 1.24, -0.71).finished();
};

inline Gait MakeTestGait(const TestGaitShape& shape = TestGaitShape()) {
  const BipedModel model;
  const double T = shape.T;
  const Vec5<double> q_end = PaperPreImpactPosture(model);
  const Vec5<double> q_begin = BipedModel::Relabel(q_end);
  const Vec5<double>& v_end = shape.v_end;
  const Vec5<double> v_begin = model.Impact(q_end, v_end).qd_plus;
  const double kPi = std::acos(-1.0);

  Gait gait;
  gait.T = T;
  gait.N = shape.N;
  gait.vd = 0.5;
  gait.cost = 0.0;
  gait.SetHeader("T", FormatDouble(T));
  gait.SetHeader("N", std::to_string(shape.N));
  gait.SetHeader("vd", "0.5");
  gait.SetHeader("cost", "0");
  gait.SetHeader("source", "tests/test_gait.h");
  for (int j = 0; j <= shape.N; ++j) {
    const double t = j * T / shape.N;
    const double s = t / T;
    // Cubic Hermite basis and its derivatives in t.
    const double h00 = 2 * s * s * s - 3 * s * s + 1, h10 = s * s * s - 2 * s * s + s;
    const double h01 = -2 * s * s * s + 3 * s * s, h11 = s * s * s - s * s;
    const double d00 = (6 * s * s - 6 * s) / T, d10 = (3 * s * s - 4 * s + 1) / T;
    const double d01 = (-6 * s * s + 6 * s) / T, d11 = (3 * s * s - 2 * s) / T;
    const double dd00 = (12 * s - 6) / (T * T), dd10 = (6 * s - 4) / (T * T);
    const double dd01 = (-12 * s + 6) / (T * T), dd11 = (6 * s - 2) / (T * T);
    const double w = kPi / T;
    const double bump = std::sin(w * t) * std::sin(w * t);
    const double bump_d = w * std::sin(2 * w * t);
    const double bump_dd = 2 * w * w * std::cos(2 * w * t);
    GaitNode node;
    node.t = t;
    node.q = h00 * q_begin + h10 * T * v_begin + h01 * q_end + h11 * T * v_end +
             bump * shape.bump;
    node.qd = d00 * q_begin + d10 * T * v_begin + d01 * q_end + d11 * T * v_end +
              bump_d * shape.bump;
    node.qdd = dd00 * q_begin + dd10 * T * v_begin + dd01 * q_end + dd11 * T * v_end +
               bump_dd * shape.bump;
    node.u = model.InverseDynamics(node.q, node.qd, node.qdd, Vec2<double>(0.0, 0.0));
    gait.nodes.push_back(node);
  }
  // Exactly periodic: the end points were set from the impact map.
  gait.nodes.front().q = q_begin;
  gait.nodes.front().qd = v_begin;
  gait.nodes.back().q = q_end;
  gait.nodes.back().qd = v_end;
  return gait;
}

}  // namespace testing
}  // namespace biped

#endif  // BIPED_TESTS_TEST_GAIT_H_
