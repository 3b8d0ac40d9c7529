#include "simworld/qa.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <optional>

namespace sgdrive {
namespace {

constexpr double kPerceptionRange = 40;    // metres ahead that the perception answers cover
constexpr double kFrustum = M_PI / 6;      // ±30°, the front camera's half field of view
constexpr double kStopSpeed = 0.5;         // m/s below which an object counts as stopped

std::string side_of(const Box3& b) {
  double bearing = std::atan2(b.y, b.x);
  if (bearing > 0.1) return "slightly to the left";
  if (bearing < -0.1) return "slightly to the right";
  return "straight ahead";
}

QAPair objects_ahead(const Frame& frame) {
  std::vector<const Annotation*> ahead;
  for (const auto& a : frame.annotations) {
    double d = std::hypot(a.box.x, a.box.y);
    if (a.box.x > 0 && d < kPerceptionRange && std::abs(std::atan2(a.box.y, a.box.x)) < kFrustum) ahead.push_back(&a);
  }
  std::sort(ahead.begin(), ahead.end(), [](const Annotation* a, const Annotation* b) {
    return std::hypot(a->box.x, a->box.y) < std::hypot(b->box.x, b->box.y);
  });
  std::string answer;
  if (ahead.empty()) answer = fmt::format("There are no objects within {:.0f} m ahead.", kPerceptionRange);
  for (size_t i = 0; i < ahead.size() && i < 5; ++i) {
    const Box3& b = ahead[i]->box;
    answer += fmt::format("{}A {} {:.0f} m ahead, {}.", i ? " " : "", to_string(ahead[i]->cls),
                          std::hypot(b.x, b.y), side_of(b));
  }
  if (ahead.size() > 5) answer += fmt::format(" And {} more.", ahead.size() - 5);
  return {"perception", "What objects are in front of the ego vehicle?", answer};
}

const Lane* ego_lane(const Frame& frame, const Map& map) {
  auto ids = map.containing(frame.ego.pose.position(), MapLayer::lane);
  const Lane* best = nullptr;
  double best_error = 1e9;
  for (MapId id : ids) {
    const Lane* lane = map.lane(id);
    double s = lane->baseline.project(frame.ego.pose.position()).s;
    double error = std::abs(wrap_angle(lane->baseline.heading_at(s) - frame.ego.pose.heading));
    if (error < best_error) best = lane, best_error = error;
  }
  return best;
}

struct LightAhead {
  TrafficLightState state;
  double distance;
};

// The light governing the ego's lane: a signalised connector leaving it that is on the route.
std::optional<LightAhead> light_ahead(const Frame& frame, const Map& map, const Lane* lane) {
  if (!lane) return std::nullopt;
  for (MapId connector_id : lane->successors) {
    const LaneConnector* connector = map.lane_connector(connector_id);
    if (!connector || !connector->has_traffic_light) continue;
    bool on_route = std::find(frame.roadblock_ids.begin(), frame.roadblock_ids.end(),
                              connector->roadblock_connector_id) != frame.roadblock_ids.end();
    if (!on_route) continue;
    for (const auto& status : frame.traffic_lights)
      if (status.lane_connector_id == connector_id)
        return LightAhead{status.state,
                          lane->baseline.length() - lane->baseline.project(frame.ego.pose.position()).s};
  }
  return std::nullopt;
}

QAPair traffic_light(const std::optional<LightAhead>& light) {
  return {"perception", "What is the state of the traffic light ahead?",
          light ? fmt::format("The traffic light {:.0f} m ahead is {}.", light->distance, to_string(light->state))
                : "There is no traffic light ahead on the current lane."};
}

std::optional<QAPair> lane_count(const Map& map, const Lane* lane) {
  if (!lane) return std::nullopt;
  const Roadblock* road = map.roadblock(lane->roadblock_id);
  if (!road) return std::nullopt;
  size_t n = road->lane_ids.size();
  return QAPair{"perception", "How many lanes are there in the ego vehicle's direction?",
                fmt::format("There {} {} lane{} in the ego's direction; the ego drives in lane {} from the left.",
                            n == 1 ? "is" : "are", n, n == 1 ? "" : "s", lane->lane_index + 1)};
}

// The nearest vehicle or cyclist in the ego's lane ahead.
const Annotation* lead_agent(const Frame& frame) {
  const Annotation* lead = nullptr;
  for (const auto& a : frame.annotations) {
    bool follows = a.cls == AgentClass::vehicle || a.cls == AgentClass::bicycle;
    if (follows && a.box.x > 0 && a.box.x < 50 && std::abs(a.box.y) < 2.0 && (!lead || a.box.x < lead->box.x))
      lead = &a;
  }
  return lead;
}

std::optional<QAPair> lead_will_stop(const Log& log, int index) {
  const Frame& frame = log.frames[index];
  const Annotation* lead = lead_agent(frame);
  if (!lead) return std::nullopt;
  const std::string question = "Will the vehicle in front of the ego stop within the next 3 seconds?";
  double speed = lead->velocity.norm();
  if (speed < kStopSpeed)
    return QAPair{"prediction", question, fmt::format("It is already stopped, {:.0f} m ahead.", lead->box.x)};
  for (int k = 1; k <= 6 && index + k < int(log.frames.size()); ++k)
    for (const auto& a : log.frames[index + k].annotations)
      if (a.track_token == lead->track_token && a.velocity.norm() < kStopSpeed)
        return QAPair{"prediction", question,
                      fmt::format("Yes, the {} {:.0f} m ahead comes to a stop in about {:.1f} s.", to_string(lead->cls),
                                  lead->box.x, 0.5 * k)};
  return QAPair{"prediction", question,
                fmt::format("No, the {} {:.0f} m ahead keeps moving at about {:.0f} m/s.", to_string(lead->cls),
                            lead->box.x, speed)};
}

bool pedestrian_in_path(const Frame& frame) {
  for (const auto& a : frame.annotations)
    if (a.cls == AgentClass::pedestrian && a.box.x > 0 && a.box.x < 25 && std::abs(a.box.y) < 3) return true;
  return false;
}

QAPair planning(const Log& log, int index, const std::optional<LightAhead>& light) {
  const Frame& frame = log.frames[index];
  const std::string question = "What should the ego vehicle do next, and why?";
  double v0 = frame.ego.velocity.norm();
  int future = std::min<int>(index + 6, int(log.frames.size()) - 1);  // 3 s ahead
  double v1 = log.frames[future].ego.velocity.norm();
  std::string manoeuvre = frame.command == DrivingCommand::left    ? " and turn left"
                          : frame.command == DrivingCommand::right ? " and turn right"
                                                                   : "";
  std::string action, reason;
  if (v1 < kStopSpeed) {
    action = v0 < kStopSpeed ? "Stay stopped" : "Come to a stop";
  } else if (v1 < 0.7 * v0) {
    action = "Slow down";
  } else if (v1 > 1.3 * v0 + 1.0) {
    action = "Accelerate";
  } else {
    action = "Keep a steady speed";
  }
  bool slowing = v1 < 0.7 * v0 + 0.1 || v1 < kStopSpeed;
  if (slowing && light && light->state == TrafficLightState::red) reason = "because the traffic light ahead is red";
  else if (slowing && pedestrian_in_path(frame)) reason = "to give way to a pedestrian in the path";
  else if (slowing && lead_agent(frame)) reason = "to keep a safe distance to the vehicle in front";
  else if (slowing) reason = "to negotiate the road ahead safely";
  else if (action == "Accelerate") reason = "because the road ahead is clear";
  else reason = "following the lane";
  return {"planning", question, fmt::format("{}{}, {}.", action, manoeuvre, reason)};
}

}  // namespace

std::vector<QAPair> make_qa(const Log& log, int frame_index, const Map& map) {
  const Frame& frame = log.frames.at(frame_index);
  const Lane* lane = ego_lane(frame, map);
  auto light = light_ahead(frame, map, lane);
  std::vector<QAPair> qa{objects_ahead(frame), traffic_light(light)};
  for (auto item : {lane_count(map, lane), lead_will_stop(log, frame_index)})
    if (item) qa.push_back(*item);
  qa.push_back(planning(log, frame_index, light));
  return qa;
}

}  // namespace sgdrive
