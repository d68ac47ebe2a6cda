// inspect_model: evaluates the biped model of the paper's §2 at one state and
// prints every quantity as one line of JSON (17 significant digits):
//   M, h (eq. 1), kinematics, qdd = M^-1 (u - h + J_hip^T f), the ground
//   reaction (f1h, f1v), and the impact map of eq. 4 as if the swing foot
//   struck the ground in this state.
//
//   inspect_model --q=qf --qd=0,0,0,0,0
//   inspect_model --q=0.1,-0.2,0.1,-0.3,0.2 --qd=0.5,0,0,1,0 --u=0,10,0,0,0
#include <cmath>
#include <iostream>
#include <string>
#include <vector>

#include "biped/io.h"
#include "biped/model.h"
#include "gflags/gflags.h"
#include "tool_common.h"

DEFINE_string(q, "qf",
              "joint angles q1..q5 (rad, relative, docs/conventions.md, each within +-100) "
              "as a,b,c,d,e, "
              "or 'qf' for the paper's pre-impact posture (Table 2, projected "
              "onto the ground) or 'zero' for the upright posture");
DEFINE_string(qd, "0,0,0,0,0", "joint rates qd1..qd5 (rad/s, each within +-1e4) as a,b,c,d,e");
DEFINE_string(u, "0,0,0,0,0", "joint torques u1..u5 (N*m, each within +-1e6) as a,b,c,d,e");
DEFINE_double(fx_hip, 0.0, "horizontal force on the hip (N, within +-1e7), +x forward");
DEFINE_double(torso_mass_scale, 1.0,
              "scale of the torso's mass and inertia, in (0, 100] (1 = Table 1)");

namespace biped {
namespace {

// The flags' ranges: far beyond any state of this robot, and inside what the
// model evaluates finitely (h grows as qd^2).
constexpr double kMaxAngle_rad = 100.0;
constexpr double kMaxRate_radps = 1e4;
constexpr double kMaxTorque_nm = 1e6;
constexpr double kMaxHipForce_n = 1e7;
constexpr double kMaxTorsoMassScale = 100.0;

Vec5<double> ParseStateFlag(const char* name, const std::string& text, double bound,
                            const BipedModel& model) {
  if (std::string(name) == "q" && text == "qf") return PaperPreImpactPosture(model);
  if (std::string(name) == "q" && text == "zero") return Vec5<double>::Zero();
  std::vector<double> values;
  std::string why;
  if (!tools::ParseFiniteList(text, kNumJoints, &values, &why)) {
    tools::FlagError(name, why);
  }
  for (const double v : values) {
    if (std::abs(v) > bound) {
      tools::FlagError(name, FormatShort(v) + " is beyond +-" + FormatShort(bound));
    }
  }
  return Eigen::Map<const Vec5<double>>(values.data());
}

// Every number of the result is finite (a state inside the flags' ranges
// can still be singular, e.g. the impact map of a degenerate posture).
template <typename Derived>
bool AllFinite(const Eigen::MatrixBase<Derived>& m) {
  return m.allFinite();
}

int Run() {
  if (!(FLAGS_torso_mass_scale > 0.0 && FLAGS_torso_mass_scale <= kMaxTorsoMassScale)) {
    tools::FlagError("torso_mass_scale", "must be in (0, " + FormatShort(kMaxTorsoMassScale) +
                                             "], got " + FormatShort(FLAGS_torso_mass_scale));
  }
  if (!(std::abs(FLAGS_fx_hip) <= kMaxHipForce_n)) {
    tools::FlagError("fx_hip", "must be in [-" + FormatShort(kMaxHipForce_n) + ", " +
                                   FormatShort(kMaxHipForce_n) + "] N, got " +
                                   FormatShort(FLAGS_fx_hip));
  }
  const BipedModel model(ModelParameters().WithTorsoMassScale(FLAGS_torso_mass_scale));
  const Vec5<double> q = ParseStateFlag("q", FLAGS_q, kMaxAngle_rad, model);
  const Vec5<double> qd = ParseStateFlag("qd", FLAGS_qd, kMaxRate_radps, model);
  const Vec5<double> u = ParseStateFlag("u", FLAGS_u, kMaxTorque_nm, model);
  const Vec2<double> f_hip(FLAGS_fx_hip, 0.0);

  Mat5<double> M;
  Vec5<double> h;
  model.MassMatrixAndBias(q, qd, &M, &h);
  const Vec5<double> qdd = model.ForwardDynamics(q, qd, u, f_hip);
  const Vec2<double> grf = model.GroundReaction(q, qd, qdd, f_hip);
  const ImpactResult<double> impact = model.Impact(q, qd);
  if (!AllFinite(M) || !AllFinite(h) || !AllFinite(qdd) || !AllFinite(grf) ||
      !AllFinite(impact.q_plus) || !AllFinite(impact.qd_plus) || !AllFinite(impact.impulse)) {
    std::cerr << tools::ToolName() << ": the model gave a non-finite result at this state\n";
    return tools::kExitFailure;
  }

  JsonWriter json;
  json.BeginObject();
  json.Key("q").Value(q).Key("qd").Value(qd).Key("u").Value(u);
  json.Key("fx_hip").Value(FLAGS_fx_hip);
  json.Key("torso_mass_scale").Value(FLAGS_torso_mass_scale);
  json.Key("M").Value(M).Key("h").Value(h);
  json.Key("swing_foot").Value(model.Position(Point::kSwingFoot, q));
  json.Key("hip").Value(model.Position(Point::kHip, q));
  json.Key("kinematics").BeginObject();
  for (int p = 0; p < kNumPoints; ++p) {
    const Point point = static_cast<Point>(p);
    json.Key(PointName(point)).BeginObject();
    json.Key("position").Value(model.Position(point, q));
    json.Key("velocity").Value(model.Velocity(point, q, qd));
    json.Key("jacobian").Value(model.Jacobian(point, q));
    json.EndObject();
  }
  json.EndObject();
  json.Key("qdd").Value(qdd);
  json.Key("grf").Value(grf);
  json.Key("xcop").Value(-u(0) / grf(1));
  json.Key("kinetic_energy").Value(model.KineticEnergy(q, qd));
  json.Key("potential_energy").Value(model.PotentialEnergy(q));
  json.Key("impact_q_plus").Value(impact.q_plus);
  json.Key("impact_qd_plus").Value(impact.qd_plus);
  json.Key("impulse").Value(impact.impulse);
  json.Key("impact_old_stance_foot_velocity").Value(impact.old_stance_foot_velocity);
  json.EndObject();
  std::cout << json.str() << "\n";
  return tools::kExitOk;
}

}  // namespace
}  // namespace biped

int main(int argc, char** argv) {
  biped::tools::InitTool(
      "evaluate the 5-link biped model at one state and print JSON\n"
      "  inspect_model --q=qf --qd=0,0,0,0,0 [--u=...] [--fx_hip=F] "
      "[--torso_mass_scale=s]",
      &argc, &argv);
  return biped::Run();
}
