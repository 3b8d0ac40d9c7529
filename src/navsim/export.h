// An sgdrive data set (the synthetic world included) -> a NAVSIM download in the devkit's layout,
// which NAVSIM's own Python tools and `sgdrive import-navsim` load:
//   OUT/maps/nuplan-maps-v1.0.json, OUT/maps/<location>/<version>/map.gpkg   (all four locations)
//   OUT/navsim_logs/<split>/<log>.pkl                                        (OpenScene pickles)
//   OUT/sensor_blobs/<split>/<log>/<CAM_XX|MergedPointCloud>/<token>.<jpg|pcd>
//   OUT/scene_filter/<split>.yaml                                            (the split's scenes)
// NAVSIM's map API knows nuPlan's four locations only, so maps become locations in order of name;
// a data set with more than four maps is written as OUT/part-00/, OUT/part-01/, ... of up to four
// maps each, each a complete download. The folder appears complete or not at all.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace sgdrive {

struct NavsimExportOptions {
  std::string data;                 // the data set
  std::string out;                  // a folder that must not exist yet
  std::vector<std::string> splits;  // empty: every split
  bool sensors = true;              // JPEG and PCD files of the frames that hold them
};

struct NavsimExportSummary {
  int64_t logs = 0, frames = 0, scenes = 0, sensor_files = 0, bytes = 0;
  int parts = 1;
  double seconds = 0;
};

NavsimExportSummary export_navsim(const NavsimExportOptions& options);

}  // namespace sgdrive
