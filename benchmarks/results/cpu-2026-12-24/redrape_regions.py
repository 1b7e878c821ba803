"""Where a re-draped settled demo garment moves: its mean displacement after 150 frames (2.5 s) at each of
its labelled edges and in each quarter of its height.

Run from the checkout root after `tailor generate -o out/demo`:
    .venv/bin/python benchmarks/results/cpu-2026-12-24/redrape_regions.py
"""

import dataclasses
import glob
import os
import pickle

import numpy as np

from tailor_warp.body import build_body
from tailor_warp.parse import parse_prompt
from tailor_warp.pipeline import DEFAULT_CACHE_DIR, DEFAULT_PROMPT
from tailor_warp.sim.drape import Cloth, drape
from tailor_warp.sim.simcheck import DEFAULT_SETTINGS, garment_fabric, garment_pattern
from tailor_warp.texture.stage import texture_fabrics

entry = max(glob.glob(str(DEFAULT_CACHE_DIR / "settle" / "*" / "result.pickle")), key=os.path.getmtime)
with open(entry, "rb") as f:
    garments, _ = pickle.load(f)
spec = parse_prompt(DEFAULT_PROMPT).spec
garments = [dataclasses.replace(g, fabric=fabric) for g, fabric in zip(garments, texture_fabrics(spec.garments, 0))]
body = build_body(spec.body)
cloths = [Cloth(g.name, g.vertices, g.faces, garment_fabric(g, None), pattern=garment_pattern(g)) for g in garments]
run = drape(body.vertices, body.faces, cloths, dataclasses.replace(DEFAULT_SETTINGS, frames=150, stop_when_settled=False),
            device="cpu", progress=False)
for g, p in zip(garments, run.positions):
    moved = (p[-1] - p[0]) * 1000.0
    for label, loops in g.boundaries.items():
        at = np.concatenate(loops)
        print(f"{g.name} {label}: down {-moved[at, 1].mean():.2f} mm, in all {np.linalg.norm(moved[at], axis=1).mean():.2f} mm")
    height = g.vertices[:, 1]
    for low, high in ((0.0, 0.25), (0.25, 0.5), (0.5, 0.75), (0.75, 1.0)):
        bottom, top = np.quantile(height, [low, high])
        inside = (height >= bottom) & (height <= top)
        print(f"{g.name} height {low:g}-{high:g}: down {-moved[inside, 1].mean():.2f} mm, "
              f"sideways {np.linalg.norm(moved[inside][:, [0, 2]], axis=1).mean():.2f} mm")
