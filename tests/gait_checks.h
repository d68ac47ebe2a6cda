// Checks that a gait obeys the model, recomputed from the gait's own numbers
// (the file's rows) with the model's functions: shared by the end-to-end
// test of the optimizer and the test of the committed gait file.
#ifndef BIPED_TESTS_GAIT_CHECKS_H_
#define BIPED_TESTS_GAIT_CHECKS_H_

#include <algorithm>
#include <cmath>

#include "biped/bounds.h"
#include "biped/gait.h"
#include "biped/model.h"
#include "gtest/gtest.h"

namespace biped {
namespace testing {

struct GaitTolerances {
  double dynamics_nm = 1e-6;
  double periodicity = 1e-8;
  double inequality = 1e-8;
  double derivative = 1e-9;  // the file's qd, qdd against differences of its q
};

inline void ExpectGaitObeysTheModel(const Gait& gait, const Vec5<double>& qf,
                                    double clearance_m, const GaitTolerances& tol = {}) {
  const BipedModel model;
  const int n = gait.N;
  ASSERT_EQ(static_cast<int>(gait.nodes.size()), n + 1);
  ASSERT_EQ(n % 2, 0);
  const double dt = gait.T / n;
  const auto& x = gait.nodes;
  const Vec2<double> none(0.0, 0.0);

  // The derivatives the file states are the optimizer's (eq. 13-14 and the
  // end rows of docs/conventions.md).
  for (int j = 1; j < n; ++j) {
    const Vec5<double> qd = (x[j + 1].q - x[j - 1].q) / (2 * dt);
    const Vec5<double> qdd = (x[j + 1].q - 2 * x[j].q + x[j - 1].q) / (dt * dt);
    EXPECT_LT((x[j].qd - qd).cwiseAbs().maxCoeff(), tol.derivative) << "row " << j;
    EXPECT_LT((x[j].qdd - qdd).cwiseAbs().maxCoeff(), tol.derivative * 1e2) << "row " << j;
  }
  // Row 0: q(-1) = q(1) - 2 dt qd(0) is the ghost node eq. 13 implies.
  const Vec5<double> ghost = x[1].q - 2 * dt * x[0].qd;
  EXPECT_LT((x[0].qdd - (x[1].q - 2 * x[0].q + ghost) / (dt * dt)).cwiseAbs().maxCoeff(),
            tol.derivative * 1e2);
  // Row N: backward differences of the trajectory itself.
  const Vec5<double> qd_end = (3 * x[n].q - 4 * x[n - 1].q + x[n - 2].q) / (2 * dt);
  EXPECT_LT((x[n].qd - qd_end).cwiseAbs().maxCoeff(), tol.derivative);
  EXPECT_LT((x[n].qdd - (x[n].q - 2 * x[n - 1].q + x[n - 2].q) / (dt * dt))
                .cwiseAbs().maxCoeff(), tol.derivative * 1e2);
  EXPECT_EQ(x[n].u, x[0].u);  // periodic torques

  // eq. 18 at j = 0..N-1.
  for (int j = 0; j < n; ++j) {
    const Vec5<double> defect = model.InverseDynamics(x[j].q, x[j].qd, x[j].qdd, none) - x[j].u;
    EXPECT_LE(defect.cwiseAbs().maxCoeff(), tol.dynamics_nm) << "node " << j;
  }
  // eq. 20 and 21 through the model's impact map.
  EXPECT_LE((x[n].q - qf).cwiseAbs().maxCoeff(), tol.periodicity);
  const ImpactResult<double> impact = model.Impact(x[n].q, x[n].qd);
  EXPECT_LE((x[0].q - impact.q_plus).cwiseAbs().maxCoeff(), tol.periodicity);
  EXPECT_LE((x[0].qd - impact.qd_plus).cwiseAbs().maxCoeff(), tol.periodicity);

  // eq. 24 and the swing foot above the ground.
  for (int j = 1; j < n; ++j) {
    const double height = model.Position(Point::kSwingFoot, x[j].q)(1);
    EXPECT_GE(height, (j == n / 2 ? clearance_m : 0.0) - tol.inequality) << "node " << j;
  }
  // Every box of Table 2.
  const StateBounds sb;
  const TorqueBounds tb = TorqueBounds::Gait();
  for (int j = 0; j <= n; ++j) {
    EXPECT_LE((sb.q_min - x[j].q).maxCoeff(), tol.inequality) << "node " << j;
    EXPECT_LE((x[j].q - sb.q_max).maxCoeff(), tol.inequality) << "node " << j;
    EXPECT_LE((sb.qd_min - x[j].qd).maxCoeff(), tol.inequality) << "node " << j;
    EXPECT_LE((x[j].qd - sb.qd_max).maxCoeff(), tol.inequality) << "node " << j;
    EXPECT_LE((tb.u_min - x[j].u).maxCoeff(), 0.0) << "node " << j;
    EXPECT_LE((x[j].u - tb.u_max).maxCoeff(), 0.0) << "node " << j;
    EXPECT_EQ(x[j].u(0), 0.0);  // no ankle torque
  }
  // Physical validity: the stance foot pressed down, the impact's impulse
  // upward and the old stance foot leaving the ground.
  for (int j = 0; j < n; ++j) {
    const Vec5<double> qdd = model.ForwardDynamics(x[j].q, x[j].qd, x[j].u, none);
    EXPECT_GT(model.GroundReaction(x[j].q, x[j].qd, qdd, none)(1), 0.0) << "node " << j;
  }
  EXPECT_GT(impact.impulse(1), 0.0);
  EXPECT_GT(impact.old_stance_foot_velocity(1), 0.0);
}

}  // namespace testing
}  // namespace biped

#endif  // BIPED_TESTS_GAIT_CHECKS_H_
