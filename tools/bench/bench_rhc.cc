// Google Benchmark of one receding-horizon control step (eq. 30-32, h = 1):
// reference lookup, writing the constants, and the Ceres solve, at states
// along the gait (cycling through its nodes, as a walking robot would).
//
//   build/tools/bench_rhc --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <string>

#include "benchmark/benchmark.h"
#include "biped/gait.h"
#include "biped/rhc_controller.h"
#include "glog/logging.h"

namespace biped {
namespace {

Gait LoadGait() {
  Gait gait;
  std::string error;
  CHECK(ReadGaitFile(std::string(BIPED_SOURCE_DIR) + "/data/gait_vd0.5_experiment.csv", &gait,
                     &error))
      << error;
  return gait;
}

void BM_RhcControlStep(benchmark::State& state, RhcOptions options) {
  const BipedModel model;
  const Gait gait = LoadGait();
  RhcController rhc(model, gait, options);
  ControllerInput in;
  int node = 0;
  for (auto _ : state) {
    const GaitNode& x = gait.nodes[node];
    in.q = x.q;
    in.qd = x.qd;
    benchmark::DoNotOptimize(rhc.Compute(in));
    node = (node + 1) % gait.N;
  }
  state.counters["max_iterations"] = rhc.last_summary().iterations.size() - 1;
}

BENCHMARK_CAPTURE(BM_RhcControlStep, working, RhcOptions())->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_RhcControlStep, paper_literal, RhcOptions::PaperLiteral())
    ->Unit(benchmark::kMicrosecond);
// The cost-to-go endpoint (Tc = 10 ms; the expansion is computed once, at
// construction, outside the timed loop).
BENCHMARK_CAPTURE(BM_RhcControlStep, cost_to_go, RhcOptions::CostToGoSetting())
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace biped

BENCHMARK_MAIN();
