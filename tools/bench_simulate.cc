// Google Benchmark of the simulator: 6 s of PD walking from the gait (the
// paper's 6 s runs of §4.4), no push, at the simulate tool's defaults (RK4
// step 1 ms, control period 10 ms).  Goal: >= 1000x real time, i.e. a median
// below 6 ms.  The gait is data/gait_vd0.5.csv, or the file named by the
// environment variable BIPED_GAIT.
//
//   build/tools/bench_simulate --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <cstdlib>
#include <string>

#include "benchmark/benchmark.h"
#include "biped/gait.h"
#include "biped/pd_controller.h"
#include "biped/simulator.h"

namespace biped {
namespace {

std::string GaitPath() {
  const char* env = std::getenv("BIPED_GAIT");
  return env != nullptr ? env : std::string(BIPED_SOURCE_DIR) + "/data/gait_vd0.5.csv";
}

void BM_SimulatePd6s(benchmark::State& state, bool feedforward) {
  Gait gait;
  std::string error;
  if (!ReadGaitFile(GaitPath(), &gait, &error)) {
    state.SkipWithError(error.c_str());
    return;
  }
  SimulationOptions options;  // 6 s, 1 ms RK4, 10 ms control
  InitialState start;
  start.state = {gait.nodes.front().q, gait.nodes.front().qd};
  PdGains gains;
  gains.feedforward = feedforward;
  int steps = 0;
  bool fell = false;
  for (auto _ : state) {
    PdController pd(gait, gains);
    const SimulationResult result = Simulate(options, start, start.state, &pd);
    benchmark::DoNotOptimize(result.sum_sq_torque);
    steps = result.steps;
    fell = result.fell;
  }
  // A run that fell early would flatter the speed: say so.
  state.counters["steps"] = steps;
  state.counters["fell"] = fell;
  state.counters["x_real_time"] = benchmark::Counter(
      options.duration_s * static_cast<double>(state.iterations()),
      benchmark::Counter::kIsRate);
}

BENCHMARK_CAPTURE(BM_SimulatePd6s, feedback_only, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SimulatePd6s, with_feedforward, true)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace biped

BENCHMARK_MAIN();
