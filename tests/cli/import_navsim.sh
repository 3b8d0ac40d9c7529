#!/usr/bin/env bash
# sgdrive import-navsim on a NAVSIM download written by Python (tests/navsim/fixtures/
# navsim_download.py): the devkit's environment variables and split names, evaluate on the result,
# and bad input giving one error, exit 1 and no output file.
set -u
sgdrive=$1 src=$2
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
source "$src/tests/cli/expect_error.bash"
export SGDRIVE_QUIET=1

/usr/bin/python3 "$src/tests/navsim/fixtures/navsim_download.py" "$tmp" || { echo "FAIL: fixture script"; exit 1; }
# A devkit checkout with the split definitions, as NAVSIM_DEVKIT_ROOT points at one.
configs=$tmp/devkit/navsim/planning/script/config/common/train_test_split
mkdir -p "$configs/scene_filter"
printf 'defaults:\n  - scene_filter: navtest\n\ndata_split: test\n' > "$configs/navtest.yaml"
cp "$tmp/scene_filter.yaml" "$configs/scene_filter/navtest.yaml"
export OPENSCENE_DATA_ROOT=$tmp NUPLAN_MAPS_ROOT=$tmp/maps NAVSIM_DEVKIT_ROOT=$tmp/devkit

out=$("$sgdrive" import-navsim --split navtest --allow-missing-logs --sensors "$tmp/sensor_blobs/test" \
      --out "$tmp/navtest.sqlite" 2>&1) || fail "import-navsim: $out"
grep -q "3 scenes" <<<"$out" || fail "import-navsim did not report 3 scenes: $out"
grep -q "1 logs the filter names are missing" <<<"$out" || fail "missing log not reported: $out"
grep -q "1 scenes lack a requested sensor file" <<<"$out" || fail "missing sensors not reported: $out"
tokens=$("$sgdrive" info --data "$tmp/navtest.sqlite" --list navtest | tr '\n' ' ')
[ "$tokens" = "a1b2000000000003 a1b2000000000009 c3d4000000000003 " ] || fail "scene tokens: $tokens"
"$sgdrive" evaluate --data "$tmp/navtest.sqlite" --split navtest --agent human --metric pdms \
  --out "$tmp/human.csv" >/dev/null 2>&1 || fail "evaluate on the imported data set"
[ "$(wc -l < "$tmp/human.csv")" -eq 4 ] || fail "evaluate wrote $(wc -l < "$tmp/human.csv") lines, expected 4"

# A failed import leaves no output file.
expect_failed_import() {
  expect_error "$@"
  [ -e "$tmp/bad.sqlite" ] && fail "a failed import left $tmp/bad.sqlite"
}
expect_failed_import "log_names: 1 of the 3 logs" "$sgdrive" import-navsim --split navtest --out "$tmp/bad.sqlite"
printf 'tokens: [a\nhas_route: maybe\n' > "$tmp/broken.yaml"
expect_failed_import "$tmp/broken.yaml:1: tokens: a flow list must close" \
  "$sgdrive" import-navsim --logs "$tmp/navsim_logs/test" --split "$tmp/broken.yaml" --out "$tmp/bad.sqlite"
mkdir -p "$tmp/badlogs" && cp "$tmp/bad_logs/truncated.pkl" "$tmp/badlogs/"
expect_failed_import "$tmp/badlogs/truncated.pkl" "$sgdrive" import-navsim --logs "$tmp/badlogs" --out "$tmp/bad.sqlite"
expect_failed_import "no such log folder" "$sgdrive" import-navsim --logs "$tmp/nowhere" --out "$tmp/bad.sqlite"
exit $status
