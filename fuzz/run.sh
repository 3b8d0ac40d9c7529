#!/usr/bin/env bash
# run.sh FUZZER NAME SOURCE_DIR SECONDS: replays fuzz/regressions/NAME/* (inputs that once crashed
# a parser), then fuzzes from the seeds of fuzz/seeds.py for SECONDS. Exits non-zero on a crash;
# the crashing input is kept as crash-* in the working folder, to become a regression file.
set -u
fuzzer=$1 name=$2 src=$3 seconds=$4
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
/usr/bin/python3 "$src/fuzz/seeds.py" "$work/seeds" || exit 1
mkdir -p "$work/corpus"
cp "$work/seeds/$name"/* "$work/corpus/"
regressions=("$src/fuzz/regressions/$name"/*)
if [ -e "${regressions[0]}" ]; then
  "$fuzzer" "${regressions[@]}" >"$work/replay.log" 2>&1 || { cat "$work/replay.log"; echo "FAIL: a regression input crashes fuzz_$name"; exit 1; }
fi
cd "$work"
"$fuzzer" -max_total_time="$seconds" -seed=1 -max_len=8192 -print_final_stats=1 corpus >"$work/fuzz.log" 2>&1
rc=$?
grep -E "^stat::number_of_executed_units|^Done" "$work/fuzz.log"
if [ $rc -ne 0 ]; then
  tail -40 "$work/fuzz.log"
  for f in crash-* leak-* timeout-*; do [ -e "$f" ] && cp "$f" "$src/fuzz/$name-$f" && echo "kept $src/fuzz/$name-$f"; done
  echo "FAIL: fuzz_$name found a crash"
  exit 1
fi
