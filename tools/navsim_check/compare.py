#!/usr/bin/env python3
"""sgdrive's scorer pieces against NAVSIM's own Python, on random cases (tools/navsim_check/README.md).

Calls NAVSIM's unmodified functions — the LQR profile fit (batch_lqr_utils), PDM-Closed's Dijkstra,
PDMPath with parallel_discrete_path, and the route correction (route_utils) — and the navsim_check
driver on the same inputs, and prints the largest deviation or the number of mismatches of each.

  python3 compare.py --driver build/navsim_check --navsim NAVSIM_SRC --nuplan NUPLAN_DEVKIT_SRC

Needs numpy, scipy and shapely (Debian: python3-numpy python3-scipy python3-shapely). NAVSIM wants
Shapely 2; with Shapely 1.8 the few Shapely-2 names these functions touch are shimmed below.
"""
import argparse
import json
import math
import random
import subprocess
import sys
import types

import numpy as np

parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
parser.add_argument("--driver", required=True, help="the navsim_check executable")
parser.add_argument("--navsim", required=True, help="a NAVSIM checkout (the folder holding navsim/)")
parser.add_argument("--nuplan", required=True, help="a nuplan-devkit checkout (the folder holding nuplan/)")
parser.add_argument("--seed", type=int, default=1)
args = parser.parse_args()
sys.path[:0] = [args.navsim, args.nuplan]

import shapely.geometry  # noqa: E402

if "geopandas" not in sys.modules:  # nuplan's map datatypes import it; nothing here uses it
    sys.modules["geopandas"] = types.ModuleType("geopandas")
    sys.modules["geopandas"].GeoDataFrame = object
try:
    import shapely.creation  # noqa: F401
except ImportError:  # Shapely 1.8
    shim = types.ModuleType("shapely.creation")
    shim.linestrings = lambda coords: shapely.geometry.LineString(coords)
    sys.modules["shapely.creation"] = shim

from nuplan.common.actor_state.state_representation import StateSE2  # noqa: E402
from nuplan.common.maps.maps_datatypes import SemanticMapLayer  # noqa: E402
from navsim.planning.simulation.planner.pdm_planner.simulation.batch_lqr_utils import (  # noqa: E402
    get_velocity_curvature_profiles_with_derivatives_from_poses as fit_profiles,
)
from navsim.planning.simulation.planner.pdm_planner.utils.graph_search.dijkstra import Dijkstra  # noqa: E402
from navsim.planning.simulation.planner.pdm_planner.utils.pdm_geometry_utils import (  # noqa: E402
    parallel_discrete_path,
)
from navsim.planning.simulation.planner.pdm_planner.utils.pdm_path import PDMPath  # noqa: E402
import navsim.planning.simulation.planner.pdm_planner.utils.route_utils as route_utils  # noqa: E402

rng = random.Random(args.seed)


def driver(*mode, text):
    out = subprocess.run([args.driver, *mode], input=text, capture_output=True, text=True, check=True)
    return out.stdout


def nuplan_headings(points):
    d = np.diff(np.array(points).T)
    d = np.append(d, d[:, -1].reshape(2, 1), axis=1)
    return np.arctan2(d[1], d[0])


def check_lqr(cases=200):
    worst_v = worst_k = 0.0
    for _ in range(cases):
        x, y, h = rng.uniform(-1e5, 1e5), rng.uniform(-1e5, 1e5), rng.uniform(-3, 3)
        v, yaw, acc = rng.uniform(0, 15), rng.uniform(-0.3, 0.3), rng.uniform(-3, 3)
        poses = []
        for _ in range(41):
            poses.append((x, y, h))
            x, y = x + 0.1 * v * math.cos(h), y + 0.1 * v * math.sin(h)
            h = (h + 0.1 * yaw + math.pi) % (2 * math.pi) - math.pi
            v, yaw = max(0.0, v + 0.1 * acc + rng.gauss(0, 0.05)), yaw + rng.gauss(0, 0.05)
        velocity, _, curvature, _ = fit_profiles(0.1, np.array([poses]), 1e-4, 1e-2)
        out = driver("lqr", text="\n".join(f"{a!r} {b!r} {c!r}" for a, b, c in poses)).split("\n")
        worst_v = max(worst_v, np.abs(np.array(out[0].split(), float) - velocity[0]).max())
        worst_k = max(worst_k, np.abs(np.array(out[1].split(), float) - curvature[0]).max())
    print(f"LQR profile fit, {cases} random references: max |dv| {worst_v:.2g} m/s, max |dkappa| {worst_k:.2g} 1/m")


class GraphLane:
    def __init__(self, id, block, length):
        self.id, self.block, self.length, self.outgoing_edges = str(id), str(block), length, []

    def get_roadblock_id(self):
        return self.block

    @property
    def baseline_path(self):
        return self


def check_dijkstra(cases=500):
    mismatches = 0
    for _ in range(cases):
        lanes, spec, next_id = {}, [], 1000
        blocks = rng.randint(3, 8)
        by_block = {}
        for b in range(blocks):
            for _ in range(rng.randint(1, 3)):
                next_id += 1
                lane = GraphLane(next_id, 2 * b + 1, rng.choice([rng.uniform(5, 60), 10.0, 20.0]))
                lanes[next_id] = lane
                by_block.setdefault(2 * b + 1, []).append(lane)
                spec.append(f"lane {next_id} {2 * b + 1} {lane.length!r}")
        connectors = set()
        for b in range(blocks - 1):
            for a in by_block[2 * b + 1]:
                for t in by_block[2 * b + 3]:
                    if rng.random() < 0.6:
                        next_id += 1
                        c = GraphLane(next_id, 2 * b + 2, rng.choice([rng.uniform(3, 30), 10.0]))
                        c.outgoing_edges = [t]
                        a.outgoing_edges.append(c)
                        lanes[next_id] = c
                        connectors.add(c.id)
                        spec.append(f"conn {next_id} {2 * b + 2} {a.id} {t.id} {c.length!r}")
        candidates = [lane for lane in lanes.values() if rng.random() < 0.9]
        spec += [f"cand {lane.id} {int(lane.id in connectors)}" for lane in candidates]
        start, target = rng.choice(by_block[1]), 2 * rng.randrange(blocks) + 1
        spec += [f"start {start.id} 0", f"target {target} 0"]
        path, _ = Dijkstra(start, [lane.id for lane in candidates]).search(types.SimpleNamespace(id=str(target)))
        mismatches += " ".join(p.id for p in path) != driver("dijkstra", text="\n".join(spec)).strip()
    print(f"Dijkstra, {cases} random lane graphs: {mismatches} mismatches")


def check_path(cases=300):
    worst, substring_mismatches = 0.0, 0
    for _ in range(cases):
        states, x, y, h = [], rng.uniform(-1e4, 1e4), rng.uniform(-1e4, 1e4), rng.uniform(-3.1, 3.1)
        for _ in range(rng.randint(1, 4)):  # lanes, their joint vertices kept twice
            points = [(x, y)]
            for _ in range(rng.randint(2, 12)):
                h += rng.gauss(0, 0.2)
                step = rng.uniform(0.5, 5)
                x, y = x + step * math.cos(h), y + step * math.sin(h)
                points.append((x, y))
            states += [StateSE2(a, b, c) for (a, b), c in zip(points, nuplan_headings(points))]
        offset = rng.choice([0.0, -1.0, 1.0])
        path = PDMPath(states if offset == 0 else parallel_discrete_path(states, offset))
        queries = [rng.uniform(-1, path.length + 1) for _ in range(20)] + [path.length, 0.0]
        expected = path.interpolate(queries, as_array=True)
        s0 = rng.uniform(0, path.length)
        s1 = s0 + rng.uniform(0, 30)
        expected_substring = np.array(path.substring(s0, s1).coords)
        text = f"{len(states)}\n" + "\n".join(f"{s.x!r} {s.y!r} {s.heading!r}" for s in states)
        text += f"\n{offset!r}\n{len(queries)}\n" + "\n".join(map(repr, queries)) + f"\n{s0!r} {s1!r}\n"
        out = driver("path", text=text).strip().split("\n")
        got = np.array([line.split() for line in out[:-1]], float)
        dh = np.abs(np.arctan2(np.sin(got[:, 2] - expected[:, 2]), np.cos(got[:, 2] - expected[:, 2])))
        worst = max(worst, np.abs(got[:, :2] - expected[:, :2]).max(), dh.max())
        got_substring = np.array(out[-1].split(), float).reshape(-1, 2)
        substring_mismatches += (got_substring.shape != expected_substring.shape
                                 or np.abs(got_substring - expected_substring).max() > 1e-9)
    print(f"PDMPath (interpolate, parallel copies, substring), {cases} random paths: max deviation "
          f"{worst:.2g}, {substring_mismatches} substring mismatches")


# --- route correction on generated towns: nuPlan map objects mocked over the town's JSON ---------

class STRtree:  # Shapely 2's STRtree as route_utils uses it: envelope query -> indices
    def __init__(self, geometries):
        self.geometries = np.array(geometries, dtype=object)

    def query(self, geometry):
        return np.array([i for i, g in enumerate(self.geometries) if g.envelope.intersects(geometry.envelope)], int)


class OccupancyMap:
    def __init__(self, geometries, ids):
        self.geometries, self.ids = list(geometries), list(ids)

    def _build_strtree(self):
        return STRtree(self.geometries), {id: i for i, id in enumerate(self.ids)}

    def insert(self, id, geometry):
        self.ids.append(id)
        self.geometries.append(geometry)


route_utils.STRTreeOccupancyMapFactory = types.SimpleNamespace(get_from_geometry=OccupancyMap)


class MapLane:
    def __init__(self, id, points):
        self.id = str(id)
        self.discrete_path = [StateSE2(x, y, h) for (x, y), h in zip(points, nuplan_headings(points))]

    @property
    def baseline_path(self):
        return self


class Block:
    def __init__(self, record, api):
        self.id, self.record, self.api = str(record["id"]), record, api
        ring = record["polygon"]
        self.polygon = shapely.geometry.Polygon(ring) if len(ring) >= 3 else shapely.geometry.Polygon()

    @property
    def interior_edges(self):
        return [self.api.lanes[str(i)] for i in self.record["lanes"]]


class NuPlanRoadBlock(Block):
    @property
    def incoming_edges(self):
        return [self.api.connectors[str(i)] for i in self.record["pred"]]

    @property
    def outgoing_edges(self):
        return [self.api.connectors[str(i)] for i in self.record["succ"]]


class NuPlanRoadBlockConnector(Block):  # route_utils tells the layers apart by the class name
    @property
    def incoming_edges(self):
        return [self.api.roadblocks[str(self.record["from"])]]

    @property
    def outgoing_edges(self):
        return [self.api.roadblocks[str(self.record["to"])]]


class MapApi:
    def __init__(self, town):
        self.lanes = {str(lane["id"]): MapLane(lane["id"], lane["baseline"]) for lane in town["lanes"]}
        self.roadblocks = {str(r["id"]): NuPlanRoadBlock(r, self) for r in town["roadblocks"]}
        self.connectors = {str(r["id"]): NuPlanRoadBlockConnector(r, self) for r in town["connectors"]}

    def layer(self, layer):
        return self.roadblocks if layer == SemanticMapLayer.ROADBLOCK else self.connectors

    def get_proximal_map_objects(self, point, radius, layers):
        patch = shapely.geometry.box(point.x - radius, point.y - radius, point.x + radius, point.y + radius)
        return {layer: [o for o in self.layer(layer).values() if o.polygon.intersects(patch)] for layer in layers}

    def get_distance_to_nearest_map_object(self, point, layer):
        objects = list(self.layer(layer).values())
        distances = [o.polygon.distance(shapely.geometry.Point(point.x, point.y)) for o in objects]
        nearest = int(np.argmin(distances))
        return objects[nearest].id, distances[nearest]

    def get_map_object(self, id, layer):
        return self.layer(layer).get(str(id))

    def _get_roadblock(self, id):
        return self.roadblocks.get(str(id))

    def _get_roadblock_connector(self, id):
        return self.connectors.get(str(id))


def check_route_correction(towns=5, cases=300):
    total = changed = mismatches = 0
    for seed in range(1, towns + 1):
        api = MapApi(json.loads(driver("town-dump", str(seed), text="")))
        block = lambda id: api.roadblocks.get(str(id)) or api.connectors.get(str(id))  # noqa: E731
        lines, expected = [], []
        for _ in range(cases):
            route = [rng.choice(list(api.roadblocks.values()))]  # a random drive, loops allowed
            for _ in range(rng.randint(2, 40)):
                if not route[-1].outgoing_edges:
                    break
                route.append(rng.choice(route[-1].outgoing_edges))
            where = rng.random()  # the ego: on the route's start, a few blocks before it, or anywhere
            if where < 0.35:
                ego_block = route[min(len(route) - 1, rng.randint(0, 2))]
            elif where < 0.7:
                ego_block = route[0]
                for _ in range(rng.randint(1, 4)):
                    if ego_block.incoming_edges:
                        ego_block = rng.choice(ego_block.incoming_edges)
            else:
                ego_block = rng.choice(list(api.roadblocks.values()) + list(api.connectors.values()))
            vertex = rng.choice(rng.choice(ego_block.interior_edges).discrete_path)
            x, y = vertex.x + rng.gauss(0, 0.8), vertex.y + rng.gauss(0, 0.8)
            h = vertex.heading + rng.gauss(0, 0.3) + (math.pi if rng.random() < 0.1 else 0)
            ids = [b.id for b in route]
            if rng.random() < 0.3 and len(ids) > 4:
                del ids[rng.randint(1, len(ids) - 2)]  # a missing link
            if rng.random() < 0.1:
                ids += ids[:3]  # repeated ids
            route_dict = {}
            for id in dict.fromkeys(ids):
                route_dict[block(id).id] = block(id)
            corrected = route_utils.route_roadblock_correction(StateSE2(x, y, h), api, route_dict)
            lines.append(f"{x!r} {y!r} {h!r} " + " ".join(ids))
            expected.append((" ".join(corrected), " ".join(route_dict)))
        out = driver("town-correct", str(seed), text="\n".join(lines) + "\n").split("\n")
        for (corrected, original), got in zip(expected, out):
            total += 1
            changed += corrected != original
            mismatches += corrected != got.strip()
    print(f"route correction, {total} routes on {towns} generated towns ({changed} changed by the correction): "
          f"{mismatches} mismatches")


check_lqr()
check_dijkstra()
check_path()
check_route_correction()
