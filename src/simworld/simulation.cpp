#include "simworld/simulation.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>

#include "scene/route.h"
#include "simworld/traffic_bodies.h"
#include "simworld/traffic_junctions.h"

namespace sgdrive {

void read_config(ConfigReader& r, SimulationConfig& c) {
  r.get("duration_s", c.duration_s, 0.5, 3600.0);
  r.get("warmup_s", c.warmup_s, 0.0, 600.0);
  r.get("vehicles_per_km", c.vehicles_per_km, 0.0, 80.0);
  r.get("cyclists_per_km", c.cyclists_per_km, 0.0, 30.0);
  r.get("pedestrians_per_km", c.pedestrians_per_km, 0.0, 300.0);
  r.section("npc", c.npc);
  r.section("static", c.statics);
  r.section("pedestrians", c.pedestrians);
  r.section("lights", c.lights);
  r.section("expert", c.expert);
  r.finish();
}

namespace {

constexpr int kRecordEvery = 5;  // 10 Hz steps per 2 Hz frame (docs/reference/simworld.md §4)
constexpr int kEgo = 0;          // the ego is driver 0
// NPCs standing this long far from the ego are taken out and put back elsewhere, so a rare
// jam cannot freeze the town.
constexpr double kStuckRespawnS = 60;
constexpr double kRespawnDistance = 100;

std::string random_token(Rng& rng) { return fmt::format("{:016x}", rng.next_u64()); }

class World {
 public:
  World(const Map& map, const SimulationConfig& config, Rng rng);
  void step();
  WorldSnapshot snapshot(double t0, bool with_command) const;

 private:
  void build_bodies();
  std::optional<Driver> find_spot(Driver d, const std::vector<MapId>& lanes, double min_ego_distance);
  void add(std::optional<Driver> d);
  void respawn_stuck();

  const Map& map_;
  const SimulationConfig& config_;
  Rng spawn_rng_, npc_rng_, pedestrian_rng_, token_rng_;
  LaneGraph graph_;
  TrafficLights lights_;
  JunctionRules rules_;
  JunctionManager junctions_;
  PedestrianNetwork network_;
  Expert expert_;
  std::vector<MapId> rightmost_;
  std::vector<Driver> drivers_;  // drivers_[kEgo] is the ego
  std::vector<Pedestrian> pedestrians_;
  std::vector<StaticActor> statics_;
  std::vector<std::string> static_tokens_;
  std::vector<Body> bodies_;
  BodyGrid grid_;
  double t_ = 0;
};

World::World(const Map& map, const SimulationConfig& config, Rng rng)
    : map_(map),
      config_(config),
      spawn_rng_(rng.derive(1)),
      npc_rng_(rng.derive(2)),
      pedestrian_rng_(rng.derive(3)),
      token_rng_(rng.derive(4)),
      graph_(map),
      lights_(map, config.lights, rng.derive(5)),
      rules_(map, lights_),
      junctions_(rules_, lights_),
      network_(map),
      expert_(config.expert, rng.derive(6)),
      grid_(map.bounds()) {
  require(!graph_.live_lanes().empty(), "map '{}' has no lane from which traffic can keep driving", map.name);
  for (MapId id : graph_.live_lanes())
    if (map.lane(id)->right_neighbor == kNoId) rightmost_.push_back(id);
  Rng static_rng = rng.derive(7);
  statics_ = place_static_actors(graph_, config.statics, static_rng);
  for (size_t i = 0; i < statics_.size(); ++i) static_tokens_.push_back(random_token(token_rng_));

  // The ego first, standing on a lane long enough to start from; traffic is placed around it.
  Driver ego;
  ego.id = kEgo;
  ego.token = "ego";
  std::vector<double> weights;
  for (MapId id : graph_.live_lanes()) weights.push_back(std::max(0.0, map.lane(id)->baseline.length() - 50));
  bool placed = false;
  for (int attempt = 0; attempt < 200 && !placed; ++attempt) {
    MapId lane = graph_.live_lanes()[spawn_rng_.choose(weights)];
    double length = map.lane(lane)->baseline.length();
    if (length < 50) continue;
    expert_.start(ego, graph_, lane, spawn_rng_.uniform(10, length - 35));
    OrientedBox clearance{ego.box().center, ego.length + 30, ego.width + 1};
    placed = std::none_of(statics_.begin(), statics_.end(), [&](const StaticActor& s) { return clearance.overlaps(s.box); });
  }
  require(placed, "map '{}': found no lane to start the ego on", map.name);
  drivers_.push_back(std::move(ego));

  double lane_km = 0, rightmost_km = 0;
  for (MapId id : graph_.live_lanes()) lane_km += map.lane(id)->baseline.length() / 1000;
  for (MapId id : rightmost_) rightmost_km += map.lane(id)->baseline.length() / 1000;
  for (int n = int(std::lround(config.vehicles_per_km * lane_km)); n > 0; --n)
    add(find_spot(make_npc_vehicle(config.npc, spawn_rng_), graph_.live_lanes(), 25));
  for (int n = int(std::lround(config.cyclists_per_km * rightmost_km)); n > 0; --n)
    add(find_spot(make_cyclist(config.npc, spawn_rng_), rightmost_, 25));

  const auto& walks = network_.sidewalks();
  std::vector<double> walk_weights;
  for (const auto& w : walks) walk_weights.push_back(w.line.length());
  if (!walks.empty())
    for (int n = int(std::lround(config.pedestrians_per_km * network_.total_length() / 1000)); n > 0; --n) {
      int index = int(spawn_rng_.choose(walk_weights));
      pedestrians_.push_back(make_pedestrian(network_, index, spawn_rng_.uniform(0, walks[size_t(index)].line.length()), spawn_rng_));
      pedestrians_.back().token = random_token(token_rng_);
    }
  build_bodies();
}

// The driver at a random spot with room for it: its own stopping gap to everyone else and well
// clear of the ego; nullopt when no try found one.
std::optional<Driver> World::find_spot(Driver d, const std::vector<MapId>& lanes, double min_ego_distance) {
  std::vector<double> weights;
  for (MapId id : lanes) weights.push_back(map_.lane(id)->baseline.length());
  for (int attempt = 0; attempt < 30; ++attempt) {
    MapId lane = lanes[spawn_rng_.choose(weights)];
    double length = map_.lane(lane)->baseline.length();
    if (length < d.length + 4) continue;
    double s = spawn_rng_.uniform(d.length / 2 + 1, length - d.length / 2 - 1);
    double limit = map_.lane(lane)->speed_limit_mps > 0 ? map_.lane(lane)->speed_limit_mps : 13.9;
    double v = std::min(d.style.max_speed, d.style.speed_factor * limit) * spawn_rng_.uniform(0.3, 0.8);
    place_driver(d, graph_, lane, s, v, spawn_rng_);
    double spacing = d.style.min_gap + v * d.style.time_headway;
    OrientedBox room{d.box().center, d.length + 2 * spacing, d.width + 0.6};
    const Driver& ego = drivers_[kEgo];
    if (distance(ego.box().center.position(), room.center.position()) < min_ego_distance) continue;
    bool free = std::none_of(drivers_.begin(), drivers_.end(), [&](const Driver& o) { return room.overlaps(o.box()); }) &&
                std::none_of(statics_.begin(), statics_.end(), [&](const StaticActor& o) { return room.overlaps(o.box); });
    if (free) return d;
  }
  return std::nullopt;
}

void World::add(std::optional<Driver> d) {
  if (!d) return;
  d->id = int(drivers_.size());
  d->token = random_token(token_rng_);
  drivers_.push_back(std::move(*d));
}

void World::build_bodies() {
  bodies_.clear();
  for (const Driver& d : drivers_) {
    bodies_.push_back({d.box(), d.velocity(), d.cls, false, d.id});
    // A driver changing lanes also claims its target lane, so others see it coming.
    if (d.changing_lane && !d.lateral.settled(d.s)) {
      LateralProfile settled(d.base_offset);
      bodies_.push_back({d.box_at(offset_pose(d.path, settled, d.s)), d.velocity(), d.cls, false, d.id});
    }
  }
  for (const Pedestrian& p : pedestrians_)
    bodies_.push_back({p.box(), p.velocity, AgentClass::pedestrian, false, -1, p.on_road()});
  for (const StaticActor& s : statics_) bodies_.push_back({s.box, {}, s.cls, true, -1});
  grid_.build(bodies_);
}

void World::step() {
  TrafficScene scene{map_, graph_, lights_, rules_, bodies_, grid_, t_};
  std::vector<DriverView> views;
  views.reserve(drivers_.size());
  std::vector<std::pair<int, MapId>> occupied;
  std::vector<JunctionRequest> requests;
  for (Driver& d : drivers_) {
    views.push_back(sense(d, scene));
    DriverView& view = views.back();
    bool at_line = view.request && view.request->distance < 3.0 && d.v < 0.1;
    d.stopped_time = at_line ? d.stopped_time + kStepSeconds : 0;
    if (view.request) {
      view.request->stopped_time = d.stopped_time;
      requests.push_back(*view.request);
    }
    for (MapId c : view.occupied) occupied.push_back({d.id, c});
  }
  junctions_.update(t_, occupied, requests);

  expert_.decide(drivers_[kEgo], views[kEgo], junctions_, scene, drivers_);
  std::set<MapId> claimed;
  for (size_t i = 1; i < drivers_.size(); ++i) npc_decide(drivers_[i], views[i], junctions_, scene, config_.npc, npc_rng_, claimed);
  expert_.advance(drivers_[kEgo]);
  for (size_t i = 1; i < drivers_.size(); ++i) npc_advance(drivers_[i], npc_rng_);

  PedestrianWorld walkers{map_, network_, lights_, drivers_, bodies_, grid_, t_};
  for (Pedestrian& p : pedestrians_) step_pedestrian(p, walkers, config_.pedestrians, pedestrian_rng_);
  respawn_stuck();
  t_ += kStepSeconds;
  build_bodies();
}

void World::respawn_stuck() {
  Vec2 ego = drivers_[kEgo].pose.position();
  for (size_t i = 1; i < drivers_.size(); ++i) {
    Driver& d = drivers_[i];
    if (d.blocked_time < kStuckRespawnS || distance(d.pose.position(), ego) < kRespawnDistance) continue;
    bool cyclist = d.cls == AgentClass::bicycle;
    Driver fresh = cyclist ? make_cyclist(config_.npc, spawn_rng_) : make_npc_vehicle(config_.npc, spawn_rng_);
    std::optional<Driver> spot = find_spot(fresh, cyclist ? rightmost_ : graph_.live_lanes(), kRespawnDistance);
    if (!spot) continue;
    // The newcomer (a new track) takes the stuck driver's slot and id.
    spot->id = int(i);
    spot->token = random_token(token_rng_);
    d = std::move(*spot);
  }
}

WorldSnapshot World::snapshot(double t0, bool with_command) const {
  WorldSnapshot snap;
  snap.timestamp_us = std::llround((t_ - t0) * 1e6);
  const Driver& ego = drivers_[kEgo];
  snap.ego = expert_.status(ego);
  for (size_t i = 1; i < drivers_.size(); ++i) {
    const Driver& d = drivers_[i];
    snap.actors.push_back({d.token, d.cls, d.box(), d.height, d.velocity()});
  }
  for (const Pedestrian& p : pedestrians_) snap.actors.push_back({p.token, AgentClass::pedestrian, p.box(), p.height, p.velocity});
  for (size_t i = 0; i < statics_.size(); ++i)
    snap.actors.push_back({static_tokens_[i], statics_[i].cls, statics_[i].box, statics_[i].height, {}});
  snap.traffic_lights = lights_.statuses(t_);
  snap.route_roadblock_ids = expert_.route(ego);
  if (with_command) snap.command = driving_command(pdm_route(map_, snap.route_roadblock_ids, ego.pose).centerline.line(), ego.pose);
  return snap;
}

}  // namespace

SimulatedLog simulate_log(const Map& map, const SimulationConfig& config, Rng rng) {
  return simulate_log(map, config, rng, nullptr);
}

SimulatedLog simulate_log(const Map& map, const SimulationConfig& config, Rng rng, const StepObserver& observer) {
  World world(map, config, rng);
  int warmup_steps = int(std::lround(config.warmup_s / kStepSeconds));
  size_t frames = size_t(std::lround(config.duration_s * 10 / kRecordEvery));
  double t0 = warmup_steps * kStepSeconds;
  SimulatedLog log;
  for (int step = 0; log.frames.size() < frames; ++step) {
    if (step >= warmup_steps) {
      if ((step - warmup_steps) % kRecordEvery == 0) log.frames.push_back(world.snapshot(t0, true));
      if (observer) observer(world.snapshot(t0, false));
    }
    if (log.frames.size() < frames) world.step();
  }
  return log;
}

}  // namespace sgdrive
