// Google Benchmark of the simulator: 6 s of PD walking from the gait (the
// paper's 6 s runs of §4.4), no push, RK4 step 1 ms.  Goal: >= 1000x real
// time, i.e. a median below 6 ms per 6 s run.
//
//   build/tools/bench_simulate --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//
// Gaits: the exactly periodic test gait of tests/test_gait.h, which the PD
// walks for the whole 6 s (10 ms and 1 ms control periods, and continuous), and
// data/gait_vd0.5.csv (or the file named by the environment variable
// BIPED_GAIT).  Counters: "simulated_s" (a run that fell early would flatter
// the speed), "steps", and "x_real_time" = simulated time / wall time.
#include <cstdlib>
#include <string>

#include "benchmark/benchmark.h"
#include "biped/gait.h"
#include "biped/pd_controller.h"
#include "biped/simulator.h"
#include "tests/test_gait.h"

namespace biped {
namespace {

// control_period_s: the sampled servo's period; 0: the continuous servo
// (evaluated at every RK4 stage) with rows every 10 ms.
void SimulatePd(benchmark::State& state, const Gait& gait, double control_period_s) {
  SimulationOptions options;  // 6 s, RK4 step 1 ms
  options.control_period_s = control_period_s > 0.0 ? control_period_s : 0.01;
  PdOptions pd_options;  // Kp 1000, Kd 10, feedforward
  pd_options.rate = control_period_s > 0.0 ? PdRate::kSampled : PdRate::kContinuous;
  InitialState start;
  start.state = {gait.nodes.front().q, gait.nodes.front().qd};
  SimulationResult result;
  for (auto _ : state) {
    PdController pd(gait, pd_options);
    result = Simulate(options, start, start.state, &pd);
    benchmark::DoNotOptimize(result.sum_sq_torque);
  }
  state.counters["simulated_s"] = result.duration_s;
  state.counters["steps"] = result.steps;
  state.counters["x_real_time"] = benchmark::Counter(
      result.duration_s * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_TestGait(benchmark::State& state) {
  SimulatePd(state, testing::MakeTestGait(), 0.01);
}
void BM_TestGait1kHz(benchmark::State& state) {
  SimulatePd(state, testing::MakeTestGait(), 0.001);
}
void BM_TestGaitContinuous(benchmark::State& state) {
  SimulatePd(state, testing::MakeTestGait(), 0.0);
}
void BM_DataGait(benchmark::State& state) {
  const char* env = std::getenv("BIPED_GAIT");
  const std::string path =
      env != nullptr ? env : std::string(BIPED_SOURCE_DIR) + "/data/gait_vd0.5.csv";
  Gait gait;
  std::string error;
  if (!ReadGaitFile(path, &gait, &error)) {
    state.SkipWithError(error.c_str());
    return;
  }
  SimulatePd(state, gait, 0.01);
}

BENCHMARK(BM_TestGait)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TestGait1kHz)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TestGaitContinuous)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DataGait)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace biped

BENCHMARK_MAIN();
