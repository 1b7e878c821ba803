"""The demo avatar's three preview views rendered on one thread against three (render_previews).

Run from the checkout root after `tailor generate -o out/demo`:
    .venv/bin/python benchmarks/results/cpu-2026-12-24/previews_threads.py out/demo/avatar.usda [--device cuda]
The meshes, albedo maps and strands are read from the avatar as `tailor preview` reads them. Both ways
in this process, after one untimed call each way; the written images must be the same.
"""

import sys
import tempfile
import time

import numpy as np
import OpenImageIO as oiio

from tailor_warp.hair.preview import preview_strands
from tailor_warp.preview import render_previews
from tailor_warp.preview_command import stored_meshes
from tailor_warp.usd.body import read_body
from tailor_warp.usd.garment import GARMENTS_PATH, garment_id, garments_on_stage
from tailor_warp.usd.hair import read_hair
from tailor_warp.usd.stage import open_stage

avatar = sys.argv[1]
device = sys.argv[sys.argv.index("--device") + 1] if "--device" in sys.argv else "cpu"
stage = open_stage(avatar)
body, garments, hair = read_body(avatar), garments_on_stage(stage, avatar), read_hair(avatar)
meshes = stored_meshes(stage, body, garments, [stage.GetPrimAtPath(f"{GARMENTS_PATH}/{garment_id(g.name)}") for g in garments])
strands = preview_strands(hair) if hair is not None else None
views = ("front", "side", "back")


with tempfile.TemporaryDirectory() as folder:
    seconds, images = {}, {}
    for threads in (1, len(views)):
        render_previews(meshes, f"{folder}/{threads}", views, device=device, strands=strands, threads=threads)
        started = time.perf_counter()
        render_previews(meshes, f"{folder}/{threads}", views, device=device, strands=strands, threads=threads)
        seconds[threads] = time.perf_counter() - started
        images[threads] = [np.asarray(oiio.ImageBuf(f"{folder}/{threads}/preview_{view}.png").get_pixels(oiio.UINT8)) for view in views]
same = all(np.array_equal(a, b) for a, b in zip(images[1], images[len(views)]))
print(f"{device}: {len(views)} views written, one thread {seconds[1]:.3f} s, {len(views)} threads {seconds[len(views)]:.3f} s, "
      f"{seconds[1] / seconds[len(views)]:.2f}x; same images: {same}")
