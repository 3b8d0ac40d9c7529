// Per-cell object targets of one camera image, for pretraining the tiny preset's vision tower
// (not in the paper: InternVL3's tower arrives pretrained; the tiny one starts random and does not
// learn to find agents from 600 scenes of stage 1). The image is cut into columns × rows cells —
// with one tile per image, exactly the visual tokens after pixel shuffle — and each cell is given
// the nearest agent whose projected 3-D box overlaps it: its class and its ego-frame centre.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "common/image.h"
#include "scene/frame.h"
#include "scene/scene.h"

namespace sgdrive {

struct ImageObjects {
  int columns = 0, rows = 0;
  std::vector<int> labels;     // [rows · columns] row-major: agent_label (0, 1, 2) or kAgentNoObject
  std::vector<float> centres;  // [rows · columns · 2]: the agent's ego-frame x, y; 0 where no object
};

// Boxes of the head's three classes whose centre lies within max_range_m of the ego and whose 8
// corners are all in front of the camera (≥ 0.1 m; nearer ones are cut by the image border and
// dropped), projected with the pinhole calibration; a cell takes the nearest box whose image
// rectangle overlaps it with positive area.
ImageObjects image_objects(const CameraCalibration& camera, const std::vector<Annotation>& annotations, int columns,
                           int rows, double max_range_m);

// One pretraining example: a scene's current-frame image from `camera` and its cells (grid × grid).
struct ImageObjectExample {
  Image image;
  ImageObjects objects;
};
// The scene must hold that camera in its current frame (an Error naming scene and camera otherwise).
ImageObjectExample image_object_example(const Scene& scene, const std::string& camera, int grid, double max_range_m);

// Cell-level figures of predicted against true ImageObjects (same grids, in pairs): precision and
// recall of the object cells (label ≠ no object), and over the cells both call an object the
// class accuracy and the mean centre distance in metres (null — NaN — when there are none).
// Keys: cells, object_cells, predicted_object_cells, precision, recall, class_accuracy, centre_error_m.
std::map<std::string, double> image_object_scores(const std::vector<ImageObjects>& truth,
                                                  const std::vector<ImageObjects>& predicted);

}  // namespace sgdrive
