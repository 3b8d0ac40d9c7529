// Procedural towns (docs/reference/simworld.md §1): a road network of straight and curved roads, 4-way and T
// intersections, 1-3 lanes per direction, one-way streets, with every nuPlan layer filled.
//
// What a town looks like: a jittered grid of junctions (grid_columns x grid_rows), each joined to
// its grid neighbours by a road; some grid edges are dropped (T junctions, corners, straight
// pass-throughs where lane counts may merge), some roads are one-way, some bulge into curves.
// Roads are straight stubs at both ends (crosswalks and stop lines sit on them) with circular
// arcs (biarcs) in between. Right-hand traffic.
//
// Conventions of the generated Map (what the simulation and the sensors may rely on):
// * Ids come from one counter, so they are unique across all layers (boundaries included) and
//   routes may mix roadblock and roadblock-connector ids.
// * One roadblock per road direction; Lane::lane_index 0 is the leftmost lane in the direction of
//   travel (next to the centre line on two-way roads), increasing to the right;
//   Roadblock::lane_ids are in lane_index order. Lanes of a roadblock are offsets of one road
//   reference line (same vertex count, ~1 m apart), ending on straight stubs.
// * Lanes end at the junction mouth; lane connectors run from the exit lane's last baseline
//   vertex to the entry lane's first one (same points, same headings), sampled every ~0.5 m.
//   Every movement (left, straight, right; no U-turns) between the roads of a junction has
//   connectors: all lanes go straight, the leftmost turns left, the rightmost right (without a
//   straight movement the left half turns left, the right half right). The lane graph is strongly
//   connected (every lane reaches every lane); where those rules trap a lane (outer lanes of
//   multi-lane ring roads) extra connectors shift it by a lane through a junction.
// * Every junction, even a two-road bend, has an intersection polygon (the convex hull of its
//   connectors and road mouths), so roadblocks ∪ intersections ∪ car parks cover every lane and
//   connector (the drivable area of docs/reference/navsim.md §4).
// * Signalised junctions: every connector has has_traffic_light = true. Stop lines (1 per
//   incoming lane, 0.5 m deep, ending 0.5 m before the crosswalk or the mouth) exist on every
//   approach of signalised junctions (traffic_light) and of unsignalised 4-way junctions
//   (stop_sign), and on the stem of unsignalised T junctions (stop_sign or yield); a connector's
//   stop_line_ids holds its exit lane's stop line.
// * Crosswalks span the road just outside the junction mouth; walkways run along both road
//   edges (touching the kerb, outside the drivable area) and are cut where a car park adjoins the
//   road; car parks overlap the road edge by 0.5 m.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "common/config.h"
#include "geometry/se2.h"
#include "scene/map.h"

namespace sgdrive {

struct TownConfig {
  // Network (docs/reference/simworld.md §1): junctions on a jittered grid.
  int grid_columns = 4, grid_rows = 4;
  double road_length_min = 60, road_length_max = 160;  // nominal mouth-to-mouth length, m
  double node_jitter = 4;               // junction centres move up to this far in x and y, m
  double junction_rotation_deg = 3;     // each junction turns by up to this much
  double arm_skew_deg = 2;              // each road end turns by up to this much more
  double junction_margin = 8;           // mouths sit this far beyond the widest road's half width
  double drop_road_probability = 0.2;   // grid edges tried for removal (T junctions, bends)
  double one_way_probability = 0.15;    // roads tried for one-way (kept only if connectivity holds)
  double curved_road_probability = 0.3; // roads that bulge sideways into arcs
  double curve_bulge_max = 0.1;         // sideways bulge, fraction of the road length
  double road_min_radius = 50;          // m; sharper roads are straightened or rejected

  // Lanes.
  int lanes_min = 1, lanes_max = 3;     // per direction
  double asymmetric_lanes_probability = 0.2;  // two-way roads whose directions differ in lanes
  double lane_width_min = 3.2, lane_width_max = 3.8;
  double speed_limit_min = 8, speed_limit_max = 17;  // m/s, drawn per road
  double comfort_lateral_accel = 3.0;   // m/s²; caps limits on curves and turns: v = sqrt(a R)

  // Control and furniture.
  double signal_probability_4way = 0.85, signal_probability_3way = 0.3;
  double crosswalk_probability_signalised = 0.8, crosswalk_probability_unsignalised = 0.3;
  double crosswalk_width = 3.5;
  double walkway_width = 2.5;
  int carparks = 3;                     // attempted; ones that would overlap something are skipped
  double carpark_length_min = 20, carpark_length_max = 40;
  double carpark_depth_min = 12, carpark_depth_max = 20;

  // JSON "origin": [x, y]; world position of the grid's first junction before jitter (real nuPlan
  // maps sit at UTM ~(6.6e5, 4.0e6)).
  Vec2 origin{0, 0};
};

void read_config(ConfigReader& reader, TownConfig& config);

// Same config + seed -> identical map. The map is finalized. Generation retries internally with
// derived seeds when a draw breaks a geometric or connectivity rule; Error if none succeeds.
std::shared_ptr<Map> generate_town(const TownConfig& config, uint64_t seed, const std::string& name);

}  // namespace sgdrive
