"""Why a delivered (settled) garment moves when draped again: simcheck's re-drape of the demo's settled
garments with one setting changed at a time, and one 4 s re-drape.

Run from the checkout root after `tailor generate -o out/demo` (its settle entry is the newest in the
stage cache):  .venv/bin/python benchmarks/results/cpu-2026-12-24/redrape_drift.py base,mu2,kd,ke,noself,weightless,gap1,gap10,long,regions
Each variant drapes the t-shirt and the trousers together as simcheck does (55 frames: the ramp, 30 at
full gravity, the static run and its verification) and prints the mean vertex displacement from the
first frame, and the mean vertical one; `long` runs 240 frames and prints the displacement and the mean
step per frame along the way; `regions` runs 150 frames and prints how far each labelled edge and each
quarter of the garment's height went down.
"""

import dataclasses
import glob
import os
import pickle
import sys
import time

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
cloth_garment = {g.name: g for g in garments}
VARIANTS = {  # name: (drape settings, fabric changes)
    "base": (DEFAULT_SETTINGS, {}),
    "mu2": (DEFAULT_SETTINGS, {"friction": 0.9}),  # cotton on skin 0.45, doubled
    "kd": (dataclasses.replace(DEFAULT_SETTINGS, contact_kd=1.0), {}),  # body contact damping x100
    "ke": (dataclasses.replace(DEFAULT_SETTINGS, contact_ke=1e5), {}),  # body contact stiffness x10
    "noself": (dataclasses.replace(DEFAULT_SETTINGS, self_contact=False), {}),
    "weightless": (DEFAULT_SETTINGS, {"density": 1e-6}),  # gravity has nothing to pull
    "gap1": (dataclasses.replace(DEFAULT_SETTINGS, contact_gap=0.001), {}),  # body contact reach 5 -> 1 mm beyond the radius
    "gap10": (dataclasses.replace(DEFAULT_SETTINGS, contact_gap=0.01), {}),  # 5 -> 10 mm
    "long": (dataclasses.replace(DEFAULT_SETTINGS, frames=240, stop_when_settled=False), {}),
    "regions": (dataclasses.replace(DEFAULT_SETTINGS, frames=150, stop_when_settled=False), {}),
}
for name in sys.argv[1].split(","):
    settings, change = VARIANTS[name]
    cloths = [Cloth(g.name, g.vertices, g.faces, dataclasses.replace(garment_fabric(g, None), **change), pattern=garment_pattern(g))
              for g in garments]
    started = time.perf_counter()
    run = drape(body.vertices, body.faces, cloths, settings, device="cpu", progress=False)
    rows = []
    for cloth, p in zip(cloths, run.positions):
        moved = np.linalg.norm(p - p[0], axis=2).mean(axis=1) * 1000.0
        if name == "regions":  # where it moved: at each labelled edge and in each quarter of its height
            moved_by = (p[-1] - p[0]) * 1000.0
            for label, loops in cloth_garment[cloth.name].boundaries.items():
                at = np.concatenate(loops)
                rows.append(f"{cloth.name} {label} down {-moved_by[at, 1].mean():.2f} mm")
            height = p[0][:, 1]
            for low, high in ((0.0, 0.25), (0.25, 0.5), (0.5, 0.75), (0.75, 1.0)):
                bottom, top = np.quantile(height, [low, high])
                inside = (height >= bottom) & (height <= top)
                rows.append(f"{cloth.name} height {low:g}-{high:g} down {-moved_by[inside, 1].mean():.2f} mm, "
                            f"sideways {np.linalg.norm(moved_by[inside][:, [0, 2]], axis=1).mean():.2f} mm")
        elif name == "long":
            step = np.linalg.norm(np.diff(p, axis=0), axis=2).mean(axis=1) * 1000.0
            marks = (20, 40, 60, 90, 120, 160, 200, 240)
            rows.append(f"{cloth.name}: moved [mm] " + " ".join(f"{f}:{moved[f]:.2f}" for f in marks)
                        + "; step [mm/frame] " + " ".join(f"{f}:{step[f - 1]:.4f}" for f in marks))
        else:
            rows.append(f"{cloth.name}: moved {moved[-1]:.2f} mm (frame 20: {moved[20]:.2f}, 40: {moved[40]:.2f}), "
                        f"vertically {(p[-1] - p[0])[:, 1].mean() * 1000.0:+.2f} mm")
    print(f"{name} ({run.frames} frames, {time.perf_counter() - started:.0f} s): " + "; ".join(rows), flush=True)
