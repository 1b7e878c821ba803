"""The strand simplification before (numpy, usd/curves.py at 7a8ecfa~1) and after (Warp) on one groom.

Run from the checkout root after `tailor generate -o out/demo`:
    git show 7a8ecfa~1:usd/curves.py > /tmp/numpy_curves.py
    .venv/bin/python benchmarks/results/cpu-2026-12-24/simplify_compare.py /tmp/numpy_curves.py out/demo/avatar.usda
The groom is read back from the avatar (each strand resampled to its grown count). Both run in this
process on the CPU, each once after a warm-up call.
"""

import importlib.util
import sys
import time

from tailor_warp.usd.curves import kept_points, tolerance_for
from tailor_warp.usd.hair import read_hair

spec = importlib.util.spec_from_file_location("numpy_curves", sys.argv[1])
numpy_curves = importlib.util.module_from_spec(spec)
spec.loader.exec_module(numpy_curves)
for groom in read_hair(sys.argv[2]).grooms:
    tolerance = tolerance_for(groom.region)
    numpy_curves.kept_points(groom.points[:8], tolerance)
    kept_points(groom.points[:8], tolerance, device="cpu")
    started = time.perf_counter()
    before = numpy_curves.kept_points(groom.points, tolerance)
    numpy_seconds = time.perf_counter() - started
    started = time.perf_counter()
    after = kept_points(groom.points, tolerance, device="cpu")
    warp_seconds = time.perf_counter() - started
    print(f"{groom.region}: {groom.points.shape[0]} strands x {groom.points.shape[1]} points, kept {before.sum()} (numpy) "
          f"{after.sum()} (Warp), strands that differ {int((before != after).any(axis=1).sum())}; numpy {numpy_seconds:.3f} s, "
          f"Warp {warp_seconds:.3f} s, {numpy_seconds / warp_seconds:.1f}x")
