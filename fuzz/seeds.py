# Seed inputs for the fuzz targets, written with Python's pickle, struct and numpy only:
#   seeds.py OUT  ->  OUT/pickle/*, OUT/geopackage/*, OUT/pcd/*, OUT/scene_filter/*, OUT/blobs/*, OUT/config/*
import os, pickle, struct, sys, zlib
import numpy as np

out = sys.argv[1]
def put(kind, name, data):
    os.makedirs(os.path.join(out, kind), exist_ok=True)
    with open(os.path.join(out, kind, name), 'wb') as f:
        f.write(data)

frame = {'token': '0123456789abcdef', 'timestamp': 1620857000000000, 'roadblock_ids': ['1', '22'],
         'ego2global_translation': np.array([664000.5, 3997000.25, 0.6]), 'ego2global_rotation': [1.0, 0.0, 0.0, 0.0],
         'traffic_lights': [(10, True), (11, False)], 'driving_command': np.array([0, 1, 0, 0]),
         'anns': {'gt_boxes': np.zeros((2, 7)), 'gt_names': np.array(['vehicle', 'pedestrian']),
                  'track_tokens': np.array(['a', 'b'], dtype=object)},
         'scalars': [np.float64(1.5), np.float32(2.5), np.int64(-3), np.bool_(True)], 'none': None, 'raw': b'\x00\x01'}
for protocol in (2, 3, 4, 5):
    put('pickle', 'frame-p%d' % protocol, pickle.dumps([frame, frame], protocol=protocol))
put('pickle', 'small', pickle.dumps({'a': (1, 2.0, 'x'), 'b': [None, True, 2**40]}, protocol=4))

def gp(srs=32611, envelope=False):
    return b'GP' + bytes([0, 1 | (2 if envelope else 0)]) + struct.pack('<i', srs) + (struct.pack('<4d', 0, 1, 0, 1) if envelope else b'')
def points(pts):
    return struct.pack('<I', len(pts)) + b''.join(struct.pack('<2d', *p) for p in pts)
ring = [(0.0, 0.0), (4.0, 0.0), (4.0, 3.0), (0.0, 0.0)]
put('geopackage', 'polygon', gp() + b'\x01' + struct.pack('<II', 3, 1) + points(ring))
put('geopackage', 'line', gp(envelope=True) + b'\x01' + struct.pack('<I', 2) + points(ring[:3]))
put('geopackage', 'multipolygon', gp() + b'\x01' + struct.pack('<II', 6, 2) +
    (b'\x01' + struct.pack('<II', 3, 1) + points(ring)) * 2)
put('geopackage', 'point_z', gp() + b'\x00' + struct.pack('>I', 1001) + struct.pack('>3d', 1, 2, 3))

def pcd(fields, types, sizes, rows):
    header = ('VERSION 0.7\nFIELDS %s\nSIZE %s\nTYPE %s\nCOUNT %s\nWIDTH %d\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\n'
              'POINTS %d\nDATA binary\n') % (' '.join(fields), ' '.join(map(str, sizes)), ' '.join(types),
                                            ' '.join('1' * len(fields)), len(rows), len(rows))
    fmt = '<' + ''.join({('F', 4): 'f', ('F', 8): 'd', ('U', 1): 'B', ('I', 2): 'h', ('U', 4): 'I'}[(t, s)]
                        for t, s in zip(types, sizes))
    return header.encode() + b''.join(struct.pack(fmt, *r) for r in rows)
put('pcd', 'merged', pcd(['x', 'y', 'z', 'intensity', 'ring', 'lidar_info'], 'FFFFFF', [4] * 6,
                         [(1, 2, 3, 4, 5, 6), (-1, 0.5, 2, 100, 31, 0)]))
put('pcd', 'mixed', pcd(['x', 'y', 'z', 'ring', 't'], 'FFFUI', [4, 4, 8, 1, 2], [(1, 2, 3, 7, -2)]))

put('scene_filter', 'navtest', b"""_target_: navsim.common.dataclasses.SceneFilter
_convert_: 'all'
num_history_frames: 4
num_future_frames: 10
frame_interval: 1  # every frame
has_route: true
max_scenes: null
log_names:
  - '2021.06.03.12.02.06_veh-35_01100_01227'
  - "2021.09.09.17.18.51_veh-48_01462_01552"
tokens: ['5798a6e25f2553e4', 'it''s']
""")

# Blob envelopes (scene/serialize.h): tag, version u16, payload, CRC-32; the first byte picks the
# decoder (blobs_fuzz.cpp), whose target recomputes the CRC.
def envelope(selector, tag, version, payload):
    body = tag + struct.pack('<H', version) + payload
    return bytes([selector]) + body + struct.pack('<I', zlib.crc32(body))
put('blobs', 'frame', envelope(0, b'SGFR', 1, bytes(64)))
put('blobs', 'map', envelope(1, b'SGMP', 1, bytes(64)))
put('blobs', 'calibration', envelope(2, b'SGCC', 2, struct.pack('<ii', 96, 54) + bytes(8 * 20) + struct.pack('<I', 0)))
put('blobs', 'lidar_calibration', envelope(3, b'SGLC', 1, bytes(8 * 12)))
put('blobs', 'lidar_points', envelope(4, b'SGLP', 1, struct.pack('<I', 2) + bytes(24)))

put('config', 'train', b'{"steps": 20, "batch_size": 8, "lr": 1e-3, "frozen": ["vision."], "schedule": "cosine"}')
put('config', 'nested', b'{"a": {"b": [1, 2.5, "x", null, true]}, "c": -1, "d": 18446744073709551615, "e": 1e300}')
