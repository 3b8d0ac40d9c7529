// sgdrive's side of the cross-check against NAVSIM's own Python (compare.py): reads cases on stdin,
// prints sgdrive's answers with 17 significant digits. Modes:
//   lqr                 41 reference poses "x y heading" -> the tracker's velocity and curvature profiles
//   dijkstra            a lane graph (lane / conn / cand / start / target lines) -> the lane path
//   path                a discrete path, an offset, query arc lengths and a substring -> poses and points
//   town-dump SEED      a generated town's roadblock graph as JSON
//   town-correct SEED   lines "x y heading id id ..." -> the corrected route's block ids
// Built on request (`cmake --build build --target navsim_check`); not part of the tests, which run
// without NAVSIM.
#include <cstdio>
#include <iostream>
#include <set>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "geometry/discrete_path.h"
#include "metrics/lqr.h"
#include "scene/route.h"
#include "simworld/town.h"

namespace sgdrive {
namespace {

void lqr() {
  std::vector<EgoState> reference;
  for (EgoState s; std::cin >> s.x >> s.y >> s.heading;) reference.push_back(s);
  const LqrTracker tracker(reference);
  for (double v : tracker.velocity_profile()) std::printf("%.17g ", v);
  std::printf("\n");
  for (double k : tracker.curvature_profile()) std::printf("%.17g ", k);
  std::printf("\n");
}

void dijkstra() {
  Map map;
  map.name = "graph";
  std::vector<LaneGraphNode> candidates;
  LaneGraphNode start;
  RouteBlock target;
  std::set<MapId> roadblocks, connectors;
  for (std::string kind; std::cin >> kind;) {
    double length = 0;
    int is_connector = 0;
    if (kind == "lane") {
      Lane l;
      std::cin >> l.id >> l.roadblock_id >> length;
      l.baseline = Polyline({{0, 0}, {length, 0}});
      map.lanes.push_back(l);
      roadblocks.insert(l.roadblock_id);
    } else if (kind == "conn") {
      LaneConnector c;
      std::cin >> c.id >> c.roadblock_connector_id >> c.exit_lane >> c.entry_lane >> length;
      c.baseline = Polyline({{0, 0}, {length, 0}});
      map.lane_connectors.push_back(c);
      connectors.insert(c.roadblock_connector_id);
    } else if (kind == "cand" || kind == "start" || kind == "target") {
      MapId id;
      std::cin >> id >> is_connector;
      if (kind == "cand") candidates.push_back({id, is_connector != 0});
      if (kind == "start") start = {id, is_connector != 0};
      if (kind == "target") target = {id, is_connector != 0};
    }
  }
  for (MapId id : roadblocks) map.roadblocks.emplace_back().id = id;
  for (MapId id : connectors) map.roadblock_connectors.emplace_back().id = id;
  map.finalize();
  for (LaneGraphNode n : shortest_lane_path(map, candidates, start, target)) std::printf("%lld ", (long long)n.id);
  std::printf("\n");
}

void path() {
  int n = 0, queries = 0;
  double offset = 0, s0 = 0, s1 = 0;
  std::cin >> n;
  std::vector<SE2> states(n);
  for (SE2& s : states) std::cin >> s.x >> s.y >> s.heading;
  std::cin >> offset >> queries;
  const DiscretePath path = offset == 0 ? DiscretePath(states) : DiscretePath(states).parallel(offset);
  for (int i = 0; i < queries; ++i) {
    double s = 0;
    std::cin >> s;
    const SE2 p = path.interpolate(s);
    std::printf("%.17g %.17g %.17g\n", p.x, p.y, p.heading);
  }
  std::cin >> s0 >> s1;
  for (Vec2 v : path.substring(s0, s1)) std::printf("%.17g %.17g ", v.x, v.y);
  std::printf("\n");
}

nlohmann::json points(const std::vector<Vec2>& ring) {
  nlohmann::json out = nlohmann::json::array();
  for (Vec2 p : ring) out.push_back({p.x, p.y});
  return out;
}

void town(const std::string& mode, uint64_t seed) {
  const std::shared_ptr<Map> map = generate_town(TownConfig{}, seed, "check");
  if (mode == "town-dump") {
    nlohmann::json j;
    for (const Roadblock& r : map->roadblocks)
      j["roadblocks"].push_back({{"id", r.id}, {"polygon", points(r.polygon)}, {"lanes", r.lane_ids},
                                 {"succ", r.successors}, {"pred", r.predecessors}});
    for (const RoadblockConnector& r : map->roadblock_connectors)
      j["connectors"].push_back({{"id", r.id}, {"polygon", points(r.polygon)}, {"lanes", r.lane_connector_ids},
                                 {"from", r.from_roadblock}, {"to", r.to_roadblock}});
    for (const Lane& l : map->lanes) j["lanes"].push_back({{"id", l.id}, {"baseline", points(l.baseline.points())}});
    for (const LaneConnector& l : map->lane_connectors)
      j["lanes"].push_back({{"id", l.id}, {"baseline", points(l.baseline.points())}});
    std::printf("%s\n", j.dump().c_str());
    return;
  }
  for (std::string line; std::getline(std::cin, line);) {
    std::istringstream in(line);
    SE2 ego;
    in >> ego.x >> ego.y >> ego.heading;
    std::vector<MapId> ids;
    for (MapId id; in >> id;) ids.push_back(id);
    for (RouteBlock b : corrected_route(*map, route_blocks(*map, ids), ego)) std::printf("%lld ", (long long)b.id);
    std::printf("\n");
  }
}

}  // namespace
}  // namespace sgdrive

int main(int argc, char** argv) {
  const std::string mode = argc > 1 ? argv[1] : "";
  if (mode == "lqr") sgdrive::lqr();
  else if (mode == "dijkstra") sgdrive::dijkstra();
  else if (mode == "path") sgdrive::path();
  else if ((mode == "town-dump" || mode == "town-correct") && argc > 2) sgdrive::town(mode, std::stoull(argv[2]));
  else {
    std::fprintf(stderr, "usage: navsim_check lqr|dijkstra|path|town-dump SEED|town-correct SEED < cases\n");
    return 2;
  }
  return 0;
}
