#!/usr/bin/env bash
# bench/navsim_import.sh DATA [SPLIT] [BUILD]: export-navsim of DATA's split (default test), then
# import-navsim of every part it wrote, with the front camera and the LiDAR; prints the time,
# throughput (scenes/s, MB/s of pickles and sensor files read) and peak memory of each step.
# A NAVSIM download cannot be fetched here, so the input is sgdrive's own world in NAVSIM's formats.
set -eu
data=$1 split=${2:-test} build=${3:-build}
src=$(cd "$(dirname "$0")/.." && pwd)
sgdrive=$src/$build/sgdrive
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
export SGDRIVE_QUIET=1
/usr/bin/time -f "export-navsim: %e s wall, peak RSS %M KB" "$sgdrive" export-navsim --data "$data" --split "$split" \
  --out "$work/navsim"
echo "written: $(du -sh "$work/navsim" | cut -f1)"
parts=("$work/navsim")
[ -d "$work/navsim/part-00" ] && parts=("$work/navsim"/part-*)
for p in "${parts[@]}"; do
  /usr/bin/time -f "  import-navsim $(basename "$p"): %e s wall, peak RSS %M KB" "$sgdrive" import-navsim \
    --logs "$p/navsim_logs/$split" --maps "$p/maps" --sensors "$p/sensor_blobs/$split" --cameras cam_f0 --lidar \
    --split "$p/scene_filter/$split.yaml" --out "$work/imported.sqlite" 2>&1 | grep -v '^\[' | grep -v '^  warning'
  rm -f "$work/imported.sqlite"
done
