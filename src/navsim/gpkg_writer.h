// Writes sgdrive's Map as a nuPlan GeoPackage (docs/reference/navsim.md §11.2) that nuPlan's GPKGMapsDB and
// sgdrive's own reader (nuplan_map.h) load: the layer and column names nuPlan reads, geometry as
// GeoPackage headers + little-endian WKB, every layer in the one UTM system that the `meta` table
// names, and the layers nuPlan requires even where sgdrive has nothing for them (road segments,
// generic drivable areas: empty). Columns nuPlan does not read carry what sgdrive's world knows
// beyond nuPlan's schema: boundaries.sgdrive_boundary_type and lane_connectors.sgdrive_turn_type
// (sgdrive's BoundaryType and TurnType codes), lane_connectors.sgdrive_stop_line_fids (every stop
// line, where nuPlan's traffic_light_stop_line_fids lists those of traffic lights); meta's
// sgdrive_map_name keeps the map's own name and marks the file as sgdrive's.
#pragma once

#include <string>

#include "scene/map.h"

namespace sgdrive {

// Writes `path` (which must not exist yet) atomically; `utm_epsg` is 326zz or 327zz.
void write_nuplan_map(const Map& map, const std::string& path, int utm_epsg);

// The GeoPackage geometry blob of a polygon (its ring closed on output) or a line string.
std::string gpkg_polygon_blob(const Ring& ring, int srs_id);
std::string gpkg_line_blob(const std::vector<Vec2>& points, int srs_id);

}  // namespace sgdrive
