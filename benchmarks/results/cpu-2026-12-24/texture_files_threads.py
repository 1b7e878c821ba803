"""Two garments' texture files written one after another against in two threads (the texture stage's
write_textures), from random 2048^2 maps: the worst case for the PNG and JPEG encoders.

Run from the checkout root:  .venv/bin/python benchmarks/results/cpu-2026-12-24/texture_files_threads.py
Both ways in this process, after one untimed write.
"""

import tempfile
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from tailor_warp.texture.stage import write_textures

rng = np.random.default_rng(0)
maps = [{"albedo": rng.random((2048, 2048, 3), dtype=np.float32),
         "normal": 0.5 + 0.1 * rng.random((2048, 2048, 3), dtype=np.float32),
         "roughness": rng.random((2048, 2048), dtype=np.float32)} for _ in range(2)]
with tempfile.TemporaryDirectory() as folder:
    write_textures(folder, "warm-up", maps[0])
    started = time.perf_counter()
    for index, garment_maps in enumerate(maps):
        write_textures(folder, f"alone{index}", garment_maps)
    alone = time.perf_counter() - started
    started = time.perf_counter()
    with ThreadPoolExecutor(2) as pool:
        list(pool.map(lambda item: write_textures(folder, f"threads{item[0]}", item[1]), enumerate(maps)))
    threads = time.perf_counter() - started
print(f"one after another {alone:.3f} s, 2 threads {threads:.3f} s, {alone / threads:.2f}x")
