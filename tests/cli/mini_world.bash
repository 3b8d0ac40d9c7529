# Sourced by the CLI tests (not a test itself: CTest runs tests/cli/*.sh only).
# make_mini_world SGDRIVE SEED OUT: a one-town-per-split, 12 s world with a small camera.
make_mini_world() {
  local sgdrive=$1 seed=$2 out=$3
  cat > "$out.json" <<JSON
{
  "name": "mini", "seed": $seed,
  "splits": {"train": {"towns": 1, "logs_per_town": 1}, "test": {"towns": 1, "logs_per_town": 1}},
  "simulation": {"duration_s": 12},
  "sensors": {"cameras": [{"name": "cam_f0", "width": 96, "height": 54}]}
}
JSON
  SGDRIVE_QUIET=1 "$sgdrive" generate --preset "$out.json" --out "$out" --threads 2 >/dev/null
}

# write_short_run_config OUT: the tiny SGDrive run config with one camera frame and a few steps
# per stage (the vision pretraining on the data set's own images), for end-to-end CLI tests.
write_short_run_config() {
  cat > "$1" <<'JSON'
{"base": "tiny", "features": {"num_frames": 1},
 "vision_pretraining": {"world": "", "train": {"steps": 2, "batch_size": 2, "warmup_steps": 1, "log_interval": 1}},
 "stage1a": {"steps": 1, "batch_size": 2, "warmup_steps": 1, "log_interval": 1},
 "stage1b": {"steps": 2, "batch_size": 2, "warmup_steps": 1, "log_interval": 1},
 "stage2": {"train": {"epochs": 2, "warmup_steps": 1, "log_interval": 1}},
 "stage3": {"train": {"steps": 3, "batch_size": 2, "log_interval": 1}, "rft": {"group_size": 4}}}
JSON
}
