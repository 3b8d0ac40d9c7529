// Driving question-answer pairs about a frame (docs/reference/simworld.md §6): perception, prediction and planning
// questions answered from the log's ground truth, the analogue of the driving QA that adapts the
// VLM in stage 1a (docs/reference/sgdrive.md §9.1).
#pragma once

#include <vector>

#include "scene/frame.h"
#include "scene/map.h"

namespace sgdrive {

std::vector<QAPair> make_qa(const Log& log, int frame_index, const Map& map);

}  // namespace sgdrive
