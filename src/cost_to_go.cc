#include "biped/cost_to_go.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include "Eigen/Cholesky"
#include "Eigen/Eigenvalues"
#include "Eigen/LU"
#include "Eigen/QR"
#include "Eigen/SVD"
#include "biped/io.h"
#include "ceres/cost_function.h"
#include "glog/logging.h"
#include "residuals/rhc_impact_map.h"
#include "residuals/rhc_stage_cost.h"
#include "residuals/rhc_step_model.h"

namespace biped {
namespace {

const Vec2<double> kNoForce = Vec2<double>::Zero();

// Value and Jacobian (row-major, one block per parameter) of a cost function
// with parameter blocks of 10 and 5 (or 10 alone).
template <int kRows>
void Linearize(const ceres::CostFunction& cost, const double* x, const double* u,
               Eigen::Matrix<double, kRows, 1>* value,
               Eigen::Matrix<double, kRows, 10, Eigen::RowMajor>* jx,
               Eigen::Matrix<double, kRows, 5, Eigen::RowMajor>* ju) {
  const double* params[2] = {x, u};
  double* jacobians[2] = {jx->data(), ju != nullptr ? ju->data() : nullptr};
  CHECK(cost.Evaluate(params, value->data(), jacobians));
}

using Mat15 = Eigen::Matrix<double, 15, 15>;

Vec10 StateOf(const GaitState& s) {
  Vec10 x;
  x << s.q, s.qd;
  return x;
}

}  // namespace

void StepModelHessians(const BipedModel& model, double h, const Vec10& x, const Vec5<double>& u,
                       std::vector<Mat15>* hessians, double step) {
  std::unique_ptr<ceres::CostFunction> f(RhcStepModel::Create(&model, h));
  Eigen::Matrix<double, 15, 1> z;
  z << x, u;
  // Jacobian (10 x 15) of the step at z.
  auto jacobian = [&](const Eigen::Matrix<double, 15, 1>& at) {
    Vec10 value;
    Eigen::Matrix<double, 10, 10, Eigen::RowMajor> jx;
    Eigen::Matrix<double, 10, 5, Eigen::RowMajor> ju;
    Linearize<10>(*f, at.data(), at.data() + 10, &value, &jx, &ju);
    Eigen::Matrix<double, 10, 15> j;
    j << jx, ju;
    return j;
  };
  hessians->assign(10, Mat15::Zero());
  for (int c = 0; c < 15; ++c) {
    const double delta = step * std::max(1.0, std::abs(z(c)));
    Eigen::Matrix<double, 15, 1> plus = z, minus = z;
    plus(c) += delta;
    minus(c) -= delta;
    const Eigen::Matrix<double, 10, 15> dj = (jacobian(plus) - jacobian(minus)) / (2.0 * delta);
    for (int i = 0; i < 10; ++i) (*hessians)[i].row(c) = dj.row(i);
  }
  for (Mat15& m : *hessians) m = 0.5 * (m + m.transpose()).eval();
}

std::optional<OptionError> CostToGoOptions::Validate() const {
  if (!(step_s > 0.0 && step_s <= 0.1)) return OptionError{"step_s", "must be in (0, 0.1] s"};
  for (const auto& [field, w] : {std::pair<const char*, double>{"wu", wu}, {"wv", wv},
                                 {"wr", wr}}) {
    if (!(w >= 0.0 && std::isfinite(w))) return OptionError{field, "must be a finite number >= 0"};
  }
  if (!(wu > 0.0)) return OptionError{"wu", "must be > 0 (the step's torque Hessian)"};
  if (!(epsilon > 0.0 && epsilon < 1.0)) return OptionError{"epsilon", "must be in (0, 1)"};
  if (!std::isfinite(vd_mps)) return OptionError{"vd_mps", "must be finite"};
  if (!(tolerance > 0.0 && tolerance < 1.0)) return OptionError{"tolerance", "must be in (0, 1)"};
  if (max_strides < 1) return OptionError{"max_strides", "must be >= 1"};
  if (!(active_tolerance_rad >= 0.0)) return OptionError{"active_tolerance_rad", "must be >= 0"};
  if (!(eigenvalue_floor >= 0.0 && eigenvalue_floor < 1.0)) {
    return OptionError{"eigenvalue_floor", "must be in [0, 1)"};
  }
  return std::nullopt;
}

bool CostToGo::Compute(const BipedModel& model, const Gait& gait, const CostToGoOptions& o,
                       CostToGo* out, std::string* why) {
  if (const std::optional<OptionError> e = o.Validate()) {
    *why = e->field + ": " + e->message;
    return false;
  }
  if (!(gait.T > 0.0) || gait.nodes.size() < 2) {
    *why = "the gait has no duration";
    return false;
  }
  CostToGo c;
  // The grid: the first step short, the last ending at T.
  const int num_steps = std::max(1, static_cast<int>(std::ceil(gait.T / o.step_s - 1e-9)));
  const double first = gait.T - (num_steps - 1) * o.step_s;
  c.nodes_.resize(num_steps + 1);
  for (int k = 0; k <= num_steps; ++k) {
    CostToGoNode& n = c.nodes_[k];
    n.s = k == 0 ? 0.0 : (k == num_steps ? gait.T : first + (k - 1) * o.step_s);
    n.x = StateOf(InterpolateGait(gait, n.s));
  }

  // The steps' linear models and running costs about the nominal torques
  // (and with second_order the dynamics' Hessians).
  std::vector<std::vector<Mat15>> step_hessians(o.second_order ? num_steps : 0);
  for (int k = 0; k < num_steps; ++k) {
    CostToGoNode& n = c.nodes_[k];
    const Vec10& x0 = n.x;
    const Vec10& x1 = c.nodes_[k + 1].x;
    n.h = c.nodes_[k + 1].s - n.s;
    const double h = n.h;
    n.gamma = o.discounted ? std::pow(o.epsilon, h) : 1.0;
    const Vec5<double> q0 = x0.head<5>(), qd0 = x0.tail<5>();
    const Vec5<double> qdd = 0.5 * (2.0 * (x1.head<5>() - q0 - h * qd0) / (h * h) +
                                    (x1.tail<5>() - qd0) / h);
    n.u_nominal = model.InverseDynamics(q0, qd0, qdd, kNoForce);
    // With the ankle's torque fixed, u1 is the gait's (Table 2: 0), and the
    // step's defect d carries what that changes.
    if (o.ankle_torque_fixed) n.u_nominal(0) = InterpolateGait(gait, n.s).u(0);

    std::unique_ptr<ceres::CostFunction> step(RhcStepModel::Create(&model, h));
    Vec10 f;
    Eigen::Matrix<double, 10, 10, Eigen::RowMajor> ax;
    Eigen::Matrix<double, 10, 5, Eigen::RowMajor> bu;
    Linearize<10>(*step, x0.data(), n.u_nominal.data(), &f, &ax, &bu);
    n.A = ax;
    n.B = bu;
    n.d = f - x1;
    if (o.second_order) StepModelHessians(model, h, x0, n.u_nominal, &step_hessians[k]);

    std::unique_ptr<ceres::CostFunction> stage(RhcStageCost::Create(
        RhcStageCost(&model, h, o.epsilon, o.wu, o.wv, o.wr, o.vd_mps)));
    Eigen::Matrix<double, 7, 1> r;
    Eigen::Matrix<double, 7, 10, Eigen::RowMajor> jx;
    Eigen::Matrix<double, 7, 5, Eigen::RowMajor> ju;
    Linearize<7>(*stage, x0.data(), n.u_nominal.data(), &r, &jx, &ju);
    Eigen::Matrix<double, 7, 15> j;
    j << jx, ju;
    n.H = j.transpose() * j;
    n.grad = o.stage_gradient ? Eigen::Matrix<double, 15, 1>(j.transpose() * r)
                              : Eigen::Matrix<double, 15, 1>::Zero();
  }

  // The impact: Jacobian of Delta and the saltation of the event.
  const CostToGoNode& last = c.nodes_.back();
  {
    std::unique_ptr<ceres::CostFunction> impact(RhcImpactMap::Create(&model));
    Vec10 x_plus;
    Eigen::Matrix<double, 10, 10, Eigen::RowMajor> jd;
    const double* params[1] = {last.x.data()};
    double* jacobians[1] = {jd.data()};
    CHECK(impact->Evaluate(params, x_plus.data(), jacobians));
    const Mat10 dd = jd;
    const Vec5<double> q_m = last.x.head<5>(), qd_m = last.x.tail<5>();
    Vec10 f_minus, f_plus;
    f_minus << qd_m, model.ForwardDynamics(q_m, qd_m, gait.nodes.back().u, kNoForce);
    f_plus << x_plus.tail<5>(),
        model.ForwardDynamics(Vec5<double>(x_plus.head<5>()), Vec5<double>(x_plus.tail<5>()),
                              gait.nodes.front().u, kNoForce);
    Vec10 grad_y = Vec10::Zero();
    grad_y.head<5>() = model.Jacobian(Point::kSwingFoot, q_m).row(1).transpose();
    const double rate = grad_y.dot(f_minus);  // < 0: the foot comes down
    if (!(rate < 0.0)) {
      *why = "the gait's swing foot does not descend at the impact (dy/dt = " +
             FormatShort(rate) + " m/s)";
      return false;
    }
    c.saltation_ = dd + (f_plus - dd * f_minus) * grad_y.transpose() / rate;
    c.impact_defect_ = x_plus - c.nodes_.front().x;
  }

  // The periodic recursion, stride after stride.
  Mat10 p_next = Mat10::Zero();  // V_0 of the next stride
  Vec10 g_next = Vec10::Zero();
  const Mat10& s = c.saltation_;
  const Vec10& e = c.impact_defect_;
  bool converged = false;
  // The free torques (selection E): all five, or u2..u5 with the ankle's
  // fixed.  Per step, the joints whose posture the step must end at (rows C of
  // q at the next node): the gait's active boxes, and at the last step the
  // final posture (q2..q5 with the ankle fixed: the swing foot's arrival at
  // the ground, the event, then sets q1; all five otherwise).
  const int num_free = o.ankle_torque_fixed ? 4 : 5;
  Eigen::MatrixXd free_torques = Eigen::MatrixXd::Zero(5, num_free);
  for (int i = 0; i < num_free; ++i) free_torques(5 - num_free + i, i) = 1.0;
  std::vector<Eigen::MatrixXd> held(num_steps);
  for (int k = 0; k < num_steps; ++k) {
    std::vector<int> joints;
    const Vec10& next = c.nodes_[k + 1].x;
    for (int i = 0; i < 5; ++i) {
      const bool at_box = o.active_boxes_held &&
                          (std::abs(next(i) - o.q_min(i)) < o.active_tolerance_rad ||
                           std::abs(next(i) - o.q_max(i)) < o.active_tolerance_rad);
      const bool final_row = o.final_posture_fixed && k == num_steps - 1 && i >= 5 - num_free;
      if (at_box || final_row) joints.push_back(i);
    }
    if (static_cast<int>(joints.size()) > num_free) {
      *why = "step " + std::to_string(k) + " holds more joints than it has torques";
      return false;
    }
    held[k] = Eigen::MatrixXd::Zero(joints.size(), 10);
    for (size_t r = 0; r < joints.size(); ++r) held[k](r, joints[r]) = 1.0;
    if (k < num_steps - 1) c.held_rows_ += static_cast<int>(joints.size());
  }

  // With second_order: P's negative eigenvalues (the dynamics' curvature can
  // make it indefinite) raised to zero, the steps counted per stride and the
  // largest relative to P's largest eigenvalue kept.
  auto project = [&c](Mat10* p) {
    const Eigen::SelfAdjointEigenSolver<Mat10> eig(*p);
    const Vec10& lambda = eig.eigenvalues();
    if (lambda.minCoeff() >= 0.0) return;
    ++c.regularized_steps_;
    c.max_regularization_ = std::max(
        c.max_regularization_, -lambda.minCoeff() / std::max(lambda.cwiseAbs().maxCoeff(), 1e-300));
    *p = eig.eigenvectors() * lambda.cwiseMax(0.0).asDiagonal() * eig.eigenvectors().transpose();
    *p = 0.5 * (*p + p->transpose()).eval();
  };
  for (int stride = 1; stride <= o.max_strides && !converged; ++stride) {
    c.regularized_steps_ = 0;
    Mat10 p = s.transpose() * p_next * s;
    p = 0.5 * (p + p.transpose()).eval();
    Vec10 g = s.transpose() * (p_next * e + g_next);
    c.nodes_.back().P = p;
    c.nodes_.back().g = g;
    for (int k = num_steps - 1; k >= 0; --k) {
      CostToGoNode& n = c.nodes_[k];
      const Mat10 pg = n.gamma * p;
      const Vec10 w = pg * n.d + n.gamma * g;
      if (o.second_order) {
        n.curvature.setZero();
        for (int i = 0; i < 10; ++i) n.curvature += w(i) * step_hessians[k][i];
      }
      const Mat15 hk = n.H + n.curvature;
      const Mat5x10 qux = hk.bottomLeftCorner<5, 10>() + n.B.transpose() * pg * n.A;
      const Mat5<double> quu = hk.bottomRightCorner<5, 5>() + n.B.transpose() * pg * n.B;
      const Vec5<double> qu = n.grad.tail<5>() + n.B.transpose() * w;
      const Eigen::MatrixXd& sel = free_torques;
      const Eigen::MatrixXd qvv = sel.transpose() * quu * sel;
      const Eigen::MatrixXd qvx = sel.transpose() * qux;
      const Eigen::VectorXd qv = sel.transpose() * qu;
      // The policy dv = -Kv dx - kv: unconstrained, or with the held rows
      // C (A dx + B E dv + d) = 0 by the null space of G = C B E.
      Eigen::MatrixXd kv_gain;
      Eigen::VectorXd kv_offset;
      const Eigen::MatrixXd& cr = held[k];
      if (cr.rows() == 0) {
        const Eigen::LLT<Eigen::MatrixXd> llt(qvv);
        if (llt.info() != Eigen::Success) {
          *why = "the torque Hessian of step " + std::to_string(k) + " is not positive definite";
          return false;
        }
        kv_gain = llt.solve(qvx);
        kv_offset = llt.solve(qv);
      } else {
        const Eigen::MatrixXd gm = cr * n.B * sel;
        const Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(gm);
        if (cod.rank() < gm.rows()) {
          *why = "step " + std::to_string(k) + " cannot hold its joints";
          return false;
        }
        const Eigen::MatrixXd pinv = cod.pseudoInverse();
        const Eigen::MatrixXd kp = pinv * (cr * n.A);
        const Eigen::VectorXd kp0 = pinv * (cr * n.d);
        kv_gain = kp;
        kv_offset = kp0;
        if (gm.rows() < gm.cols()) {
          const Eigen::JacobiSVD<Eigen::MatrixXd> svd(gm, Eigen::ComputeFullV);
          const Eigen::MatrixXd null = svd.matrixV().rightCols(gm.cols() - gm.rows());
          const Eigen::MatrixXd reduced = null.transpose() * qvv * null;
          const Eigen::LLT<Eigen::MatrixXd> llt(reduced);
          if (llt.info() != Eigen::Success) {
            *why = "the reduced torque Hessian of step " + std::to_string(k) +
                   " is not positive definite";
            return false;
          }
          kv_gain += null * llt.solve(null.transpose() * (qvx - qvv * kp));
          kv_offset += null * llt.solve(null.transpose() * (qv - qvv * kp0));
        }
      }
      n.K = sel * kv_gain;
      n.k = sel * kv_offset;
      // V_k of that affine policy, exactly: l(dx, du) + gamma V_k+1(A dx + B du + d)
      // (with second_order, l's Hessian carries the dynamics' curvature).
      Eigen::Matrix<double, 15, 10> m;
      m << Mat10::Identity(), -n.K;
      Eigen::Matrix<double, 15, 1> m0;
      m0 << Vec10::Zero(), -n.k;
      const Mat10 a_cl = n.A - n.B * n.K;
      const Vec10 d_cl = n.d - n.B * n.k;
      const Vec10 g_new =
          m.transpose() * (hk * m0 + n.grad) + a_cl.transpose() * (pg * d_cl + n.gamma * g);
      p = m.transpose() * hk * m + a_cl.transpose() * pg * a_cl;
      p = 0.5 * (p + p.transpose()).eval();
      if (o.second_order) project(&p);
      g = g_new;
      n.P = p;
      n.g = g;
    }
    const double scale_p = std::max(p.cwiseAbs().maxCoeff(), 1e-300);
    const double scale_g = std::max(g.cwiseAbs().maxCoeff(), 1e-300);
    c.last_change_ = std::max((p - p_next).cwiseAbs().maxCoeff() / scale_p,
                              (g - g_next).cwiseAbs().maxCoeff() / scale_g);
    converged = stride > 1 && c.last_change_ < o.tolerance;
    c.strides_ = stride;
    p_next = p;
    g_next = g;
  }
  if (!converged) {
    *why = "the recursion is not periodic after " + std::to_string(o.max_strides) +
           " strides (last relative change " + FormatShort(c.last_change_) + ")";
    return false;
  }

  if (o.gait_fixed_point) {
    for (int k = 0; k < num_steps; ++k) {
      const CostToGoNode& n = c.nodes_[k];
      CostToGoNode& next = c.nodes_[k + 1];
      const Vec5<double> target =
          -n.grad.tail<5>() / n.gamma - n.B.transpose() * (next.P * n.d);
      const Mat5<double> btb = n.B.transpose() * n.B;
      next.g += n.B * btb.ldlt().solve(target - n.B.transpose() * next.g);
    }
  }

  // The endpoint's square roots, with the eigenvalue floor.
  c.min_ratio_ = 1.0;
  for (CostToGoNode& n : c.nodes_) {
    const Eigen::SelfAdjointEigenSolver<Mat10> eig(n.P);
    Vec10 lambda = eig.eigenvalues();
    const double top = lambda.maxCoeff();
    if (!(top > 0.0)) {
      *why = "P at s = " + FormatShort(n.s) + " has no positive eigenvalue";
      return false;
    }
    c.min_ratio_ = std::min(c.min_ratio_, lambda.minCoeff() / top);
    const double floor = o.eigenvalue_floor * top;
    for (int i = 0; i < 10; ++i) {
      if (lambda(i) < floor) {
        lambda(i) = floor;
        ++c.floored_;
      }
    }
    const Vec10 root = lambda.cwiseSqrt();
    n.R = root.asDiagonal() * eig.eigenvectors().transpose();
    n.c = root.cwiseInverse().asDiagonal() * (eig.eigenvectors().transpose() * n.g);
  }

  // The LQ closed loop's monodromy.
  Mat10 phi = Mat10::Identity();
  for (int k = 0; k < num_steps; ++k) {
    const CostToGoNode& n = c.nodes_[k];
    phi = ((n.A - n.B * n.K) * phi).eval();
  }
  c.monodromy_ = s * phi;
  *out = std::move(c);
  return true;
}

int CostToGo::NearestNode(double s) const {
  if (s >= nodes_.back().s) return static_cast<int>(nodes_.size()) - 1;
  int best = 0;
  for (int k = 1; k < static_cast<int>(nodes_.size()); ++k) {
    if (std::abs(nodes_[k].s - s) < std::abs(nodes_[best].s - s)) best = k;
  }
  return best;
}

void CostToGo::RollOut(const BipedModel& model, const Vec10& x0, int strides,
                       std::vector<double>* max_deviation) const {
  max_deviation->assign(strides, 0.0);
  const int num_steps = static_cast<int>(nodes_.size()) - 1;
  std::unique_ptr<ceres::CostFunction> impact(RhcImpactMap::Create(&model));
  std::vector<std::unique_ptr<ceres::CostFunction>> steps(num_steps);
  for (int k = 0; k < num_steps; ++k) {
    steps[k].reset(RhcStepModel::Create(&model, nodes_[k].h));
  }
  Vec10 x = x0;
  for (int stride = 0; stride < strides; ++stride) {
    double& worst = (*max_deviation)[stride];
    worst = (x - nodes_.front().x).head<5>().cwiseAbs().maxCoeff();
    for (int k = 0; k < num_steps && std::isfinite(worst); ++k) {
      const CostToGoNode& n = nodes_[k];
      const Vec5<double> u = n.u_nominal - n.K * (x - n.x) - n.k;
      const double* params[2] = {x.data(), u.data()};
      Vec10 next;
      if (!steps[k]->Evaluate(params, next.data(), nullptr)) next.setConstant(NAN);
      x = next;
      const double dev = (x - nodes_[k + 1].x).head<5>().cwiseAbs().maxCoeff();
      worst = std::isfinite(dev) ? std::max(worst, dev) : INFINITY;
    }
    if (!std::isfinite(worst)) {
      for (int r = stride; r < strides; ++r) (*max_deviation)[r] = INFINITY;
      return;
    }
    const double* params[1] = {x.data()};
    Vec10 plus;
    if (!impact->Evaluate(params, plus.data(), nullptr)) plus.setConstant(NAN);
    x = plus;
  }
}

std::vector<std::complex<double>> CostToGo::Multipliers() const {
  const Eigen::EigenSolver<Mat10> eig(monodromy_);
  std::vector<std::complex<double>> m(eig.eigenvalues().data(), eig.eigenvalues().data() + 10);
  std::sort(m.begin(), m.end(), [](const std::complex<double>& a, const std::complex<double>& b) {
    return std::abs(a) > std::abs(b);
  });
  return m;
}

}  // namespace biped
