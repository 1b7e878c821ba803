"""``tailor bench texture``: the procedural texture of a garment, and render + bake of its views.

Rows (``--json``: one object per line), each with ``backend``, ``garment``, ``texels`` (texture
side), ``views``, ``seconds`` (the best of ``--repeats`` warm runs, after one that compiles the
Warp kernels), ``cpu_seconds`` (this process's CPU time in that run: what a busy shared machine
does not inflate), ``device`` and the 1-minute load average:

- ``procedural``: :func:`tailor_warp.texture.stage.texture_garment` (texel map, pattern space,
  albedo, normal and roughness maps) per pattern of ``--patterns``;
- ``render+bake``: six equator views of the garment on its body at ``--view-size``, then
  :func:`tailor_warp.texture.bake.bake` of six images into a ``--bake-size`` texture (its texel
  map and per-view samples included, as for a new set of views), with ``render_seconds`` and
  ``bake_seconds`` apart. The renders stay on the device (the bake reads them there): the render
  time is taken after a device synchronize, so on CUDA it is the kernels' time, not their launch.
"""

from __future__ import annotations

import argparse
import os
import time


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--garment", default="tshirt", help="template to texture (default tshirt)")
    parser.add_argument("--patterns", default="solid,stripes,plaid,polka-dot,denim,floral",
                        help="comma-separated procedural patterns to time")
    parser.add_argument("--size", type=int, default=2048, help="procedural texture side (default 2048)")
    parser.add_argument("--view-size", type=int, default=1024, help="render view side (default 1024)")
    parser.add_argument("--bake-size", type=int, default=1024, help="bake texture side (default 1024)")
    parser.add_argument("--repeats", type=int, default=3, help="timed runs per row; the best is kept (default 3)")
    parser.add_argument("--device", default=None, help="cpu, cuda or cuda:N (default: CUDA if Warp sees one)")


def measure(args: argparse.Namespace) -> list[dict]:
    import numpy as np
    import warp as wp

    from tailor_warp.body import build_body
    from tailor_warp.devices import resolve_device
    from tailor_warp.garments import build_garment
    from tailor_warp.texture import bake, equator_cameras, render_views
    from tailor_warp.texture.procedural import FabricDesign
    from tailor_warp.texture.stage import texture_garment

    device = resolve_device(args.device)
    body = build_body()
    garment = build_garment(args.garment, body, device=device)
    common = {"garment": args.garment, "device": device}
    rows = []
    for pattern in [p.strip() for p in args.patterns.split(",") if p.strip()]:
        design = FabricDesign(pattern)
        wall, cpu = _best(lambda design=design: texture_garment(garment, design, args.size, device), args.repeats)
        rows.append({"backend": "procedural", "pattern": pattern, **common, "texels": args.size, "views": 0,
                     "seconds": wall, "cpu_seconds": cpu, "load_1min": os.getloadavg()[0]})

    cameras = equator_cameras(garment.vertices.min(axis=0), garment.vertices.max(axis=0), 6, args.view_size)
    images = [np.random.default_rng(i).random((args.view_size, args.view_size, 3), dtype=np.float32) for i in range(6)]
    parts = {}

    def render_and_bake():
        started = time.perf_counter()
        renders = render_views(garment.vertices, garment.faces, garment.uv, garment.uv_faces, cameras,
                               occluders=[(body.vertices, body.faces)], device=device)
        wp.synchronize_device(device)
        middle = time.perf_counter()
        bake(images, renders, args.bake_size)
        parts["render_seconds"], parts["bake_seconds"] = middle - started, time.perf_counter() - middle

    best = None
    render_and_bake()  # compiles the kernels
    for _ in range(max(args.repeats, 1)):
        wall, cpu = _timed(render_and_bake)
        if best is None or wall < best[0]:
            best = (wall, cpu, dict(parts))
    rows.append({"backend": "render+bake", "pattern": None, **common, "texels": args.bake_size, "views": len(cameras),
                 "view_pixels": args.view_size, "seconds": best[0], "cpu_seconds": best[1],
                 "render_seconds": best[2]["render_seconds"], "bake_seconds": best[2]["bake_seconds"],
                 "load_1min": os.getloadavg()[0]})
    return rows


def _timed(run) -> tuple[float, float]:
    wall, cpu = time.perf_counter(), time.process_time()
    run()
    return time.perf_counter() - wall, time.process_time() - cpu


def _best(run, repeats: int) -> tuple[float, float]:
    run()  # compiles the kernels
    return min(_timed(run) for _ in range(max(repeats, 1)))
