"""Compares two sgdrive training runs (the distributed CLI test's helper; Debian's python3-numpy).

  compare_runs.py RUN_A RUN_B LOSS_TOLERANCE WEIGHT_TOLERANCE [OUTLIER_FRACTION]

Every logged figure of A's log.jsonl (losses, terms, grad_norm, lr) equals B's at the same step to
LOSS_TOLERANCE (relative to max(1, |value|)), and the weights of the latest checkpoints
(model.safetensors) agree: at most OUTLIER_FRACTION of them (default 1e-4) differ by more than
1e-5, none by more than WEIGHT_TOLERANCE. (AdamW moves an element by about lr per step whatever
the size of its gradient, so an element whose gradient is near eps, and differs by rounding, can
move by up to lr · steps: such elements are expected, the more so after gradient clipping.)
Prints the largest differences; exits 1 on a mismatch.
"""
import json
import struct
import sys
from pathlib import Path

import numpy as np

DTYPES = {"F32": np.float32, "F64": np.float64, "I64": np.int64, "BF16": np.uint16, "F16": np.float16}


# Log columns that are not the run's results: timings and the distributed run's own traffic.
SKIPPED = {"step", "seconds", "allreduce_seconds", "allreduce_bytes", "broadcast_seconds", "broadcast_bytes"}


def read_safetensors(path):
    data = Path(path).read_bytes()
    (n,) = struct.unpack("<Q", data[:8])
    header = json.loads(data[8:8 + n])
    out = {}
    for name, info in header.items():
        if name == "__metadata__":
            continue
        begin, end = info["data_offsets"]
        out[name] = np.frombuffer(data[8 + n + begin:8 + n + end], dtype=DTYPES[info["dtype"]]).astype(np.float64)
    return out


def losses(run):
    rows = [json.loads(line) for line in (Path(run) / "log.jsonl").read_text().splitlines() if line.strip()]
    return {row["step"]: row for row in rows if "loss" in row}


def latest_model(run):
    return read_safetensors(Path(run) / (Path(run) / "latest").read_text().strip() / "model.safetensors")


def main(a, b, loss_tolerance, weight_tolerance, outlier_fraction="1e-4"):
    loss_tolerance, weight_tolerance, outlier_fraction = float(loss_tolerance), float(weight_tolerance), float(outlier_fraction)
    worst = 0.0
    la, lb = losses(a), losses(b)
    if sorted(la) != sorted(lb):
        sys.exit(f"logged steps differ: {sorted(la)} vs {sorted(lb)}")
    for step in la:
        for key, value in la[step].items():
            if key not in SKIPPED and isinstance(value, (int, float)):
                worst = max(worst, abs(value - lb[step][key]) / max(1.0, abs(value)))
    ma, mb = latest_model(a), latest_model(b)
    if sorted(ma) != sorted(mb):
        sys.exit("the checkpoints hold different tensors")
    diffs = np.concatenate([np.abs(ma[k] - mb[k]) for k in ma])
    weights, outliers = float(diffs.max(initial=0.0)), float(np.mean(diffs > 1e-5)) if diffs.size else 0.0
    print(f"largest loss difference {worst:.3g} (tolerance {loss_tolerance:g}); largest weight difference "
          f"{weights:.3g} (tolerance {weight_tolerance:g}), {outliers:.2g} of {diffs.size} weights beyond 1e-5")
    if worst > loss_tolerance or weights > weight_tolerance or outliers > outlier_fraction:
        sys.exit(1)


if __name__ == "__main__":
    main(*sys.argv[1:])
