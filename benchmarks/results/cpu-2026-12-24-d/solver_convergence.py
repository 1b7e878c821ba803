"""Does Style3D's global solve converge in a drape? Two experiments on a settled demo garment.

1. Free fall: the garment alone, the body 100 m away, no air damping, no ramp, 40 frames. A
   converged solve lets it fall as Style3D's integrator does (Newton's Jacobi PCG at 600
   iterations is the reference); the drape's 10 iterations, with and without the coarse correction.
2. Re-drape: the garment alone on the body for 120 frames from its settled shape, as simcheck drapes
   it but without the stop rule: how far it moves, and its mean step per frame at the end, for
   Newton's Jacobi PCG at 10, 40 and 100 iterations and for the coarse correction at 10.

Run from the checkout root with a settle entry of the stage cache (the demo's):
  .venv/bin/python benchmarks/results/cpu-2026-12-24-d/solver_convergence.py SETTLE_ENTRY/result.pickle [GARMENT]
"""

import dataclasses
import pickle
import sys
import time

import numpy as np

from tailor_warp.body import build_body
from tailor_warp.parse import parse_prompt
from tailor_warp.pipeline import DEFAULT_PROMPT
from tailor_warp.sim.drape import Cloth, drape
from tailor_warp.sim.simcheck import DEFAULT_SETTINGS, garment_fabric, garment_pattern

with open(sys.argv[1], "rb") as f:
    garments, _ = pickle.load(f)
name = sys.argv[2] if len(sys.argv) > 2 else "trousers"
garment = next(g for g in garments if g.name == name)
body = build_body(parse_prompt(DEFAULT_PROMPT).spec.body)
cloth = Cloth(garment.name, garment.vertices, garment.faces, garment_fabric(garment, None), pattern=garment_pattern(garment))
SOLVES = {"jacobi 10": {"coarse_correction": False}, "jacobi 40": {"coarse_correction": False, "linear_iterations": 40},
          "jacobi 100": {"coarse_correction": False, "linear_iterations": 100}, "coarse 10": {"coarse_correction": True}}

fall_settings = dataclasses.replace(DEFAULT_SETTINGS, frames=40, stop_when_settled=False, air_damping=0.0,
                                    gravity_ramp_frames=0, self_contact=False)
falls = {}
for label, change in {"jacobi 600": {"coarse_correction": False, "linear_iterations": 600}, **SOLVES}.items():
    started = time.perf_counter()
    run = drape(body.vertices + np.array([0.0, 100.0, 0.0]), body.faces, [cloth], dataclasses.replace(fall_settings, **change),
                device="cpu", progress=False)
    y = run.positions[0][:, :, 1].mean(axis=1)
    falls[label] = y[0] - y[-1]
    print(f"free fall, {label}: {falls[label] * 1000:.1f} mm in 40 frames, {falls[label] / falls['jacobi 600']:.4f} of the "
          f"converged fall ({time.perf_counter() - started:.1f} s)", flush=True)

redrape = dataclasses.replace(DEFAULT_SETTINGS, frames=120, stop_when_settled=False)
for label, change in SOLVES.items():
    started = time.perf_counter()
    run = drape(body.vertices, body.faces, [cloth], dataclasses.replace(redrape, **change), device="cpu", progress=False)
    p = run.positions[0]
    moved = np.linalg.norm(p - p[0], axis=2).mean(axis=1) * 1000.0
    step = np.linalg.norm(np.diff(p, axis=0), axis=2).mean(axis=1) * 1000.0
    print(f"re-drape, {label}: moved {moved[55]:.2f} mm by frame 55, {moved[-1]:.2f} mm by 120 (vertically "
          f"{(p[-1] - p[0])[:, 1].mean() * 1000.0:+.2f}); mean step {step[-10:].mean():.4f} mm/frame over the last 10 "
          f"({time.perf_counter() - started:.0f} s)", flush=True)
