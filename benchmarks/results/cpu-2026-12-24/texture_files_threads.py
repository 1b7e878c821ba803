"""Two garments' texture files (random 2048^2 maps: the worst case for the PNG and JPEG encoders) written one
after another against in two threads, with the texture stage's write_textures.

Run from the checkout root:  .venv/bin/python benchmarks/results/cpu-2026-12-24/texture_files_threads.py
"""

import tempfile
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from tailor_warp.texture.stage import write_textures

rng = np.random.default_rng(0)
maps = [{"albedo": rng.random((2048, 2048, 3), dtype=np.float32), "normal": rng.random((2048, 2048, 3), dtype=np.float32)*0.1+0.5, "roughness": rng.random((2048, 2048), dtype=np.float32)} for _ in range(2)]
with tempfile.TemporaryDirectory() as d:
    for m in maps: write_textures(d, "w", m)
    t = time.perf_counter()
    for i, m in enumerate(maps): write_textures(d, f"g{i}", m)
    a = time.perf_counter() - t
    t = time.perf_counter()
    with ThreadPoolExecutor(2) as p: list(p.map(lambda im: write_textures(d, f"h{im[0]}", im[1]), enumerate(maps)))
    b = time.perf_counter() - t
print(f"sequential {a:.3f} s, 2 threads {b:.3f} s")
