// A periodic gait: one step of the optimal walking cycle at nodes
// t_j = j T / N, j = 0..N, and the gait file that stores it (docs/conventions.md):
//
//   # T=0.8
//   # N=50
//   # vd=0.5
//   # cost=1.23
//   t,q1,..,q5,qd1,..,qd5,qdd1,..,qdd5,u1,..,u5
//   <N + 1 rows>
//
// Row 0 is the post-impact state, row N the pre-impact state; qd and qdd are
// the discrete derivatives the optimizer used (eq. 13, 14; qd(N) the
// second-order backward difference); u(N) repeats u(0).
#ifndef BIPED_GAIT_H_
#define BIPED_GAIT_H_

#include <map>
#include <string>
#include <vector>

#include "biped/model.h"

namespace biped {

struct GaitNode {
  double t = 0.0;
  Vec5<double> q = Vec5<double>::Zero();
  Vec5<double> qd = Vec5<double>::Zero();
  Vec5<double> qdd = Vec5<double>::Zero();
  Vec5<double> u = Vec5<double>::Zero();
};

struct Gait {
  double T = 0.0;     // step duration, s
  int N = 0;          // number of intervals
  double vd = 0.0;    // desired speed the gait was optimized for, m/s
  double cost = 0.0;  // J1 of eq. 15
  // Every "# key=value" line of the file, T, N, vd and cost included, in
  // file order (extra keys are kept and written back).
  std::vector<std::pair<std::string, std::string>> header;
  std::vector<GaitNode> nodes;  // N + 1

  // Sets (or adds) a header entry.
  void SetHeader(const std::string& key, const std::string& value);
};

// State on the gait at time t in [0, T]: cubic Hermite interpolation of q
// (with qd as slopes) and of qd (with qdd as slopes) between nodes; t outside
// [0, T] is clamped.
struct GaitState {
  Vec5<double> q;
  Vec5<double> qd;
  Vec5<double> u;  // linear between nodes
};
GaitState InterpolateGait(const Gait& gait, double t);

// Reads a gait file.  On failure returns false and sets *error to
// "<path>:<line>: <what is wrong>" (line 0 when the file cannot be read).
bool ReadGaitFile(const std::string& path, Gait* gait, std::string* error);
// The same, from text (name is used in messages).
bool ParseGait(const std::string& text, const std::string& name, Gait* gait,
               std::string* error);

// The file's text, every number with 17 significant digits.
std::string FormatGait(const Gait& gait);
// Writes atomically (the file has either its old or all of its new contents).
bool WriteGaitFile(const std::string& path, const Gait& gait, std::string* error);

// The swing foot's lowest height over the interior nodes 1..N-1 (m) and the
// first node where it is reached.
struct LowestSwingFoot {
  double height_m = 0.0;
  int node = 0;
};
LowestSwingFoot FindLowestSwingFoot(const BipedModel& model, const Gait& gait);

// The swing foot's lowest height on the gait's interpolant (InterpolateGait)
// at t = k resolution_s inside the step, 0 < t < T (the ends are on the
// ground by construction), and the time of it.
struct LowestSwingFootBetweenNodes {
  double height_m = 0.0;
  double t_s = 0.0;
};
LowestSwingFootBetweenNodes FindLowestSwingFootOnInterpolant(const BipedModel& model,
                                                             const Gait& gait,
                                                             double resolution_s);

// The swing foot's vertical velocity at touchdown, from row N (m/s; < 0
// coming down).
double TouchdownVerticalVelocity(const BipedModel& model, const Gait& gait);

// ||x(0) - Delta(x(N))||_inf through the model's impact map: how far the gait
// is from being periodic (eq. 21).
double GaitPeriodicityError(const BipedModel& model, const Gait& gait);

}  // namespace biped

#endif  // BIPED_GAIT_H_
