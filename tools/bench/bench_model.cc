// Google Benchmark of the model's hot paths, in double and with the Jet size
// of the gait problem's dynamics residual (q(j-1), q(j), q(j+1), u(j), T: 21
// partial derivatives).
//
//   build/tools/bench_model --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include "benchmark/benchmark.h"
#include "biped/model.h"
#include "ceres/jet.h"

namespace biped {
namespace {

using Jet21 = ceres::Jet<double, 21>;

template <typename T>
Vec5<T> Seed(const Vec5<double>& v, int offset) {
  Vec5<T> out;
  for (int i = 0; i < kNumJoints; ++i) {
    out(i) = T(v(i));
    if constexpr (!std::is_same<T, double>::value) out(i).v(offset + i) = 1.0;
  }
  return out;
}

struct State {
  Vec5<double> q{0.2, -0.3, 0.1, -0.4, 0.3};
  Vec5<double> qd{0.5, -1.0, 0.8, 1.2, -0.7};
  Vec5<double> u{0.0, 20.0, -15.0, 30.0, 5.0};
};

template <typename T>
void BM_MassMatrixAndBias(benchmark::State& state) {
  const BipedModel model;
  const State s;
  const Vec5<T> q = Seed<T>(s.q, 0), qd = Seed<T>(s.qd, 5);
  Mat5<T> M;
  Vec5<T> h;
  for (auto _ : state) {
    model.MassMatrixAndBias(q, qd, &M, &h);
    benchmark::DoNotOptimize(M);
    benchmark::DoNotOptimize(h);
  }
}

template <typename T>
void BM_ForwardDynamics(benchmark::State& state) {
  const BipedModel model;
  const State s;
  const Vec5<T> q = Seed<T>(s.q, 0), qd = Seed<T>(s.qd, 5), u = Seed<T>(s.u, 10);
  const Vec2<T> f(T(0.0), T(0.0));
  for (auto _ : state) {
    Vec5<T> qdd = model.ForwardDynamics(q, qd, u, f);
    benchmark::DoNotOptimize(qdd);
  }
}

template <typename T>
void BM_Impact(benchmark::State& state) {
  const BipedModel model;
  const State s;
  const Vec5<T> q = Seed<T>(s.q, 0), qd = Seed<T>(s.qd, 5);
  for (auto _ : state) {
    ImpactResult<T> r = model.Impact(q, qd);
    benchmark::DoNotOptimize(r);
  }
}

BENCHMARK_TEMPLATE(BM_MassMatrixAndBias, double);
BENCHMARK_TEMPLATE(BM_MassMatrixAndBias, Jet21);
BENCHMARK_TEMPLATE(BM_ForwardDynamics, double);
BENCHMARK_TEMPLATE(BM_ForwardDynamics, Jet21);
BENCHMARK_TEMPLATE(BM_Impact, double);
BENCHMARK_TEMPLATE(BM_Impact, Jet21);

}  // namespace
}  // namespace biped

BENCHMARK_MAIN();
