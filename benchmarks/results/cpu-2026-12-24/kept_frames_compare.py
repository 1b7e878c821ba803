"""The drape layer's kept frames before (usd/drape.py at dcbab02~1) and after, on the same drapes.

Run from the checkout root after a few `tailor generate` runs (their simcheck drapes are read from the
stage cache):
    git show dcbab02~1:usd/drape.py > /tmp/old_drape.py
    .venv/bin/python benchmarks/results/cpu-2026-12-24/kept_frames_compare.py /tmp/old_drape.py
The newest five simcheck entries (two garments each) and falls of three speeds; both in this process.
"""

import glob
import importlib.util
import os
import pickle
import sys
import time

import numpy as np

from tailor_warp.pipeline import DEFAULT_CACHE_DIR
from tailor_warp.usd.drape import kept_frames

spec = importlib.util.spec_from_file_location("old_drape", sys.argv[1])
old = importlib.util.module_from_spec(spec)
spec.loader.exec_module(old)
cases = []
for entry in sorted(glob.glob(str(DEFAULT_CACHE_DIR / "simcheck" / "*" / "result.pickle")), key=os.path.getmtime)[-5:]:
    with open(entry, "rb") as f:
        sim = pickle.load(f)
    cases += [(name, np.asarray(p, np.float32).astype(np.float64)) for name, p in sim.positions.items()]
rest = np.random.default_rng(1).random((5000, 3))
for scale in (0.05, 0.2, 0.5):
    t = np.arange(60)[:, None, None] / 60.0 * scale
    cases.append((f"fall over {scale} s", rest + np.array([0.0, -0.5 * 9.81, 0.0]) * t**2 + 0.002 * np.sin(40 * t + 3 * rest)))
before = after = 0.0
for name, frames in cases:
    started = time.perf_counter()
    a = old.kept_frames(frames)
    before += time.perf_counter() - started
    started = time.perf_counter()
    b = kept_frames(frames)
    after += time.perf_counter() - started
    print(f"{name} {frames.shape}: {len(a)} frames kept before, {len(b)} after, the same: {np.array_equal(a, b)}")
print(f"before {before:.3f} s, after {after:.3f} s, {before / after:.1f}x")
