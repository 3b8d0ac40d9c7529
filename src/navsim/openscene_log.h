// OpenScene's log pickles (docs/reference/navsim.md §11.1): one file per nuPlan log, a list of 2 Hz frame dicts,
// read into sgdrive's Log as NAVSIM's scene loader reads them (navsim/common/dataclasses.py):
// ego pose = ego2global translation x, y and the yaw of the ego2global quaternion as pyquaternion
// computes it; velocity and acceleration = ego_dynamic_state[0:2] and [2:4]; boxes, names,
// velocities and track tokens from `anns` (absent in the test/private splits: no boxes); traffic
// lights as (lane connector id, is_red); the route as roadblock ids.
#pragma once

#include <string>
#include <vector>

#include "scene/frame.h"

namespace sgdrive {

// Where a frame's sensor files are, relative to the split's sensor_blobs folder, and how the
// cameras sit on the car.
struct OpenSceneSensors {
  struct Camera {
    std::string name;  // NAVSIM's lower-case name (cam_f0)
    std::string path;  // e.g. <log>/CAM_F0/<token>.jpg
    CameraCalibration calibration;  // width and height 0: known once the JPEG is read
  };
  std::vector<Camera> cameras;
  std::string lidar_path;  // e.g. <log>/MergedPointCloud/<token>.pcd; empty when absent
  std::array<double, 9> lidar2ego_rotation{1, 0, 0, 0, 1, 0, 0, 0, 1};
  std::array<double, 3> lidar2ego_translation{};
};

struct OpenSceneLog {
  Log log;                                 // frames without sensors
  std::vector<OpenSceneSensors> sensors;   // one per frame
};

// `bytes` is the pickle's content, `file` its path (the log name is the file name without .pkl,
// as NAVSIM's filter uses it). A missing key, a wrong type or shape, an unknown class name or map
// location is an Error naming the file, the frame index and token, and the field.
OpenSceneLog parse_openscene_log(const std::string& bytes, const std::string& file);
OpenSceneLog read_openscene_log(const std::string& path);

// pyquaternion's Quaternion(w, x, y, z).yaw_pitch_roll[0]: normalised first (when the squared norm
// is off 1 by 1e-14 or more), then atan2(2 (w z - x y), 1 - 2 (y**2 + z**2)), the squares taken
// with pow as Python takes them.
double pyquaternion_yaw(double w, double x, double y, double z);

// A quaternion (w, x, y, z) as a row-major rotation matrix (pyquaternion's rotation_matrix).
std::array<double, 9> rotation_matrix(double w, double x, double y, double z);

// Row-major 3x3 products (sums in index order): a * b, and a applied to v.
std::array<double, 9> matmul3(const std::array<double, 9>& a, const std::array<double, 9>& b);
std::array<double, 3> apply3(const std::array<double, 9>& a, const std::array<double, 3>& v);

}  // namespace sgdrive
