"""The demo's two garments textured on one thread against one thread each (texture_garments).

Run from the checkout root:  .venv/bin/python benchmarks/results/cpu-2026-12-24/texture_threads.py [--device cuda]
Both ways in this process, after one untimed call each way; the maps must come out the same.
"""

import sys
import time

import numpy as np

from tailor_warp.body import build_body
from tailor_warp.garments import build_garment
from tailor_warp.parse import parse_prompt
from tailor_warp.pipeline import DEFAULT_PROMPT
from tailor_warp.texture.stage import spec_designs, texture_garments

device = sys.argv[sys.argv.index("--device") + 1] if "--device" in sys.argv else "cpu"
spec = parse_prompt(DEFAULT_PROMPT).spec
body = build_body(spec.body)
garments = [build_garment(g.template, body, device=device) for g in spec.garments]
designs = spec_designs(spec.garments, 0)


seconds, maps = {}, {}
for threads in (1, len(garments)):
    texture_garments(spec.garments, garments, designs=designs, device=device, threads=threads)
    started = time.perf_counter()
    maps[threads] = texture_garments(spec.garments, garments, designs=designs, device=device, threads=threads)
    seconds[threads] = time.perf_counter() - started
n = len(garments)
same = all(np.array_equal(getattr(a, k), getattr(b, k)) for a, b in zip(maps[1], maps[n]) for k in ("albedo", "normal", "roughness"))
print(f"{device}: {n} garments, one thread {seconds[1]:.3f} s, {n} threads {seconds[n]:.3f} s, {seconds[1] / seconds[n]:.2f}x; "
      f"same maps: {same}")
