// Scorer throughput: metric cache build per scene, and trajectories scored per second in PDMS
// (v1.1) and EPDMS (v2) — one trajectory per scene (NAVSIM's workload: each `pdm_score` call
// simulates and scores the agent's trajectory with PDM-Closed's), batches of 8 (the RL stage's
// reward) and 64 trajectories of one scene, 1 and 2 threads — where the time goes (simulation:
// resampling, LQR, bicycle; the rest is geometry and metrics), and the memory a cached scene holds.
// Run: cmake --build build --target bench_metrics && build/bench_metrics
// CPU times are the whole process's (all threads), so they stay meaningful on a loaded machine.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <fstream>

#include "metrics/epdms_scorer.h"
#include "metrics/pdm_closed.h"
#include "metrics/scorer.h"
#include "simworld/generate.h"

namespace sgdrive {
namespace {

// One generated scene with traffic: 14 frames of a simulated log in a default town.
const Scene& scene() {
  static Scene s = simulated_scene(4242, "bench-town", 17);
  return s;
}

MetricCache cache_with_reference(NavsimVersion version) {
  MetricCache cache = build_metric_cache(scene(), version);
  add_pdm_closed_reference(scene(), cache);
  return cache;
}

// `count` proposals around the logged future: the human's poses scaled by 0.7 ... 1.05 in x.
std::vector<Trajectory> proposals(int count) {
  std::vector<Trajectory> batch;
  for (int i = 0; i < count; ++i) {
    Trajectory t = scene().future_trajectory(8);
    for (SE2& p : t.poses) p.x *= 0.7 + 0.35 * i / std::max(1, count - 1);
    batch.push_back(t);
  }
  return batch;
}

// Resident set size in bytes (Linux /proc/self/statm, second field in pages).
double resident_bytes() {
  std::ifstream statm("/proc/self/statm");
  double total_pages = 0, resident_pages = 0;
  statm >> total_pages >> resident_pages;
  return resident_pages * double(sysconf(_SC_PAGESIZE));
}

void BM_MetricCache(benchmark::State& state) {
  const NavsimVersion version = state.range(0) == 1 ? NavsimVersion::v1 : NavsimVersion::v2;
  for (auto _ : state) benchmark::DoNotOptimize(cache_with_reference(version));
  state.SetLabel(version == NavsimVersion::v1 ? "v1 + PDM-Closed" : "v2 + PDM-Closed");
}
BENCHMARK(BM_MetricCache)->Arg(1)->Arg(2)->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);

// Where the cache's time goes: the cache alone (ground-truth observation, drivable area, route and
// centerline), and PDM-Closed's run on it (forecast, 15 proposals, their simulation and geometry)
// and selection.
void BM_MetricCacheWithoutReference(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(build_metric_cache(scene(), NavsimVersion::v1));
}
BENCHMARK(BM_MetricCacheWithoutReference)->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);

void BM_PdmClosedRun(benchmark::State& state) {
  MetricCache cache = build_metric_cache(scene(), NavsimVersion::v1);
  for (auto _ : state) benchmark::DoNotOptimize(run_pdm_closed(scene(), cache));
}
BENCHMARK(BM_PdmClosedRun)->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);

void BM_PdmClosedSelection(benchmark::State& state) {
  const NavsimVersion version = state.range(0) == 1 ? NavsimVersion::v1 : NavsimVersion::v2;
  MetricCache cache = build_metric_cache(scene(), version);
  PdmClosedRun run = run_pdm_closed(scene(), cache);
  for (auto _ : state) add_pdm_closed_reference(run, cache);
  state.SetLabel(version == NavsimVersion::v1 ? "v1" : "v2");
}
BENCHMARK(BM_PdmClosedSelection)->Arg(1)->Arg(2)->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);

// Memory of cached scenes: RSS growth while holding 20 metric caches (v2, with the reference)
// of the bench scene, scaled to 1000 scenes. (Caches hold GEOS geometries: not copyable.)
void BM_MetricCacheMemory(benchmark::State& state) {
  constexpr int kScenes = 20;
  for (auto _ : state) {
    const double before = resident_bytes();
    std::vector<MetricCache> caches;
    for (int i = 0; i < kScenes; ++i) caches.push_back(cache_with_reference(NavsimVersion::v2));
    state.counters["MiB_per_1000_scenes"] = (resident_bytes() - before) / kScenes * 1000 / (1 << 20);
  }
}
BENCHMARK(BM_MetricCacheMemory)->Iterations(1)->Unit(benchmark::kMillisecond);

void BM_ScorePdms(benchmark::State& state) {
  static const MetricCache cache = cache_with_reference(NavsimVersion::v1);
  const std::vector<Trajectory> batch = proposals(int(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(score_proposals(cache, batch, int(state.range(1))));
  state.SetItemsProcessed(state.iterations() * int64_t(batch.size()));  // trajectories/s
}
// {batch size, threads}.
BENCHMARK(BM_ScorePdms)->ArgsProduct({{1, 8, 64}, {1, 2}})->MeasureProcessCPUTime()->UseRealTime()
    ->Unit(benchmark::kMillisecond);

void BM_ScoreEpdms(benchmark::State& state) {
  static const MetricCache cache = cache_with_reference(NavsimVersion::v2);
  const std::vector<Trajectory> batch = proposals(int(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(score_proposals_epdms(cache, batch, int(state.range(1))));
  state.SetItemsProcessed(state.iterations() * int64_t(batch.size()));
}
BENCHMARK(BM_ScoreEpdms)->ArgsProduct({{1, 8, 64}, {1, 2}})->MeasureProcessCPUTime()->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// The simulation part of NAVSIM's workload alone: the agent's trajectory and PDM-Closed's reference
// resampled, tracked and integrated (§3), nothing scored.
void BM_SimulatePair(benchmark::State& state) {
  static const MetricCache cache = cache_with_reference(NavsimVersion::v1);
  const std::vector<Trajectory> batch = proposals(1);
  for (auto _ : state)
    simulate_proposals(cache, batch, 1, [](size_t, std::vector<EgoState> s) { benchmark::DoNotOptimize(s); });
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_SimulatePair)->MeasureProcessCPUTime()->UseRealTime()->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace sgdrive

BENCHMARK_MAIN();
