#!/usr/bin/env bash
# Bad input, as an adversarial user gives it: every case must exit 1 with one line on stderr
# ("error: ...", naming the file or option and the field), leave its outputs unwritten and its
# inputs unchanged. The cases are generated here, per category of the README's reliability
# table, which this prints (tried / pass / fail).
set -u
sgdrive=$1
root=$2
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
source "$(dirname "$0")/mini_world.bash"
in=$tmp/in out=$tmp/out
mkdir -p "$in" "$out"
export SGDRIVE_QUIET=1

# What a case may not touch: every file's checksum and every folder under $in and $out.
snapshot() { find "$in" "$out" \( -type f -exec md5sum {} + \) -o -type d -print | sort; }

declare -A tried failed
categories=()
failures=0
# check CATEGORY TEXT COMMAND...: exit 1, one stderr line "error: ...TEXT...", nothing changed.
check() {
  local category=$1 want=$2; shift 2
  [ -n "${tried[$category]+x}" ] || { categories+=("$category"); tried[$category]=0; failed[$category]=0; }
  tried[$category]=$((tried[$category] + 1))
  local before after err rc
  before=$(snapshot)
  err=$(timeout 120 "$@" 2>&1 >/dev/null); rc=$?
  after=$(snapshot)
  local why=""
  [ "$rc" -eq 1 ] || why="exit $rc"
  [ "$(printf '%s\n' "$err" | wc -l)" -eq 1 ] && [[ $err == "error: "* ]] || why="$why; not one 'error:' line"
  grep -qF -- "$want" <<<"$err" || why="$why; no '$want'"
  [ "$before" = "$after" ] || why="$why; files changed: $(diff <(echo "$before") <(echo "$after") | grep '^[<>]' | head -n 3 | tr '\n' ' ')"
  if [ -n "$why" ]; then
    failed[$category]=$((failed[$category] + 1)); failures=$((failures + 1))
    echo "FAIL [$category] ${why#; }: $(printf '%q ' "${@:2}" | cut -c1-300) -> $(head -c 400 <<<"$err")"
  fi
}

# ---- Inputs: a small world, a trained ego MLP, configs ----
make_mini_world "$sgdrive" 5 "$in/data.sqlite"
split=test
[ -n "$("$sgdrive" info --data "$in/data.sqlite" --list test | head -n 1)" ] || split=train
token=$("$sgdrive" info --data "$in/data.sqlite" --list $split | head -n 1)
echo '{"train": {"steps": 2, "batch_size": 4, "seed": 1}}' >"$in/mlp.json"
"$sgdrive" train ego-mlp --data "$in/data.sqlite" --config "$in/mlp.json" --out "$in/mlp" >/dev/null
write_short_run_config "$in/world.json"
python3 -c "print('[' * 100000 + ']' * 100000)" >"$in/deep.json"
deep_array=$(python3 -c "print('[' * 50000 + ']' * 50000)")  # an argument holds 128 KiB at most
cp "$in/data.sqlite" "$in/data.csv"; cp "$in/data.sqlite" "$in/data.json"; cp "$in/data.sqlite" "$in/data.png"
cp "$in/data.sqlite.json" "$in/preset.json"
printf 'a b c a b\n' >"$in/corpus.txt"
printf 'token,pose,x,y,heading\n' >"$in/traj.csv"
mlp_config() { echo "{\"train\": $1}" >"$in/$2.json"; echo "$in/$2.json"; }

# ---- 1. A command never writes over what it reads ----
c=overwrite
check $c "would overwrite --data" "$sgdrive" evaluate --data "$in/data.csv" --split $split --agent human --out "$in/data.csv"
check $c "would overwrite --data" "$sgdrive" evaluate --data "$in/data.json" --split $split --agent human --out "$in/data.csv"
check $c "would overwrite --trajectories" "$sgdrive" evaluate --data "$in/data.sqlite" --split $split --agent trajectories --trajectories "$in/traj.csv" --out "$in/traj.csv"
check $c "would overwrite --data" "$sgdrive" viz scene --data "$in/data.png" --token "$token" --out "$in/data.png"
check $c "would overwrite --preset" "$sgdrive" generate --preset "$in/preset.json" --out "$in/preset.json"
check $c "would overwrite --corpus" "$sgdrive" tokenize train --corpus "$in/corpus.txt" --out "$in/corpus.txt"
check $c "would overwrite --text" "$sgdrive" tokenize corpus --text "$in/corpus.txt" --out "$in/corpus.txt"

# ---- 2. JSON nested 100k deep, in every reader ----
c=deep-json
check $c "$in/deep.json: JSON nested deeper than" "$sgdrive" generate --preset "$in/deep.json" --out "$out/x.sqlite"
check $c "$in/deep.json: JSON nested deeper than" "$sgdrive" train ego-mlp --data "$in/data.sqlite" --config "$in/deep.json" --out "$out/run"
check $c "$in/deep.json: JSON nested deeper than" "$sgdrive" train world --data "$in/data.sqlite" --config "$in/deep.json" --out "$out/run"
check $c "$in/deep.json: JSON nested deeper than" "$sgdrive" demo --data "$in/data.sqlite" --config "$in/deep.json" --out "$out/demo"
check $c "$in/deep.json: JSON nested deeper than" "$sgdrive" tokenize --tokenizer "$in/deep.json" hello
check $c "--decode TEXT (a JSON array of token ids): JSON nested deeper than" "$sgdrive" tokenize --decode "$deep_array"

# ---- 3. Values: taken as written or refused ----
c=values
echo '{"model": {"hidden_dim": 4294967297}}' >"$in/v0.json"
check $c "field 'hidden_dim' = 4294967297 is out of range [1, 65536]" "$sgdrive" train ego-mlp --data "$in/data.sqlite" --out "$out/run" \
  --config "$in/v0.json"
check $c "field 'batch_size' = 4294967300 is out of range" "$sgdrive" train ego-mlp --data "$in/data.sqlite" --out "$out/run" \
  --config "$(mlp_config '{"batch_size": 4294967300}' v1)"
check $c "field 'batch_size' must be an integer, got 2.7" "$sgdrive" train ego-mlp --data "$in/data.sqlite" --out "$out/run" \
  --config "$(mlp_config '{"batch_size": 2.7}' v2)"
check $c "key 'lr' appears twice" "$sgdrive" train ego-mlp --data "$in/data.sqlite" --out "$out/run" \
  --config "$(mlp_config '{"lr": 0.1, "lr": 0.2}' v3)"
check $c "field 'seed' = -1 is out of range" "$sgdrive" train ego-mlp --data "$in/data.sqlite" --out "$out/run" \
  --config "$(mlp_config '{"seed": -1}' v4)"
check $c "field 'steps' = 1e+300 is out of range" "$sgdrive" train ego-mlp --data "$in/data.sqlite" --out "$out/run" \
  --config "$(mlp_config '{"steps": 1e300}' v5)"
check $c "number out of range" "$sgdrive" train ego-mlp --data "$in/data.sqlite" --out "$out/run" \
  --config "$(mlp_config '{"lr": 1e400}' v6)"
echo '{"name": "t", "splits": {"test": {"towns": 1.5}}}' >"$in/towns.json"
check $c "field 'towns' must be an integer, got 1.5" "$sgdrive" generate --preset "$in/towns.json" --out "$out/x.sqlite"
python3 -c "
import json; t = json.load(open('$root/configs/tokenizer/tiny.json')); t['extra'] = 1
json.dump(t, open('$in/tokenizer.json', 'w'))"
check $c "$in/tokenizer.json: unknown field 'extra'" "$sgdrive" tokenize --tokenizer "$in/tokenizer.json" hello
check $c "--decode: field 'TEXT[1]' must be an integer, got 2.5" "$sgdrive" tokenize --decode "[1, 2.5]"

# ---- 4. Errors before the first step, and a resume keeps its run's configuration ----
c=early
python3 -c "
import json; c = json.load(open('$in/world.json')); c['stage1b']['frozen'] = ['vlm.visoin.']
json.dump(c, open('$in/frozen.json', 'w'))"
check $c "$in/frozen.json: stage1b: field 'frozen': prefix 'vlm.visoin.' matches no parameter" \
  "$sgdrive" train world --data "$in/data.sqlite" --config "$in/frozen.json" --out "$out/run"
check $c "$in/frozen.json: stage1b: field 'frozen'" "$sgdrive" demo --data "$in/data.sqlite" --config "$in/frozen.json" --out "$out/demo"
python3 -c "
import json; c = json.load(open('$in/world.json')); c['stage2']['trian'] = {}
json.dump(c, open('$in/stage2.json', 'w'))"
check $c "stage2: unknown field 'trian'" "$sgdrive" demo --data "$in/data.sqlite" --config "$in/stage2.json" --out "$out/demo"
check $c "the configuration differs from the run's in train.lr" "$sgdrive" train ego-mlp --data "$in/data.sqlite" --out "$in/mlp" \
  --resume --config "$(mlp_config '{"steps": 2, "batch_size": 4, "seed": 1, "lr": 0.5}' r1)"

# ---- 5. Failures exit non-zero: unscored scenes, non-finite weights ----
c=fail-loudly
check $c "could not be scored with pdms" "$sgdrive" evaluate --data "$in/data.sqlite" --split $split --agent trajectories \
  --trajectories "$in/traj.csv" --out "$out/x.csv"
cp -r "$in/mlp" "$in/nan-mlp"
python3 - "$in/nan-mlp/$(cat "$in/mlp/latest")/model.safetensors" <<'PY'
import json, struct, sys
path = sys.argv[1]
data = bytearray(open(path, 'rb').read())
n = struct.unpack('<Q', data[:8])[0]
header = json.loads(data[8:8 + n])
name = sorted(k for k in header if k != '__metadata__')[0]
begin = 8 + n + header[name]['data_offsets'][0]
data[begin:begin + 4] = struct.pack('<f', float('nan'))
open(path, 'wb').write(data)
PY
check $c "holds NaN or infinite values" "$sgdrive" evaluate --data "$in/data.sqlite" --split $split --agent ego_mlp \
  --checkpoint "$in/nan-mlp" --out "$out/x.csv"
check $c "holds NaN or infinite values" "$sgdrive" plan --data "$in/data.sqlite" --token "$token" --agent ego_mlp --checkpoint "$in/nan-mlp"
cp "$in/data.sqlite" "$in/bad-map.sqlite"
python3 -c "
import sqlite3; db = sqlite3.connect('$in/bad-map.sqlite')
for name, data in db.execute('SELECT name, data FROM map').fetchall():
    data = bytearray(data); data[len(data) // 2] ^= 1
    db.execute('UPDATE map SET data = ? WHERE name = ?', (bytes(data), name))
db.commit()"
check $c "could not be scored" "$sgdrive" evaluate --data "$in/bad-map.sqlite" --split $split --agent human --out "$out/x.csv"

# ---- 6. The error contract: one line, exit 1, for whatever the user got wrong ----
c=contract
check $c "--threads" "$sgdrive" info --data "$in/data.sqlite" --threads -1
check $c "--bogus" "$sgdrive" info --data "$in/data.sqlite" --bogus
check $c "subcommand is required" "$sgdrive"
check $c "subcommand" "$sgdrive" train
python3 -c "print('{\"' + 'x' * (50 << 20) + '\": 1}')" >"$in/long.json"
check $c "more bytes)" "$sgdrive" train ego-mlp --data "$in/data.sqlite" --out "$out/run" --config "$in/long.json"
check $c "unknown scene token 'a\\nb'" "$sgdrive" plan --data "$in/data.sqlite" --token $'a\nb' --agent human
touch "$in/afile"
check $c "$in/afile" "$sgdrive" train ego-mlp --data "$in/data.sqlite" --config "$in/mlp.json" --out "$in/afile/run"
check $c "$in/afile" "$sgdrive" evaluate --data "$in/data.sqlite" --split $split --agent human --out "$in/afile/x.csv"
check $c "--out '$in/x.txt': must end in .csv" "$sgdrive" evaluate --data "$in/data.sqlite" --split $split --agent human --out "$in/x.txt"

# ---- 7. Damage that would go unseen: images, run state, FIFOs ----
c=damage
cp "$in/data.sqlite" "$in/bad-jpeg.sqlite"
python3 -c "
import sqlite3; db = sqlite3.connect('$in/bad-jpeg.sqlite')
rowid, data = db.execute(\"SELECT rowid, data FROM sensor WHERE kind = 'camera' LIMIT 1\").fetchone()
data = bytearray(data); data[len(data) // 2] ^= 0x10
db.execute('UPDATE sensor SET data = ? WHERE rowid = ?', (bytes(data), rowid)); db.commit()"
check $c "JPEG checksum mismatch" "$sgdrive" export-navsim --data "$in/bad-jpeg.sqlite" --out "$out/navsim"
cp -r "$in/mlp" "$in/far-mlp"
state="$in/far-mlp/$(cat "$in/mlp/latest")/state.json"
python3 -c "
import json; s = json.load(open('$state')); s['step'] = 10 ** 15; json.dump(s, open('$state', 'w'))"
check $c "state.json: field 'step' = 1000000000000000 is beyond the run's 2 steps" \
  "$sgdrive" train ego-mlp --data "$in/data.sqlite" --out "$in/far-mlp" --resume
mkfifo "$in/fifo.json"
check $c "$in/fifo.json: not a regular file" "$sgdrive" train ego-mlp --data "$in/data.sqlite" --out "$out/run" --config "$in/fifo.json"
check $c "$in/fifo.json: not a regular file" "$sgdrive" generate --preset "$in/fifo.json" --out "$out/x.sqlite"

# ---- The table ----
echo
echo "| category | tried | pass | fail |"
echo "|---|---|---|---|"
total=0
for category in "${categories[@]}"; do
  echo "| $category | ${tried[$category]} | $((tried[$category] - failed[$category])) | ${failed[$category]} |"
  total=$((total + tried[$category]))
done
echo "| all | $total | $((total - failures)) | $failures |"
[ "$failures" -eq 0 ]
