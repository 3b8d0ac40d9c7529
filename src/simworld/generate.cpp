#include "simworld/generate.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <filesystem>

#include "common/parallel.h"
#include "common/progress.h"
#include "scene/dataset.h"
#include "scene/scene.h"
#include "simworld/filter.h"
#include "simworld/qa.h"
#include "simworld/sensors.h"
#include "simworld/simulation.h"
#include "simworld/town.h"

namespace sgdrive {
namespace {

struct Town {
  std::string split;
  std::shared_ptr<Map> map;
  std::shared_ptr<const SensorWorld> sensors;
};

struct LogJob {
  const Town* town;
  std::string name;
  uint64_t seed;
};

struct LogResult {
  std::shared_ptr<EncodedLog> encoded;
  std::vector<SceneMetadata> scenes;
  std::vector<FilteredScene> filtered;
  int64_t frames = 0;
};


std::vector<Town> build_towns(const WorldPreset& preset, int threads) {
  std::vector<Town> towns;
  for (const auto& split : preset.splits)
    for (int t = 0; t < split.towns; ++t) towns.push_back({split.name, nullptr, nullptr});
  parallel_for(towns.size(), threads, [&](size_t i) {
    int index = 0;
    for (size_t j = 0; j < i; ++j) index += towns[j].split == towns[i].split;
    std::string name = fmt::format("{}-town-{:03}", towns[i].split, index);
    // Train and test towns come from different seed streams: test maps are never seen in training.
    uint64_t seed = derive_seed(derive_seed(preset.seed, hash_string(towns[i].split)), index);
    towns[i].map = generate_town(preset.town, seed, name);
    towns[i].sensors = build_sensor_world(*towns[i].map);
  });
  return towns;
}

std::vector<LogJob> plan_logs(const WorldPreset& preset, const std::vector<Town>& towns) {
  std::vector<LogJob> jobs;
  for (const auto& split : preset.splits) {
    int index = 0;
    for (const auto& town : towns) {
      if (town.split != split.name) continue;
      for (int l = 0; l < split.logs_per_town; ++l) {
        uint64_t seed = derive_seed(derive_seed(preset.seed, hash_string(split.name) + 1), index);
        jobs.push_back({&town, fmt::format("{}-log-{:04}", split.name, index++), seed});
      }
    }
  }
  return jobs;
}

Log simulate_and_record(const LogJob& job, const WorldPreset& preset) {
  const Map& map = *job.town->map;
  Rng rng(job.seed);
  SimulatedLog simulated = simulate_log(map, preset.simulation, rng.derive(1));
  Rng photometry_rng = rng.derive(2);
  Photometry photometry = random_photometry(photometry_rng);
  Log log;
  log.name = job.name;
  log.map_name = map.name;
  log.vehicle_name = "simworld-pacifica";
  for (size_t i = 0; i < simulated.frames.size(); ++i) {
    const WorldSnapshot& snapshot = simulated.frames[i];
    Frame frame = record_frame(snapshot, make_token(derive_seed(job.seed, 2 * i)), preset.annotation_range_m);
    frame.sensors = capture_sensors(*job.town->sensors, snapshot, preset.sensors, photometry,
                                    derive_seed(job.seed, 2 * i + 1));
    log.frames.push_back(std::move(frame));
  }
  for (size_t i = 0; i < log.frames.size(); ++i) log.frames[i].qa = make_qa(log, int(i), map);
  return log;
}

LogResult run_log(const LogJob& job, const WorldPreset& preset) {
  Log log = simulate_and_record(job, preset);
  LogResult result;
  result.frames = int64_t(log.frames.size());
  for (auto& scene : scene_windows(log, job.town->split)) {
    std::string reason = trivial_scene_reason(log, scene.first_frame, preset.filter);
    if (reason.empty()) result.scenes.push_back(scene);
    else result.filtered.push_back({scene.token, scene.log_name, scene.split, reason});
  }
  result.encoded = DatasetWriter::encode(log, job.town->split, preset.jpeg_quality);
  return result;
}

nlohmann::json summary_json(const GenerateSummary& summary) {
  nlohmann::json splits = nlohmann::json::object();
  for (const auto& [name, s] : summary.splits)
    splits[name] = {{"towns", s.towns}, {"logs", s.logs}, {"frames", s.frames}, {"scenes", s.scenes},
                    {"filtered", s.filtered}};
  return splits;
}

}  // namespace

int64_t GenerateSummary::total_scenes() const {
  int64_t n = 0;
  for (const auto& [name, s] : splits) n += s.scenes;
  return n;
}

int64_t GenerateSummary::total_filtered() const {
  int64_t n = 0;
  for (const auto& [name, s] : splits)
    for (const auto& [reason, count] : s.filtered) n += count;
  return n;
}

std::string make_token(uint64_t seed) { return fmt::format("{:016x}", derive_seed(seed, 0x70c3)); }

Frame record_frame(const WorldSnapshot& snapshot, const std::string& token, double annotation_range_m) {
  Frame frame;
  frame.token = token;
  frame.timestamp_us = snapshot.timestamp_us;
  frame.ego = snapshot.ego;
  frame.command = snapshot.command;
  frame.traffic_lights = snapshot.traffic_lights;
  frame.roadblock_ids = snapshot.route_roadblock_ids;
  const SE2& ego = snapshot.ego.pose;
  for (const Actor& actor : snapshot.actors) {
    Vec2 local = ego.to_local(actor.footprint.center.position());
    if (local.norm() > annotation_range_m) continue;
    Annotation a;
    a.cls = actor.cls;
    // Boxes stand on the ground; the ego frame's z = 0 is the road surface under the rear axle.
    a.box = {local.x, local.y, actor.height / 2, actor.footprint.length, actor.footprint.width, actor.height,
             wrap_angle(actor.footprint.center.heading - ego.heading)};
    a.velocity = actor.velocity.rotated(-ego.heading);
    a.track_token = actor.track_token;
    a.instance_token = make_token(hash_string(token + actor.track_token));
    frame.annotations.push_back(std::move(a));
  }
  return frame;
}

GenerateSummary generate_dataset(const WorldPreset& preset, const std::string& out_path, int threads) {
  threads = resolve_threads(threads);
  auto start = std::chrono::steady_clock::now();
  std::vector<Town> towns = build_towns(preset, threads);
  std::vector<LogJob> jobs = plan_logs(preset, towns);
  spdlog::info("generating preset '{}': {} towns, {} logs of {:.0f} s on {} threads", preset.name, towns.size(),
               jobs.size(), preset.simulation.duration_s, threads);

  DatasetWriter writer(out_path);
  for (const auto& town : towns) writer.put_map(*town.map);
  GenerateSummary summary;
  for (const auto& town : towns) summary.splits[town.split].towns++;

  // Logs are produced in chunks on the workers and written in job order by this thread, so memory
  // stays bounded and the file does not depend on scheduling.
  Progress progress("simulate + render", jobs.size(), "logs");
  const size_t chunk = size_t(threads) * 2;
  for (size_t begin = 0; begin < jobs.size(); begin += chunk) {
    size_t end = std::min(jobs.size(), begin + chunk);
    std::vector<LogResult> results(end - begin);
    parallel_for(results.size(), threads, [&](size_t i) {
      results[i] = run_log(jobs[begin + i], preset);
      progress.advance();
    });
    for (size_t i = 0; i < results.size(); ++i) {
      SplitSummary& s = summary.splits[jobs[begin + i].town->split];
      writer.put_log(*results[i].encoded);
      writer.put_scenes(results[i].scenes);
      writer.put_filtered(results[i].filtered);
      s.logs++;
      s.frames += results[i].frames;
      s.scenes += int64_t(results[i].scenes.size());
      for (const auto& f : results[i].filtered) s.filtered[f.reason]++;
    }
  }
  progress.finish();
  writer.set_info({{"generator", "sgdrive simworld"}, {"preset", preset.name}, {"seed", preset.seed},
                   {"splits", summary_json(summary)}});
  writer.commit();
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  summary.bytes = int64_t(std::filesystem::file_size(out_path));
  return summary;
}

Scene simulated_scene(uint64_t town_seed, const std::string& town_name, uint64_t log_seed) {
  Scene scene;
  scene.map = generate_town(TownConfig{}, town_seed, town_name);
  SimulationConfig config;
  config.duration_s = Scene::kNumFrames * 0.5;
  config.warmup_s = 2;
  SimulatedLog log = simulate_log(*scene.map, config, Rng(log_seed));
  for (int k = 0; k < Scene::kNumFrames; ++k) scene.frames.push_back(record_frame(log.frames.at(k), make_token(k), 80));
  scene.metadata.token = scene.current().token;
  return scene;
}

std::string generation_line(const GenerateSummary& summary, const std::string& out_path) {
  return fmt::format("wrote {} ({:.1f} MB) in {:.1f} s: {} scenes kept, {} filtered, {:.1f} scenes/s", out_path,
                     summary.bytes / 1e6, summary.seconds, summary.total_scenes(), summary.total_filtered(),
                     (summary.total_scenes() + summary.total_filtered()) / std::max(summary.seconds, 1e-9));
}

}  // namespace sgdrive
