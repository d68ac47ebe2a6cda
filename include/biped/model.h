// Planar 5-link biped of the paper's §2 (Table 1): single-support dynamics
// (eq. 1), ground reaction at the stance foot, and the rigid impact map
// (eq. 4).  Written once, templated on the scalar, so that double and
// ceres::Jet share one code path (the optimizer, the controller, the
// simulator and the tests all call these functions).
//
// Coordinates (docs/conventions.md): q = (q1..q5) relative joint angles; the
// absolute angle of link k is
//
//   theta_k = q_1 + ... + q_k,        theta = A q,  A lower-triangular ones,
//
// measured from the upward vertical, positive clockwise.  Every point of the
// robot (joints, link centres of mass) is a fixed linear combination of the
// unit vectors e(theta_i) = (sin theta_i, cos theta_i):
//
//   p = sum_i c_i e(theta_i)                       (stance ankle at the origin)
//
// with constant coefficients c (PointCoefficients()).  Then, with
// B_ij = sum_k m_k c_ki c_kj and G_i = g sum_k m_k c_ki (k over links),
// Lagrange's equations in absolute angles read
//
//   M_th(theta)_ij = B_ij cos(theta_i - theta_j) + I_i delta_ij
//   h_th_i         = sum_j B_ij sin(theta_i - theta_j) thetadot_j^2
//                    - G_i sin(theta_i)
//
// and in relative coordinates M = A^T M_th A, h = A^T h_th (eq. 1).
#ifndef BIPED_MODEL_H_
#define BIPED_MODEL_H_

#include <array>
#include <cmath>
#include <limits>

#include "Eigen/Core"
#include "Eigen/Cholesky"

namespace biped {

constexpr int kNumJoints = 5;

template <typename T>
using Vec2 = Eigen::Matrix<T, 2, 1>;
template <typename T>
using Vec5 = Eigen::Matrix<T, 5, 1>;
template <typename T>
using Mat5 = Eigen::Matrix<T, 5, 5>;
template <typename T>
using Mat25 = Eigen::Matrix<T, 2, 5>;

// One rigid link.  com_from_proximal_m is the paper's lcm, measured from the
// link's joint nearer the hip (the knee for a calf, the hip for a thigh and
// for the torso).
struct LinkParameters {
  double mass_kg;
  double inertia_kgm2;  // about the link's own centre of mass
  double length_m;
  double com_from_proximal_m;
};

// Table 1 of the paper.  The two legs are identical.
struct ModelParameters {
  LinkParameters calf = {6.90, 0.15, 0.38, 0.24};
  LinkParameters thigh = {5.68, 0.10, 0.39, 0.19};
  LinkParameters torso = {50.00, 1.50, 0.80, 0.29};
  double gravity_mps2 = 9.81;

  // The paper's model error (§4.2): the torso's mass and inertia times scale.
  ModelParameters WithTorsoMassScale(double scale) const;
};

// Points of the robot whose position is a combination of e(theta_i).
enum class Point {
  kStanceKnee = 0,
  kHip,
  kTorsoTop,
  kSwingKnee,
  kSwingFoot,
  kStanceCalfCom,
  kStanceThighCom,
  kTorsoCom,
  kSwingThighCom,
  kSwingCalfCom,
};
constexpr int kNumPoints = 10;
// Link k (0..4: stance calf, stance thigh, torso, swing thigh, swing calf) has
// absolute angle theta_k and its centre of mass at LinkCom(k).
constexpr Point LinkCom(int k) {
  return static_cast<Point>(static_cast<int>(Point::kStanceCalfCom) + k);
}
const char* PointName(Point p);

// Result of the impact map of eq. 4 at a pre-impact state.
template <typename T>
struct ImpactResult {
  Vec5<T> q_plus;   // R q-, relabelled (the old swing leg is the new stance leg)
  Vec5<T> qd_plus;  // R Delta_qd(q-) qd-, relabelled
  // Impulse on the new stance foot (the old swing foot), N*s, world x-y.
  // No rebound and no slip need impulse.y() > 0.
  Vec2<T> impulse;
  // Velocity of the old stance foot just after the impact, m/s.  The paper's
  // assumption that it lifts off "without interaction" needs y() > 0.
  Vec2<T> old_stance_foot_velocity;
};

class BipedModel {
 public:
  explicit BipedModel(const ModelParameters& parameters = ModelParameters());

  const ModelParameters& parameters() const { return parameters_; }
  double total_mass_kg() const { return total_mass_kg_; }
  // c_i of a point: p = sum_i c_i e(theta_i).
  const std::array<double, kNumJoints>& PointCoefficients(Point p) const {
    return point_coeff_[static_cast<int>(p)];
  }

  // --- Kinematics (stance ankle at the origin) -----------------------------
  template <typename T>
  static Vec5<T> AbsoluteAngles(const Vec5<T>& q);
  template <typename T>
  Vec2<T> Position(Point p, const Vec5<T>& q) const;
  // d Position / d q (2x5).
  template <typename T>
  Mat25<T> Jacobian(Point p, const Vec5<T>& q) const;
  template <typename T>
  Vec2<T> Velocity(Point p, const Vec5<T>& q, const Vec5<T>& qd) const;
  // Jdot(q, qd) qd: the part of the point's acceleration that does not depend
  // on qdd, so that pddot = J qdd + JdotQd.
  template <typename T>
  Vec2<T> JdotQd(Point p, const Vec5<T>& q, const Vec5<T>& qd) const;

  // --- Dynamics, eq. 1: M(q) qdd + h(q, qd) = u (+ J_hip^T f_hip) ----------
  template <typename T>
  void MassMatrixAndBias(const Vec5<T>& q, const Vec5<T>& qd, Mat5<T>* M,
                         Vec5<T>* h) const;
  template <typename T>
  Mat5<T> MassMatrix(const Vec5<T>& q) const;
  template <typename T>
  Vec5<T> Bias(const Vec5<T>& q, const Vec5<T>& qd) const;
  // qdd = M^-1 (u - h + J_hip^T f_hip); f_hip is a world force at the hip (N).
  template <typename T>
  Vec5<T> ForwardDynamics(const Vec5<T>& q, const Vec5<T>& qd,
                          const Vec5<T>& u, const Vec2<T>& f_hip) const;
  // u = M qdd + h - J_hip^T f_hip.
  template <typename T>
  Vec5<T> InverseDynamics(const Vec5<T>& q, const Vec5<T>& qd,
                          const Vec5<T>& qdd, const Vec2<T>& f_hip) const;

  // Ground reaction (f1h, f1v) on the stance foot under the motion (q, qd,
  // qdd).  From the extended model (stance foot a free point (x0, y0), two
  // more coordinates): the (x0, y0) rows of its Lagrange equations are
  //   m_tot (x0dd, y0dd) + sum_k m_k pddot_k + m_tot g (0, 1) = F + f_hip,
  // and with the foot pinned (x0dd = y0dd = 0) they give F = (f1h, f1v).
  // Used by eq. 16 and by xcop = -u1 / f1v.
  template <typename T>
  Vec2<T> GroundReaction(const Vec5<T>& q, const Vec5<T>& qd,
                         const Vec5<T>& qdd, const Vec2<T>& f_hip) const;

  // Impact map Delta of eq. 4.  Rigid, instantaneous, inelastic: in the
  // extended coordinates qe = (x0, y0, q) with extended inertia Me and E the
  // Jacobian of the swing foot,
  //   Me (qe+ - qe-) = E^T Lambda,     E qe+ = 0      (no rebound, no slip),
  // the old stance foot free to leave (no impulse on it).  Then relabelled
  // with R.  qe- = (0, 0, qd-): the stance foot is at rest before the impact.
  template <typename T>
  ImpactResult<T> Impact(const Vec5<T>& q_minus, const Vec5<T>& qd_minus) const;

  // --- Energy (checks and diagnostics) --------------------------------------
  template <typename T>
  T KineticEnergy(const Vec5<T>& q, const Vec5<T>& qd) const;
  template <typename T>
  T PotentialEnergy(const Vec5<T>& q) const;

  // Relabelling R of eq. 4 (docs/conventions.md): q1+ = q1+..+q5, q2+ = -q5,
  // q3+ = -q4, q4+ = -q3, q5+ = -q2.  R R = I.
  template <typename T>
  static Vec5<T> Relabel(const Vec5<T>& q);
  static Mat5<double> RelabelMatrix();

 private:
  // sin and cos of the absolute angles.
  template <typename T>
  struct Trig {
    std::array<T, kNumJoints> s, c;
  };
  template <typename T>
  static Trig<T> ComputeTrig(const Vec5<T>& q);
  template <typename T>
  Vec2<T> PositionFromTrig(Point p, const Trig<T>& tr) const;
  // Jacobian in absolute angles, column i = c_i (cos theta_i, -sin theta_i).
  template <typename T>
  Mat25<T> AbsoluteJacobianFromTrig(const std::array<double, kNumJoints>& c,
                                    const Trig<T>& tr) const;
  // Columns of J_th A: column j = sum_{i >= j} column i of J_th.
  template <typename T>
  static Mat25<T> ToRelative(const Mat25<T>& j_abs);

  ModelParameters parameters_;
  double total_mass_kg_;
  std::array<std::array<double, kNumJoints>, kNumPoints> point_coeff_;
  // B_ij = sum_k m_k c_ki c_kj, mass_moment_i = sum_k m_k c_ki, inertia_k.
  std::array<std::array<double, kNumJoints>, kNumJoints> b_;
  std::array<double, kNumJoints> mass_moment_;
  std::array<double, kNumJoints> inertia_;
};

// A pre-impact posture from absolute link angles theta1..theta5 (the way
// Table 2 lists qf), with the swing calf alone rotated so that the swing foot
// touches the ground (docs/conventions.md):
//   theta5 = sign(theta5) arccos((lc cos theta1 + lt cos theta2 - lt cos theta4) / lc),
// returned in relative coordinates.  False if no swing-calf angle reaches the
// ground.
bool PreImpactPostureFromAbsoluteAngles(const BipedModel& model, const Vec5<double>& theta,
                                        Vec5<double>* q);
// Table 2's qf = [0.32, 0.25, 0.09, -0.32, -0.25] through the projection above.
Vec5<double> PaperPreImpactPosture(const BipedModel& model);
// Table 2's qf as printed (absolute link angles).
Vec5<double> PaperPreImpactAbsoluteAngles();

// Pitch of the left thigh, eq. 33: theta2 while the left leg is in stance,
// theta4 while it swings; the rate is the matching derivative.
struct ThighPitch {
  double pitch_rad;
  double rate_radps;
};
ThighPitch LeftThighPitch(const Vec5<double>& q, const Vec5<double>& qd,
                          bool left_leg_in_stance);

// ===========================================================================
// Implementation of the templates.
// ===========================================================================

template <typename T>
Vec5<T> BipedModel::AbsoluteAngles(const Vec5<T>& q) {
  Vec5<T> theta;
  theta(0) = q(0);
  for (int i = 1; i < kNumJoints; ++i) theta(i) = theta(i - 1) + q(i);
  return theta;
}

template <typename T>
typename BipedModel::Trig<T> BipedModel::ComputeTrig(const Vec5<T>& q) {
  using std::cos;
  using std::sin;
  const Vec5<T> theta = AbsoluteAngles(q);
  Trig<T> tr;
  for (int i = 0; i < kNumJoints; ++i) {
    tr.s[i] = sin(theta(i));
    tr.c[i] = cos(theta(i));
  }
  return tr;
}

template <typename T>
Vec2<T> BipedModel::PositionFromTrig(Point p, const Trig<T>& tr) const {
  const auto& c = PointCoefficients(p);
  Vec2<T> pos(T(0.0), T(0.0));
  for (int i = 0; i < kNumJoints; ++i) {
    if (c[i] == 0.0) continue;
    pos(0) += c[i] * tr.s[i];
    pos(1) += c[i] * tr.c[i];
  }
  return pos;
}

template <typename T>
Mat25<T> BipedModel::AbsoluteJacobianFromTrig(
    const std::array<double, kNumJoints>& c, const Trig<T>& tr) const {
  Mat25<T> j_abs;
  for (int i = 0; i < kNumJoints; ++i) {
    j_abs(0, i) = c[i] * tr.c[i];
    j_abs(1, i) = -c[i] * tr.s[i];
  }
  return j_abs;
}

template <typename T>
Mat25<T> BipedModel::ToRelative(const Mat25<T>& j_abs) {
  Mat25<T> j = j_abs;
  for (int i = kNumJoints - 2; i >= 0; --i) j.col(i) += j.col(i + 1);
  return j;
}

template <typename T>
Vec2<T> BipedModel::Position(Point p, const Vec5<T>& q) const {
  return PositionFromTrig(p, ComputeTrig(q));
}

template <typename T>
Mat25<T> BipedModel::Jacobian(Point p, const Vec5<T>& q) const {
  return ToRelative(AbsoluteJacobianFromTrig(PointCoefficients(p),
                                             ComputeTrig(q)));
}

template <typename T>
Vec2<T> BipedModel::Velocity(Point p, const Vec5<T>& q,
                             const Vec5<T>& qd) const {
  return Jacobian(p, q) * qd;
}

template <typename T>
Vec2<T> BipedModel::JdotQd(Point p, const Vec5<T>& q, const Vec5<T>& qd) const {
  // d/dt [c_i (cos, -sin) thetadot_i] at fixed thetaddot = -c_i e(theta_i)
  // thetadot_i^2.
  const Trig<T> tr = ComputeTrig(q);
  const Vec5<T> thetad = AbsoluteAngles(qd);
  const auto& c = PointCoefficients(p);
  Vec2<T> a(T(0.0), T(0.0));
  for (int i = 0; i < kNumJoints; ++i) {
    const T w2 = thetad(i) * thetad(i);
    a(0) -= c[i] * tr.s[i] * w2;
    a(1) -= c[i] * tr.c[i] * w2;
  }
  return a;
}

template <typename T>
void BipedModel::MassMatrixAndBias(const Vec5<T>& q, const Vec5<T>& qd,
                                   Mat5<T>* M, Vec5<T>* h) const {
  const Trig<T> tr = ComputeTrig(q);
  const Vec5<T> thetad = AbsoluteAngles(qd);
  // Absolute-angle inertia and bias (see the file comment), pair by pair:
  // M_th is symmetric and sin(tj - ti) = -sin(ti - tj).
  Mat5<T> m_abs;
  Vec5<T> h_abs;
  Vec5<T> w2;
  for (int i = 0; i < kNumJoints; ++i) {
    w2(i) = thetad(i) * thetad(i);
    h_abs(i) = -parameters_.gravity_mps2 * mass_moment_[i] * tr.s[i];
    m_abs(i, i) = T(b_[i][i] + inertia_[i]);
  }
  for (int i = 0; i < kNumJoints; ++i) {
    for (int j = i + 1; j < kNumJoints; ++j) {
      const T cij = tr.c[i] * tr.c[j] + tr.s[i] * tr.s[j];  // cos(ti - tj)
      const T bsij = b_[i][j] * (tr.s[i] * tr.c[j] - tr.c[i] * tr.s[j]);  // B sin(ti - tj)
      m_abs(i, j) = b_[i][j] * cij;
      m_abs(j, i) = m_abs(i, j);
      h_abs(i) += bsij * w2(j);
      h_abs(j) -= bsij * w2(i);
    }
  }
  // M = A^T M_th A and h = A^T h_th: suffix sums over rows, then columns.
  for (int i = kNumJoints - 2; i >= 0; --i) {
    m_abs.row(i) += m_abs.row(i + 1);
    h_abs(i) += h_abs(i + 1);
  }
  for (int j = kNumJoints - 2; j >= 0; --j) m_abs.col(j) += m_abs.col(j + 1);
  // Exactly symmetric (the two triangles were summed in different orders).
  for (int i = 0; i < kNumJoints; ++i) {
    for (int j = i + 1; j < kNumJoints; ++j) m_abs(j, i) = m_abs(i, j);
  }
  *M = m_abs;
  *h = h_abs;
}

template <typename T>
Mat5<T> BipedModel::MassMatrix(const Vec5<T>& q) const {
  Mat5<T> M;
  Vec5<T> h;
  MassMatrixAndBias<T>(q, Vec5<T>::Zero(), &M, &h);
  return M;
}

template <typename T>
Vec5<T> BipedModel::Bias(const Vec5<T>& q, const Vec5<T>& qd) const {
  Mat5<T> M;
  Vec5<T> h;
  MassMatrixAndBias(q, qd, &M, &h);
  return h;
}

template <typename T>
Vec5<T> BipedModel::ForwardDynamics(const Vec5<T>& q, const Vec5<T>& qd,
                                    const Vec5<T>& u,
                                    const Vec2<T>& f_hip) const {
  Mat5<T> M;
  Vec5<T> h;
  MassMatrixAndBias(q, qd, &M, &h);
  const Vec5<T> rhs = u - h + Jacobian(Point::kHip, q).transpose() * f_hip;
  return M.llt().solve(rhs);
}

template <typename T>
Vec5<T> BipedModel::InverseDynamics(const Vec5<T>& q, const Vec5<T>& qd,
                                    const Vec5<T>& qdd,
                                    const Vec2<T>& f_hip) const {
  Mat5<T> M;
  Vec5<T> h;
  MassMatrixAndBias(q, qd, &M, &h);
  return M * qdd + h - Jacobian(Point::kHip, q).transpose() * f_hip;
}

template <typename T>
Vec2<T> BipedModel::GroundReaction(const Vec5<T>& q, const Vec5<T>& qd,
                                   const Vec5<T>& qdd,
                                   const Vec2<T>& f_hip) const {
  // sum_k m_k pddot_k = sum_i mass_moment_i [(cos, -sin) thetadd_i
  //                                          - (sin, cos) thetad_i^2].
  const Trig<T> tr = ComputeTrig(q);
  const Vec5<T> thetad = AbsoluteAngles(qd);
  const Vec5<T> thetadd = AbsoluteAngles(qdd);
  Vec2<T> momentum_rate(T(0.0), T(0.0));
  for (int i = 0; i < kNumJoints; ++i) {
    const T w2 = thetad(i) * thetad(i);
    momentum_rate(0) += mass_moment_[i] * (tr.c[i] * thetadd(i) - tr.s[i] * w2);
    momentum_rate(1) += mass_moment_[i] * (-tr.s[i] * thetadd(i) - tr.c[i] * w2);
  }
  Vec2<T> f = momentum_rate - f_hip;
  f(1) += total_mass_kg_ * parameters_.gravity_mps2;
  return f;
}

template <typename T>
ImpactResult<T> BipedModel::Impact(const Vec5<T>& q_minus,
                                   const Vec5<T>& qd_minus) const {
  using Mat7 = Eigen::Matrix<T, 7, 7>;
  using Vec7 = Eigen::Matrix<T, 7, 1>;
  using Mat27 = Eigen::Matrix<T, 2, 7>;
  const Trig<T> tr = ComputeTrig(q_minus);

  // Extended inertia: Me = [m_tot I2, sum_k m_k J_k; (.)^T, M(q)].
  Mat5<T> M;
  Vec5<T> h_unused;
  MassMatrixAndBias<T>(q_minus, Vec5<T>::Zero(), &M, &h_unused);
  const Mat25<T> momentum_jac =
      ToRelative(AbsoluteJacobianFromTrig(mass_moment_, tr));
  Mat7 me = Mat7::Zero();
  me(0, 0) = T(total_mass_kg_);
  me(1, 1) = T(total_mass_kg_);
  me.template block<2, 5>(0, 2) = momentum_jac;
  me.template block<5, 2>(2, 0) = momentum_jac.transpose();
  me.template block<5, 5>(2, 2) = M;

  // Swing foot in extended coordinates: p = (x0, y0) + p(q).
  Mat27 e = Mat27::Zero();
  e(0, 0) = T(1.0);
  e(1, 1) = T(1.0);
  e.template block<2, 5>(0, 2) =
      ToRelative(AbsoluteJacobianFromTrig(PointCoefficients(Point::kSwingFoot), tr));

  Vec7 qde_minus = Vec7::Zero();
  qde_minus.template tail<5>() = qd_minus;

  // Lambda = -(E Me^-1 E^T)^-1 E qe-,  qe+ = qe- + Me^-1 E^T Lambda.
  const Eigen::LLT<Mat7> me_llt(me);
  const Eigen::Matrix<T, 7, 2> me_inv_et = me_llt.solve(e.transpose());
  const Eigen::Matrix<T, 2, 2> schur = e * me_inv_et;
  const Vec2<T> impulse = -schur.llt().solve(e * qde_minus);
  const Vec7 qde_plus = qde_minus + me_inv_et * impulse;

  ImpactResult<T> result;
  result.q_plus = Relabel(q_minus);
  result.qd_plus = Relabel<T>(qde_plus.template tail<5>());
  result.impulse = impulse;
  result.old_stance_foot_velocity = qde_plus.template head<2>();
  return result;
}

template <typename T>
T BipedModel::KineticEnergy(const Vec5<T>& q, const Vec5<T>& qd) const {
  return T(0.5) * qd.dot(MassMatrix(q) * qd);
}

template <typename T>
T BipedModel::PotentialEnergy(const Vec5<T>& q) const {
  const Trig<T> tr = ComputeTrig(q);
  T v(0.0);
  for (int i = 0; i < kNumJoints; ++i) v += mass_moment_[i] * tr.c[i];
  return parameters_.gravity_mps2 * v;
}

template <typename T>
Vec5<T> BipedModel::Relabel(const Vec5<T>& q) {
  Vec5<T> r;
  r(0) = q(0) + q(1) + q(2) + q(3) + q(4);
  r(1) = -q(4);
  r(2) = -q(3);
  r(3) = -q(2);
  r(4) = -q(1);
  return r;
}

}  // namespace biped

#endif  // BIPED_MODEL_H_
