#!/usr/bin/env bash
# sgdrive viz prediction end to end: a tiny stage-1 run trained for 1 + 2 steps on a mini world,
# its world figure of a scene (a PNG of the layout's size), and clear errors for bad input.
set -eu
sgdrive=$1 source_dir=$2
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
source "$(dirname "$0")/mini_world.bash"
make_mini_world "$sgdrive" 7 "$tmp/mini.sqlite"
# The tiny run config with very short stages and one camera frame.
write_short_run_config "$tmp/run.json"
SGDRIVE_QUIET=1 "$sgdrive" train world --config "$tmp/run.json" --data "$tmp/mini.sqlite" --out "$tmp/run" \
  --max-samples 2 --threads 2 >/dev/null
token=$("$sgdrive" info --data "$tmp/mini.sqlite" --list train | head -n 1)
[ ${#token} -eq 16 ]
"$sgdrive" viz prediction --checkpoint "$tmp/run" --data "$tmp/mini.sqlite" --token "$token" --out "$tmp/pred.png"
[ "$(head -c 8 "$tmp/pred.png" | od -An -tx1 | tr -d ' \n')" = "89504e470d0a1a0a" ]
# IHDR width and height (big-endian, bytes 16–23). world_figure.h layout at 8 px/m on the tiny
# 50 × 50 m grid: two panels of 50·8 = 400 px, 8 px apart, each (50 + 6)·8 = 448 px high under a
# 30 px title; the 96 × 54 camera scaled to 448 px high is 96·448/54 = 796.4 px wide after another
# 8 px gap: ceil(808 + 8 + 796.4) = 1613 px. The legend below adds a few text rows.
width=$((16#$(od -An -tx1 -j16 -N4 "$tmp/pred.png" | tr -d ' \n')))
height=$((16#$(od -An -tx1 -j20 -N4 "$tmp/pred.png" | tr -d ' \n')))
[ "$width" -eq 1613 ] || { echo "width $width, expected 1613"; exit 1; }
[ "$height" -gt 478 ] && [ "$height" -lt 600 ] || { echo "height $height, expected 478 + a legend"; exit 1; }

expect_failure() {  # expect_failure "<text the message must contain>" args...
  local want=$1; shift
  if "$sgdrive" viz prediction "$@" 2>"$tmp/err"; then echo "accepted: $*"; exit 1; fi
  grep -qF -- "$want" "$tmp/err" || { echo "error for '$*' lacks '$want':"; cat "$tmp/err"; exit 1; }
}
run_args=(--checkpoint "$tmp/run" --data "$tmp/mini.sqlite")
expect_failure ffffffffffffffff "${run_args[@]}" --token ffffffffffffffff --out "$tmp/x.png"
grep -qF mini.sqlite "$tmp/err"  # names the data set too
expect_failure "$tmp/norun" --checkpoint "$tmp/norun" --data "$tmp/mini.sqlite" --token "$token" --out "$tmp/x.png"
expect_failure "$tmp/x.jpg" "${run_args[@]}" --token "$token" --out "$tmp/x.jpg"
[ ! -e "$tmp/x.png" ] && [ ! -e "$tmp/x.jpg" ]
