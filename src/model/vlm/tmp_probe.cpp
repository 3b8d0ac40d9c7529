#include "model/torch_pch.h"
int sgdrive_tmp_probe() { return (int)torch::ones({2}).sum().item<float>(); }
