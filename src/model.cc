#include "biped/model.h"

#include <cmath>

#include "glog/logging.h"

namespace biped {
namespace {

// Table 2's qf: absolute link angles theta1..theta5 of the pre-impact posture.
constexpr double kTable2Qf[kNumJoints] = {0.32, 0.25, 0.09, -0.32, -0.25};

}  // namespace

ModelParameters ModelParameters::WithTorsoMassScale(double scale) const {
  CHECK_GT(scale, 0.0) << "torso mass scale must be positive";
  ModelParameters p = *this;
  p.torso.mass_kg *= scale;
  p.torso.inertia_kgm2 *= scale;
  return p;
}

const char* PointName(Point p) {
  switch (p) {
    case Point::kStanceKnee: return "stance_knee";
    case Point::kHip: return "hip";
    case Point::kTorsoTop: return "torso_top";
    case Point::kSwingKnee: return "swing_knee";
    case Point::kSwingFoot: return "swing_foot";
    case Point::kStanceCalfCom: return "stance_calf_com";
    case Point::kStanceThighCom: return "stance_thigh_com";
    case Point::kTorsoCom: return "torso_com";
    case Point::kSwingThighCom: return "swing_thigh_com";
    case Point::kSwingCalfCom: return "swing_calf_com";
  }
  return "unknown";
}

BipedModel::BipedModel(const ModelParameters& parameters)
    : parameters_(parameters) {
  const LinkParameters& calf = parameters_.calf;
  const LinkParameters& thigh = parameters_.thigh;
  const LinkParameters& torso = parameters_.torso;
  CHECK_GT(calf.mass_kg, 0.0);
  CHECK_GT(thigh.mass_kg, 0.0);
  CHECK_GT(torso.mass_kg, 0.0);
  const double lc = calf.length_m;
  const double lt = thigh.length_m;

  // Stance-leg links and the torso point up the chain, swing-leg links down
  // (docs/conventions.md), so e.g. swing foot = lc e1 + lt e2 - lt e4 - lc e5.
  using Row = std::array<double, kNumJoints>;
  auto set = [this](Point p, const Row& row) {
    point_coeff_[static_cast<int>(p)] = row;
  };
  set(Point::kStanceKnee, Row{lc, 0, 0, 0, 0});
  set(Point::kHip, Row{lc, lt, 0, 0, 0});
  set(Point::kTorsoTop, Row{lc, lt, torso.length_m, 0, 0});
  set(Point::kSwingKnee, Row{lc, lt, 0, -lt, 0});
  set(Point::kSwingFoot, Row{lc, lt, 0, -lt, -lc});
  // lcm is measured from the joint nearer the hip.
  set(Point::kStanceCalfCom, Row{lc - calf.com_from_proximal_m, 0, 0, 0, 0});
  set(Point::kStanceThighCom, Row{lc, lt - thigh.com_from_proximal_m, 0, 0, 0});
  set(Point::kTorsoCom, Row{lc, lt, torso.com_from_proximal_m, 0, 0});
  set(Point::kSwingThighCom, Row{lc, lt, 0, -thigh.com_from_proximal_m, 0});
  set(Point::kSwingCalfCom, Row{lc, lt, 0, -lt, -calf.com_from_proximal_m});

  const std::array<const LinkParameters*, kNumJoints> links = {
      &calf, &thigh, &torso, &thigh, &calf};
  total_mass_kg_ = 0.0;
  for (int i = 0; i < kNumJoints; ++i) {
    mass_moment_[i] = 0.0;
    for (int j = 0; j < kNumJoints; ++j) b_[i][j] = 0.0;
  }
  for (int k = 0; k < kNumJoints; ++k) {
    const double m = links[k]->mass_kg;
    const Row& c = PointCoefficients(LinkCom(k));
    total_mass_kg_ += m;
    inertia_[k] = links[k]->inertia_kgm2;
    for (int i = 0; i < kNumJoints; ++i) {
      mass_moment_[i] += m * c[i];
      for (int j = 0; j < kNumJoints; ++j) b_[i][j] += m * c[i] * c[j];
    }
  }
}

Mat5<double> BipedModel::RelabelMatrix() {
  Mat5<double> r;
  for (int j = 0; j < kNumJoints; ++j) {
    r.col(j) = Relabel<double>(Vec5<double>::Unit(j));
  }
  return r;
}

bool PreImpactPostureFromAbsoluteAngles(const BipedModel& model, const Vec5<double>& theta,
                                        Vec5<double>* q) {
  const double lc = model.parameters().calf.length_m;
  const double lt = model.parameters().thigh.length_m;
  const double cos_theta5 =
      (lc * std::cos(theta(0)) + lt * std::cos(theta(1)) - lt * std::cos(theta(3))) / lc;
  if (!(std::abs(cos_theta5) <= 1.0)) return false;
  Vec5<double> projected = theta;
  projected(4) = std::copysign(std::acos(cos_theta5), theta(4));
  (*q)(0) = projected(0);
  for (int i = 1; i < kNumJoints; ++i) (*q)(i) = projected(i) - projected(i - 1);
  return true;
}

Vec5<double> PaperPreImpactAbsoluteAngles() { return Vec5<double>(kTable2Qf); }

Vec5<double> PaperPreImpactPosture(const BipedModel& model) {
  Vec5<double> q;
  CHECK(PreImpactPostureFromAbsoluteAngles(model, PaperPreImpactAbsoluteAngles(), &q))
      << "Table 2's qf cannot touch the ground with these link lengths";
  return q;
}

ThighPitch LeftThighPitch(const Vec5<double>& q, const Vec5<double>& qd,
                          bool left_leg_in_stance) {
  // eq. 33: q1 + q2 (= theta2) or q1 + .. + q4 (= theta4).
  const int last = left_leg_in_stance ? 2 : 4;
  return {q.head(last).sum(), qd.head(last).sum()};
}

}  // namespace biped
