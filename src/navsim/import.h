// A NAVSIM download -> one sgdrive data set (scene/dataset.h), so that every command runs on real
// data: the split's OpenScene log pickles, the nuPlan maps they drive on, the scenes NAVSIM's
// scene filter selects (docs/reference/navsim.md §2), and optionally the sensors those scenes' agents see.
//
// Logs stream through a few at a time (memory holds the maps and a handful of logs, not the
// split). Sensors are copied into the data set, not referenced: a data set is one self-contained
// file that training reads at random, and only the requested cameras (SGDrive reads cam_f0) of the
// history frames of kept scenes travel, a few GB for navtest instead of the download's 2 TB.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "navsim/scene_filter.h"

namespace sgdrive {

struct NavsimImportOptions {
  std::string logs_dir;     // the split's folder of <log>.pkl files (navsim_logs/<split>)
  std::string maps_root;    // NUPLAN_MAPS_ROOT
  std::string sensors_dir;  // the split's sensor_blobs folder; empty: no sensors
  std::vector<std::string> cameras = {"cam_f0"};
  bool lidar = false;
  NavsimSceneFilter filter;
  std::string filter_name;  // where the filter came from, for messages and the data set's info
  std::string split;        // the split's name in the data set
  bool allow_missing_logs = false;
  std::string out;
  int threads = 0;
};

struct NavsimImportSummary {
  int64_t logs = 0, frames = 0, scenes = 0;
  int64_t bytes_read = 0;                   // log pickles and sensor files
  std::map<std::string, int64_t> filtered;  // windows dropped, by reason
  std::vector<std::string> missing_logs;    // named by the filter, absent from logs_dir
  std::vector<std::string> missing_tokens;  // named by the filter, found in no window
  std::vector<std::string> scenes_missing_sensors;  // kept scenes with a requested sensor file absent
  std::vector<std::string> missing_sensor_files;  // the first few
  double seconds = 0;
  int64_t out_bytes = 0;
};

// Throws Error before writing anything when the filter names logs that are not there (unless
// allow_missing_logs), or cannot be honoured; a log that fails to parse is an Error naming it, and
// nothing appears at `out`.
NavsimImportSummary import_navsim(const NavsimImportOptions& options);

}  // namespace sgdrive
