// Writes a Log as an OpenScene log pickle (docs/reference/navsim.md §11.1) that NAVSIM's scene loader and
// sgdrive's reader (openscene_log.h) load: the keys, types and numpy arrays OpenScene writes,
// with values chosen so that reading them back gives the Log's own numbers bit for bit (the
// quaternion of each heading is searched until pyquaternion's yaw returns that very heading).
// Keys NAVSIM never reads carry what sgdrive's frames hold beyond OpenScene's schema: per frame
// `sgdrive_qa` (question-answer pairs), per camera `sgdrive_sensor2ego_rotation/translation`
// (the calibration as stored, not recomposed through the LiDAR).
#pragma once

#include <array>
#include <string>

#include "scene/frame.h"

namespace sgdrive {

struct OpenSceneWriteOptions {
  std::string map_location;  // one of nuPlan's four (nuplan_map.h)
  // Sensor file names written into the pickle (relative to sensor_blobs/<split>); which exist is
  // the caller's business. Cameras are those each frame holds (their calibrations are written).
  bool lidar = false;
};

std::string openscene_log_pickle(const Log& log, const OpenSceneWriteOptions& options);

// The quaternion (w, 0, y, z) of a rotation by `yaw` about the vertical, nudged by a few units in
// the last place (and y by a fraction of a microradian of pitch where that is not enough) until
// pyquaternion_yaw(w, 0, y, z) == yaw exactly (yaw in [-pi, pi]; an Error if none does).
std::array<double, 4> quaternion_for_yaw(double yaw);

// NAVSIM's camera folder names: cam_f0 -> CAM_F0.
std::string camera_folder(const std::string& name);

}  // namespace sgdrive
