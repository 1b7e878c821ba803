"""The settle's ARAP solves, libigl's (flatten.py before cc97cb2) against tailor_warp.arap, on the demo garments.

Run from the checkout root:  IGL_NUM_THREADS=1 .venv/bin/python benchmarks/results/cpu-2026-12-24/arap_compare.py
Each panel of the t-shirt and the trousers built on the default body is flattened as the settle's first
solve does it (one pinned point, started from the template pattern, 60 sweeps), by both, in this process,
each after a warm-up call; libigl's time includes its precomputation, as ours includes the factorisation.
"""

import time

import igl
import numpy as np

from tailor_warp.arap import arap_uv
from tailor_warp.body import build_body
from tailor_warp.flatten import ARAP_ITERATIONS, vertex_of_uv
from tailor_warp.garments import build_garment


def libigl(points, faces, fixed, fixed_uv, start):
    data = igl.ARAPData()
    data.max_iter = ARAP_ITERATIONS
    igl.arap_precomputation(points, faces, 2, fixed.astype(np.int32), data)
    return igl.arap_solve(np.ascontiguousarray(fixed_uv, dtype=np.float64), data, np.ascontiguousarray(start, dtype=np.float64))


body = build_body()
for name in ("tshirt", "trousers"):
    garment = build_garment(name, body, device="cpu")
    pattern = np.asarray(garment.pattern_uv, dtype=np.float64)
    points = np.asarray(garment.vertices, dtype=np.float64)[vertex_of_uv(garment.faces, garment.uv_faces, len(pattern))]
    totals, largest = [0.0, 0.0], 0.0
    for panel in range(len(garment.panels)):
        used, local = np.unique(np.asarray(garment.uv_faces)[garment.panel_of_face == panel], return_inverse=True)
        args = (np.ascontiguousarray(points[used]), local.reshape(-1, 3).astype(np.int64), np.array([0]), pattern[used][:1], pattern[used])
        outs = []
        for k, solve in enumerate((libigl, lambda *a: arap_uv(*a, ARAP_ITERATIONS))):
            solve(*args)
            started = time.perf_counter()
            outs.append(solve(*args))
            totals[k] += time.perf_counter() - started
        largest = max(largest, float(np.abs(outs[0] - outs[1]).max()))
    print(f"{name}: {len(garment.panels)} panels, libigl {totals[0]:.3f} s, tailor_warp.arap {totals[1]:.3f} s, "
          f"{totals[0] / totals[1]:.1f}x; largest difference {largest:.2e} m")
