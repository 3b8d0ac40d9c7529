#!/usr/bin/env bash
# export-navsim then import-navsim: evaluate gives byte-identical CSVs on the original and the
# round-tripped data set, and Python's own pickle, numpy and sqlite3 read what export wrote.
set -u
sgdrive=$1 src=$2
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
source "$src/tests/cli/expect_error.bash"
export SGDRIVE_QUIET=1
. "$src/tests/cli/mini_world.bash"

make_mini_world "$sgdrive" 3 "$tmp/world.sqlite"
"$sgdrive" export-navsim --data "$tmp/world.sqlite" --out "$tmp/navsim" >/dev/null || { echo "FAIL: export-navsim"; exit 1; }
"$sgdrive" import-navsim --logs "$tmp/navsim/navsim_logs/test" --maps "$tmp/navsim/maps" \
  --sensors "$tmp/navsim/sensor_blobs/test" --split "$tmp/navsim/scene_filter/test.yaml" \
  --out "$tmp/back.sqlite" >/dev/null 2>&1 || { echo "FAIL: import-navsim of the export"; exit 1; }
"$sgdrive" export-navsim --data "$tmp/world.sqlite" --out "$tmp/navsim" >/dev/null 2>&1 &&
  fail "export-navsim over an existing folder succeeded"

for agent in human constant_velocity pdm_closed; do
  "$sgdrive" evaluate --data "$tmp/world.sqlite" --split test --agent $agent --metric pdms,epdms \
    --out "$tmp/a-$agent.csv" >/dev/null 2>&1 || fail "evaluate $agent on the original"
  "$sgdrive" evaluate --data "$tmp/back.sqlite" --split test --agent $agent --metric pdms,epdms \
    --out "$tmp/b-$agent.csv" >/dev/null 2>&1 || fail "evaluate $agent on the round trip"
  for metric in pdms epdms; do
    cmp -s "$tmp/a-$agent-$metric.csv" "$tmp/b-$agent-$metric.csv" ||
      fail "$agent $metric: the CSVs differ after export and import"
  done
done

# A leaderboard submission from an agent, read by Python's pickle and scored back from the file.
"$sgdrive" evaluate --data "$tmp/back.sqlite" --split test --agent constant_velocity --out "$tmp/cv.csv" \
  --submission "$tmp/submission.pkl" --team-name tests >/dev/null 2>&1 || fail "evaluate --submission"
checked=$(/usr/bin/python3 "$src/tests/navsim/fixtures/submission.py" check "$tmp" "$tmp/submission.pkl") ||
  fail "Python could not read the submission: $checked"
[ "$(grep -c '^[0-9a-f]\{16\} ' <<<"$checked")" -eq "$(($(wc -l < "$tmp/cv.csv") - 1))" ] ||
  fail "the submission does not hold one trajectory per scene: $checked"
# PDMS alone: NAVSIM v1.1's layout (the navtest leaderboard's); with EPDMS, v2's.
grep -qx "layout v1.1" <<<"$checked" || fail "a PDMS submission is not in v1.1's layout: $checked"
"$sgdrive" evaluate --data "$tmp/back.sqlite" --split test --agent constant_velocity --metric epdms \
  --out "$tmp/cv2.csv" --submission "$tmp/submission2.pkl" >/dev/null 2>&1 || fail "evaluate --metric epdms --submission"
/usr/bin/python3 "$src/tests/navsim/fixtures/submission.py" check "$tmp" "$tmp/submission2.pkl" | grep -qx "layout v2" ||
  fail "an EPDMS submission is not in v2's layout"
"$sgdrive" evaluate --data "$tmp/back.sqlite" --split test --from-submission "$tmp/submission.pkl" \
  --out "$tmp/from.csv" >/dev/null 2>&1 || fail "evaluate --from-submission"
[ "$(grep -c ',True,' "$tmp/from.csv")" -eq "$(grep -c ',True,' "$tmp/cv.csv")" ] ||
  fail "the submission's scenes did not all score"

/usr/bin/python3 - "$tmp/navsim" <<'PY' || fail "Python could not read the export"
import glob, json, os, pickle, sqlite3, sys
import numpy as np
root = sys.argv[1]
index = json.load(open(os.path.join(root, 'maps', 'nuplan-maps-v1.0.json')))
assert sorted(index) == sorted(['us-nv-las-vegas-strip', 'us-pa-pittsburgh-hazelwood', 'us-ma-boston', 'sg-one-north'])
for location, entry in index.items():
    db = sqlite3.connect(os.path.join(root, 'maps', location, entry['version'], 'map.gpkg'))
    tables = {r[0] for r in db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
    for t in ['lanes_polygons', 'lane_connectors', 'baseline_paths', 'lane_groups_polygons', 'lane_group_connectors',
              'gen_lane_connectors_scaled_width_polygons', 'boundaries', 'intersections', 'stop_polygons', 'meta',
              'crosswalks', 'walkways', 'carpark_areas', 'road_segments', 'generic_drivable_areas']:
        assert t in tables, (location, t)
    assert db.execute("SELECT value FROM meta WHERE key = 'projectedCoordSystem'").fetchone()[0].startswith('EPSG:326')
    for (geom,) in db.execute('SELECT geom FROM lanes_polygons'):
        assert geom[:2] == b'GP' and geom[8] == 1, geom[:9]
logs = glob.glob(os.path.join(root, 'navsim_logs', 'test', '*.pkl'))
assert logs
for path in logs:
    frames = pickle.load(open(path, 'rb'))
    for f in frames:
        assert len(f['token']) == 16 and isinstance(f['timestamp'], int)
        assert f['ego2global_rotation'].shape == (4,) and f['ego2global_rotation'].dtype == np.float64
        assert abs(np.linalg.norm(f['ego2global_rotation']) - 1) < 1e-12
        assert f['ego2global'].shape == (4, 4) and len(f['ego_dynamic_state']) == 4
        assert f['anns']['gt_boxes'].shape == (len(f['anns']['gt_names']), 7)
        assert f['anns']['gt_names'].dtype.kind == 'U' or len(f['anns']['gt_names']) == 0
        assert f['driving_command'].shape == (4,) and f['driving_command'].sum() == 1
        assert all(isinstance(i, int) and isinstance(r, bool) for i, r in f['traffic_lights'])
        assert all(isinstance(r, str) for r in f['roadblock_ids'])
        cam = f['cams']['CAM_F0']
        assert cam['cam_intrinsic'].shape == (3, 3) and cam['sensor2lidar_rotation'].shape == (3, 3)
        assert os.path.exists(os.path.join(root, 'sensor_blobs', 'test', cam['data_path']))
        pcd = open(os.path.join(root, 'sensor_blobs', 'test', f['lidar_path']), 'rb').read()
        head, data = pcd.split(b'DATA binary\n', 1)
        n = int([l for l in head.split(b'\n') if l.startswith(b'POINTS')][0].split()[1])
        assert np.frombuffer(data, dtype='<f4').reshape(n, 6).shape[0] == n
PY
exit $status
