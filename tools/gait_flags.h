// The gait problem's flags, shared by optimize_gait and bench_gait: --N, --vd,
// the weights and bounds of Table 2, the landing options, and how it is solved
// (--max_stages, --linear_solver, ...).  gait_flags.cc lists them.
#ifndef BIPED_TOOLS_GAIT_FLAGS_H_
#define BIPED_TOOLS_GAIT_FLAGS_H_

#include <string>

#include "biped/gait_problem.h"
#include "biped/model.h"

namespace biped {
namespace tools {

// The options the flags state, validated: a bad one exits with kExitUsage
// naming its flag.
GaitProblemOptions GaitOptionsFromFlags(const BipedModel& model);

// The flag of a GaitProblemOptions or GuessPerturbation field (an
// OptionError's field).
const char* FlagOfGaitField(const std::string& field);

}  // namespace tools
}  // namespace biped

#endif  // BIPED_TOOLS_GAIT_FLAGS_H_
