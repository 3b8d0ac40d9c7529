// Scorer throughput (issue 4: ≥ 100× NAVSIM's tens of ms per trajectory on one core, near-linear
// over cores): metric cache build per scene, and trajectories scored per second in PDMS (v1.1)
// and EPDMS (v2), 8 trajectories per scene as the RL stage scores them, 1 and 2 threads.
// Run: cmake --build build --target bench_metrics && build/bench_metrics
#include <benchmark/benchmark.h>

#include "metrics/epdms_scorer.h"
#include "metrics/pdm_closed.h"
#include "metrics/scorer.h"
#include "world/generate.h"
#include "world/simulation.h"
#include "world/town.h"

namespace sgdrive {
namespace {

// One generated scene with traffic: 14 frames of a simulated log in a default town.
const Scene& scene() {
  static Scene s = [] {
    Scene scene;
    scene.map = generate_town(TownConfig{}, 4242, "bench-town");
    SimulationConfig config;
    config.duration_s = Scene::kNumFrames * 0.5;
    config.warmup_s = 2;
    SimulatedLog log = simulate_log(*scene.map, config, Rng(17));
    for (int k = 0; k < Scene::kNumFrames; ++k) scene.frames.push_back(record_frame(log.frames.at(k), make_token(k), 80));
    scene.metadata.token = scene.current().token;
    return scene;
  }();
  return s;
}

MetricCache cache_with_reference(NavsimVersion version) {
  MetricCache cache = build_metric_cache(scene(), version);
  add_pdm_closed_reference(scene(), cache);
  return cache;
}

// 8 proposals around the logged future: the human's poses scaled by 0.7 ... 1.05 in x.
std::vector<Trajectory> proposals() {
  std::vector<Trajectory> batch;
  for (int i = 0; i < 8; ++i) {
    Trajectory t = scene().future_trajectory(8);
    for (SE2& p : t.poses) p.x *= 0.7 + 0.05 * i;
    batch.push_back(t);
  }
  return batch;
}

void BM_MetricCache(benchmark::State& state) {
  const NavsimVersion version = state.range(0) == 1 ? NavsimVersion::v1 : NavsimVersion::v2;
  for (auto _ : state) benchmark::DoNotOptimize(cache_with_reference(version));
  state.SetLabel(version == NavsimVersion::v1 ? "v1 + PDM-Closed" : "v2 + PDM-Closed");
}
BENCHMARK(BM_MetricCache)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

void BM_ScorePdms(benchmark::State& state) {
  static const MetricCache cache = cache_with_reference(NavsimVersion::v1);
  const std::vector<Trajectory> batch = proposals();
  for (auto _ : state) benchmark::DoNotOptimize(score_proposals(cache, batch, int(state.range(0))));
  state.SetItemsProcessed(state.iterations() * int64_t(batch.size()));  // trajectories/s
}
BENCHMARK(BM_ScorePdms)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_ScoreEpdms(benchmark::State& state) {
  static const MetricCache cache = cache_with_reference(NavsimVersion::v2);
  const std::vector<Trajectory> batch = proposals();
  for (auto _ : state) benchmark::DoNotOptimize(score_proposals_epdms(cache, batch, int(state.range(0))));
  state.SetItemsProcessed(state.iterations() * int64_t(batch.size()));
}
BENCHMARK(BM_ScoreEpdms)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace sgdrive

BENCHMARK_MAIN();
