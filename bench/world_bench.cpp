// Throughput of the synthetic world's parts, one core each (docs/reference/simworld.md §7: navtest on 2 cores in
// minutes). Run: cmake --build build --target bench_world && build/bench_world
#include <benchmark/benchmark.h>

#include "scene/dataset.h"
#include "simworld/generate.h"
#include "simworld/sensors.h"
#include "simworld/simulation.h"
#include "simworld/town.h"

namespace sgdrive {
namespace {

std::shared_ptr<Map> town() {
  static std::shared_ptr<Map> map = generate_town(TownConfig{}, 7, "bench-town");
  return map;
}

const SimulatedLog& log10s() {
  static SimulatedLog log = [] {
    SimulationConfig config;
    config.duration_s = 10;
    return simulate_log(*town(), config, Rng(3));
  }();
  return log;
}

void BM_GenerateTown(benchmark::State& state) {
  uint64_t seed = 0;
  for (auto _ : state) benchmark::DoNotOptimize(generate_town(TownConfig{}, seed++, "t"));
}
BENCHMARK(BM_GenerateTown)->Unit(benchmark::kMillisecond);

void BM_BuildSensorWorld(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(build_sensor_world(*town()));
}
BENCHMARK(BM_BuildSensorWorld)->Unit(benchmark::kMillisecond);

// 10 s of traffic at 10 Hz (plus the warm-up): per simulated second.
void BM_Simulate10s(benchmark::State& state) {
  SimulationConfig config;
  config.duration_s = 10;
  uint64_t seed = 0;
  for (auto _ : state) benchmark::DoNotOptimize(simulate_log(*town(), config, Rng(seed++)));
}
BENCHMARK(BM_Simulate10s)->Unit(benchmark::kMillisecond);

void BM_Camera(benchmark::State& state) {
  auto world = build_sensor_world(*town());
  CameraConfig camera = navsim_camera("cam_f0", int(state.range(0)), int(state.range(0)) * 9 / 16);
  Rng rng(1);
  Photometry photometry = random_photometry(rng);
  size_t i = 0;
  for (auto _ : state) {
    const auto& frames = log10s().frames;
    benchmark::DoNotOptimize(render_camera(*world, frames[i++ % frames.size()], camera, photometry, i));
  }
}
BENCHMARK(BM_Camera)->Arg(256)->Arg(320)->Arg(1920)->Unit(benchmark::kMillisecond);

void BM_Lidar(benchmark::State& state) {
  auto world = build_sensor_world(*town());
  LidarConfig lidar;
  lidar.azimuth_steps = int(state.range(0));
  size_t i = 0, points = 0;
  for (auto _ : state) {
    const auto& frames = log10s().frames;
    points += cast_lidar(*world, frames[i++ % frames.size()], lidar, i).size();
  }
  state.counters["points"] = benchmark::Counter(double(points) / double(state.iterations()));
}
BENCHMARK(BM_Lidar)->Arg(360)->Arg(450)->Unit(benchmark::kMillisecond);

// Serialising one recorded frame with a 320x180 JPEG and a LiDAR sweep.
void BM_EncodeFrame(benchmark::State& state) {
  auto world = build_sensor_world(*town());
  SensorConfig sensors;
  sensors.cameras = {navsim_camera("cam_f0", 320, 180)};
  Rng rng(1);
  Photometry photometry = random_photometry(rng);
  Log log;
  log.name = "bench";
  log.map_name = town()->name;
  Frame frame = record_frame(log10s().frames[0], make_token(1), 80);
  frame.sensors = capture_sensors(*world, log10s().frames[0], sensors, photometry, 1);
  log.frames = {frame};
  for (auto _ : state) benchmark::DoNotOptimize(DatasetWriter::encode(log, "test"));
}
BENCHMARK(BM_EncodeFrame)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace sgdrive

BENCHMARK_MAIN();
