// Precompiled header of every torch target (CMakeLists.txt: sgdrive_torch_target). Only torch
// itself belongs here: project headers change too often to be worth precompiling.
#pragma once
#include <torch/torch.h>
