#!/usr/bin/env python3
"""Draws docs/architecture.svg, the pipeline of docs/architecture.md (Python's standard library only).

    python3 docs/architecture.py            # rewrites docs/architecture.svg

Each box is a library under src/ (one static library per folder, CMakeLists.txt); an arrow runs
from a library to one that builds on its output. Grey boxes are torch-free, orange ones link
libtorch.
"""
from pathlib import Path

W, H = 1290, 600
BOX_W, BOX_H = 150, 64

# name: (x, y, torch, lines under the name)
BOXES = {
    "simworld/":    (40, 60, False, ["synthetic towns,", "traffic, sensors"]),
    "navsim/":   (40, 200, False, ["OpenScene / nuPlan", "import, export"]),
    "scene/":    (250, 130, False, ["Map, Log, Frame,", "Scene; data set file"]),
    "features/": (460, 60, False, ["model inputs and", "training targets"]),
    "text/":     (460, 200, False, ["Qwen2 tokenizer,", "chat template"]),
    "model/":    (670, 60, True, ["vlm/ world_model/ planner/", "InternVL3, SGDrive"]),
    "train/":    (880, 60, True, ["stages 1-3, caches,", "inference, c10d"]),
    "learned_agents/": (1100, 130, True, ["ego MLP, SGDrive,", "its text answer"]),
    "metrics/":  (460, 340, False, ["metric cache, LQR,", "PDMS, EPDMS"]),
    "agents/":   (670, 340, False, ["human, const. vel.,", "PDM-Closed, files"]),
    "report/":   (670, 200, False, ["bird's-eye figures,", "plots, tables"]),
    "evaluation/": (880, 200, False, ["the benchmark loop,", "CSVs, submissions"]),
    "pipeline/": (880, 340, False, ["the demo: stages,", "ablations, report"]),
    "cli/":      (670, 470, False, ["the sgdrive command,", "one file a subcommand"]),
    "geometry/": (40, 340, False, ["SE2, polylines,", "boxes, GEOS"]),
}

ARROWS = [
    ("simworld/", "scene/"), ("navsim/", "scene/"), ("scene/", "features/"), ("text/", "features/"),
    ("features/", "model/"), ("model/", "train/"), ("scene/", "metrics/"), ("metrics/", "agents/"),
    ("navsim/", "agents/"), ("agents/", "train/"), ("train/", "learned_agents/"), ("learned_agents/", "evaluation/"),
    ("agents/", "evaluation/"),
    ("evaluation/", "cli/"), ("pipeline/", "cli/"), ("evaluation/", "pipeline/"),
    ("report/", "pipeline/"), ("geometry/", "scene/"), ("features/", "report/"),
]


def centre(name):
    x, y, _, _ = BOXES[name]
    return x + BOX_W / 2, y + BOX_H / 2


def edge_point(name, towards):
    """Where the line from the box's centre to `towards` leaves the box."""
    cx, cy = centre(name)
    dx, dy = towards[0] - cx, towards[1] - cy
    scale = min(BOX_W / 2 / abs(dx) if dx else float("inf"), BOX_H / 2 / abs(dy) if dy else float("inf"))
    return cx + dx * scale, cy + dy * scale


def svg():
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}" '
           'font-family="DejaVu Sans, sans-serif">',
           '<defs><marker id="arrow" viewBox="0 0 10 10" refX="10" refY="5" markerWidth="8" markerHeight="8" '
           'orient="auto-start-reverse"><path d="M 0 0 L 10 5 L 0 10 z" fill="#555"/></marker></defs>',
           f'<rect width="{W}" height="{H}" fill="white"/>',
           '<text x="40" y="30" font-size="18" font-weight="bold">sgdrive: libraries and data flow</text>']
    for a, b in ARROWS:
        x1, y1 = edge_point(a, centre(b))
        x2, y2 = edge_point(b, centre(a))
        out.append(f'<line x1="{x1:.1f}" y1="{y1:.1f}" x2="{x2:.1f}" y2="{y2:.1f}" stroke="#555" '
                   'stroke-width="1.6" marker-end="url(#arrow)"/>')
    for name, (x, y, torch, lines) in BOXES.items():
        fill, stroke = ("#fde3c8", "#d07a1e") if torch else ("#eceff1", "#78909c")
        out.append(f'<rect x="{x}" y="{y}" width="{BOX_W}" height="{BOX_H}" rx="8" fill="{fill}" '
                   f'stroke="{stroke}" stroke-width="1.5"/>')
        out.append(f'<text x="{x + BOX_W / 2}" y="{y + 20}" font-size="15" font-weight="bold" '
                   f'text-anchor="middle">{name}</text>')
        for i, line in enumerate(lines):
            out.append(f'<text x="{x + BOX_W / 2}" y="{y + 38 + 14 * i}" font-size="11" '
                       f'text-anchor="middle" fill="#333">{line}</text>')
    legend_y = H - 40
    out.append(f'<rect x="40" y="{legend_y}" width="18" height="14" fill="#eceff1" stroke="#78909c"/>')
    out.append(f'<text x="64" y="{legend_y + 12}" font-size="12">torch-free</text>')
    out.append(f'<rect x="160" y="{legend_y}" width="18" height="14" fill="#fde3c8" stroke="#d07a1e"/>')
    out.append(f'<text x="184" y="{legend_y + 12}" font-size="12">links libtorch</text>')
    out.append(f'<text x="300" y="{legend_y + 12}" font-size="12" fill="#333">common/ (errors, configs, '
               'RNG, parallel loops, progress, atomic files, the job\'s ranks) sits under all of them</text>')
    out.append("</svg>")
    return "\n".join(out) + "\n"


if __name__ == "__main__":
    Path(__file__).with_name("architecture.svg").write_text(svg())
