// nuPlan's HD maps (docs/reference/navsim.md §11.2): one GeoPackage per location, found through the maps root as
// nuPlan's GPKGMapsDB finds it (MAPS_ROOT/<version>.json names each location's version, the file is
// MAPS_ROOT/<location>/<version>/map.gpkg), read layer by layer into sgdrive's Map with every
// layer converted to the UTM zone of the `meta` table's projectedCoordSystem.
#pragma once

#include <memory>
#include <string>

#include "scene/map.h"

namespace sgdrive {

// The four nuPlan locations; NAVSIM's log pickles name their map by one of these.
extern const char* const kNuplanLocations[4];
constexpr const char* kNuplanMapVersion = "nuplan-maps-v1.0";

// MAPS_ROOT/<location>/<version>/map.gpkg with the version from MAPS_ROOT/<map_version>.json;
// throws Error naming the file that is missing or the location the json lacks.
std::string nuplan_map_file(const std::string& maps_root, const std::string& location,
                            const std::string& map_version = kNuplanMapVersion);

// The name the map goes by: the location, or the name sgdrive's export kept in the meta table
// (key sgdrive_map_name) for a map it wrote.
std::string nuplan_map_name(const std::string& gpkg_path, const std::string& location);

// Reads and finalizes the map; Map::name is nuplan_map_name's. A missing layer or column or a
// damaged geometry is an Error naming the file, the layer, the feature id and the field. A
// reference to an object the map lacks is repaired as nuPlan's lazy reader would live with it:
// the object that needs it is dropped, or the optional reference cleared, with a warning. Map polygons are simple rings: interior rings (holes) are dropped and a
// multi-polygon keeps its largest part, each counted in a warning.
std::unique_ptr<Map> read_nuplan_map(const std::string& gpkg_path, const std::string& location);

}  // namespace sgdrive
