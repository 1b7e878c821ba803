"""Newton's drape set-up (build_model and the solver) for the demo t-shirt and trousers with Python's garbage
collector on and off, alternating, in a process holding torch, USD and Anny (as generate's does).
Run from the checkout root: .venv/bin/python benchmarks/results/cpu-2026-12-25/gc_setup.py
"""
import gc
import time

import torch  # noqa: F401  (a realistic heap)
from pxr import Usd  # noqa: F401

from tailor_warp.body import build_body
from tailor_warp.garments import build_garment
from tailor_warp.sim.drape import Cloth, DrapeSettings, _solver, build_model
from tailor_warp.sim.simcheck import garment_fabric, garment_pattern

body = build_body()
gs = [build_garment(n, body, device="cpu") for n in ("tshirt", "trousers")]
cloths = [Cloth(g.name, g.vertices, g.faces, garment_fabric(g, None), pattern=garment_pattern(g)) for g in gs]
settings = DrapeSettings(frames=60)
print("gc objects tracked:", len(gc.get_objects()))
for mode in ["on", "off"] * 4:
    if mode == "off":
        gc.disable()
    t = time.perf_counter()
    model, _ = build_model(body.vertices, body.faces, cloths, settings, "cpu")
    t1 = time.perf_counter()
    solver = _solver(model, settings, [len(c.vertices) for c in cloths])
    t2 = time.perf_counter()
    gc.enable()
    print(f"gc {mode}: build_model {t1 - t:.2f} s, solver {t2 - t1:.2f} s")
