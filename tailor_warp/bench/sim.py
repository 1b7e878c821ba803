"""``tailor bench sim [--particles 5000,20000]``: seconds and ms per frame of a garment's drape.

The collider is the Anny body (13 718 vertices) when it can be built, else a synthetic capsule
body of about the same size; the garment is a capsule-topped tube ("hood") around its torso,
meshed to the requested particle count and started 1 cm off the body, so every frame has full
body contact and self-contact work. The drape uses the default :class:`DrapeSettings` (Style3D,
2 substeps x 4 iterations, self-contact on) and runs once untimed for a few frames first, so Warp's
kernel compilation is not counted. The drape runs all ``--frames`` (it does not stop once settled)
and reports the frame it settled at. Keys: particles, frames, seconds, ms_per_frame, device, body,
solver, settled_frame, plus cpu_seconds (this process's user + system time over the drape) and the
1-minute load average, since the CPU may be shared and wall time alone then says little. On
CUDA every frame after the first replays a CUDA graph (``DrapeSettings.cuda_graph``);
``--compare-eager`` adds eager_seconds and speedup_over_eager, the same drape with every substep
launched from Python, run in the same process.

Unless ``--no-settle``, rows follow with ``settle_seconds``: the settle (:mod:`tailor_warp.sim.settle`:
re-flattening the pattern, then the drape until it has settled and been verified) of one
built-in garment, the t-shirt and the trousers, on the default Anny body, with its
``settled_frame``, ``frames`` and ``particles``.
"""

from __future__ import annotations

import argparse
import itertools
import os
import resource
from dataclasses import replace

import numpy as np


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--particles", default="5000,20000", help="comma-separated garment sizes (default 5000,20000)")
    parser.add_argument("--frames", type=int, default=120, help="frames to simulate (default 120: 2 s at 60 fps)")
    parser.add_argument("--solver", default="style3d", help="style3d (default) or vbd")
    parser.add_argument("--synthetic-body", action="store_true", help="use the synthetic capsule body even if Anny is available")
    parser.add_argument("--device", default=None, help="cpu, cuda or cuda:N")
    parser.add_argument("--no-settle", action="store_true", help="skip the settle rows (t-shirt and trousers on the default body)")
    parser.add_argument("--compare-eager", action="store_true",
                        help="CUDA: also time the drape without its CUDA graph (every substep launched from Python)")


def _ring_strip(n0: int, a0: float, n1: int, a1: float, o0: int, o1: int) -> list[list[int]]:
    """Triangles joining two rings of n0 and n1 vertices, merged by angle."""
    t0 = a0 + 2 * np.pi * np.arange(n0 + 1) / n0
    t1 = a1 + 2 * np.pi * np.arange(n1 + 1) / n1
    i = j = 0
    faces = []
    while i < n0 or j < n1:
        if j >= n1 or (i < n0 and t0[i + 1] < t1[j + 1]):
            faces.append([o0 + i % n0, o1 + j % n1, o0 + (i + 1) % n0])
            i += 1
        else:
            faces.append([o0 + i % n0, o1 + j % n1, o1 + (j + 1) % n1])
            j += 1
    return faces


def capsule_surface(radius: float, y0: float, y1: float, spacing: float, bottom: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """A vertical capsule around the y axis from y0 to y1, triangles of side ~``spacing``.

    With ``bottom`` the surface is open: rings below that height are dropped (a hem). Outward
    normals; near-equilateral triangles (rings of ~2 pi r / spacing vertices, merged by angle).
    """
    cap = max(2, int(round(0.5 * np.pi * radius / spacing)))
    angles = np.linspace(0.0, np.pi / 2, cap + 1)[1:-1]
    body = np.linspace(y0 + radius, y1 - radius, max(2, int(round((y1 - y0 - 2 * radius) / spacing)) + 1))
    rings = [(y0 + radius - radius * np.sin(a), radius * np.cos(a)) for a in angles[::-1]]
    rings += [(y, radius) for y in body] + [(y1 - radius + radius * np.sin(a), radius * np.cos(a)) for a in angles]
    if bottom is not None:
        rings = [r for r in rings if r[0] >= bottom]
    vertices, faces, starts = [], [], []
    for k, (y, r) in enumerate(rings):
        n = max(6, int(round(2 * np.pi * r / spacing)))
        a = np.pi * (k % 2) / n
        starts.append((len(vertices), n, a))
        vertices += [[r * np.cos(a + 2 * np.pi * i / n), y, r * np.sin(a + 2 * np.pi * i / n)] for i in range(n)]
    for (o0, n0, a0), (o1, n1, a1) in itertools.pairwise(starts):
        faces += _ring_strip(n0, a0, n1, a1, o0, o1)
    o, n, _ = starts[-1]
    vertices.append([0.0, y1, 0.0])
    faces += [[o + (i + 1) % n, o + i, len(vertices) - 1] for i in range(n)]
    if bottom is None:
        o, n, _ = starts[0]
        vertices.append([0.0, y0, 0.0])
        faces += [[o + i, o + (i + 1) % n, len(vertices) - 1] for i in range(n)]
    return np.asarray(vertices), np.asarray(faces, dtype=np.int32)


def _body() -> tuple[np.ndarray, np.ndarray, str]:
    try:
        from tailor_warp.body import build_body

        body = build_body()
        return body.vertices, body.faces, f"anny ({len(body.vertices)} vertices)"
    except Exception as exc:  # noqa: BLE001 (no Anny assets on this machine: fall back, and say so in the row)
        v, f = capsule_surface(0.15, 0.3, 1.45, 0.0095)
        return v, f, f"synthetic capsule ({len(v)} vertices; Anny unavailable: {type(exc).__name__})"


def hood_for(vertices: np.ndarray, particles: int) -> tuple[np.ndarray, np.ndarray]:
    """A hood around the body's torso with about ``particles`` vertices, 1 cm off a fitted capsule."""
    torso = vertices[(vertices[:, 1] > 0.9) & (vertices[:, 1] < 1.45) & (np.abs(vertices[:, 0]) < 0.2)]
    centre = np.median(torso[:, [0, 2]], axis=0)
    radius = float(np.percentile(np.linalg.norm(torso[:, [0, 2]] - centre, axis=1), 98)) + 0.01
    top = float(vertices[:, 1].max()) + 0.01
    bottom = top - 0.75
    area = 2 * np.pi * radius * (top - bottom - radius) + 2 * np.pi * radius**2
    spacing = float(np.sqrt(area / particles * 2 / np.sqrt(3)))
    v, f = capsule_surface(radius, bottom - 1.0, top, spacing, bottom=bottom)
    # the area estimate ignores the rounding of rings; one correction brings the count within ~1 %
    spacing *= float(np.sqrt(len(v) / particles))
    v, f = capsule_surface(radius, bottom - 1.0, top, spacing, bottom=bottom)
    v[:, [0, 2]] += centre
    return v, f


def measure(args: argparse.Namespace) -> list[dict]:
    from tailor_warp.devices import resolve_device
    from tailor_warp.sim.drape import Cloth, DrapeSettings, drape
    from tailor_warp.sim.fabrics import fabric_named

    device = resolve_device(args.device)
    sizes = [int(s) for s in str(args.particles).split(",") if s.strip()]
    if args.synthetic_body:
        bv, bf = capsule_surface(0.15, 0.3, 1.45, 0.0095)
        body_name = f"synthetic capsule ({len(bv)} vertices)"
    else:
        bv, bf, body_name = _body()
    settings = replace(DrapeSettings(solver=args.solver), frames=args.frames, stop_when_settled=False)
    if args.solver == "vbd":
        settings = replace(settings, substeps=10, iterations=1)
    rows = []
    for n in sizes:
        gv, gf = hood_for(bv, n)
        cloth = [Cloth("hood", gv, gf, fabric_named("cotton"))]
        warm = replace(settings, frames=2, gravity_ramp_frames=0, min_full_gravity_frames=0, settle_frames=1, verify_frames=1)
        drape(bv, bf, cloth, warm, device=device, progress=False)  # compile, warm caches
        before = resource.getrusage(resource.RUSAGE_SELF)
        run = drape(bv, bf, cloth, settings, device=device, progress=False)
        after = resource.getrusage(resource.RUSAGE_SELF)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        rows.append({
            "particles": len(gv),
            "frames": run.frames,
            "seconds": round(run.seconds, 3),
            "ms_per_frame": round(1000.0 * run.seconds / max(run.frames, 1), 2),
            "device": device,
            "body": body_name,
            "solver": settings.solver,
            "settled_frame": run.settled_frame,
            "cpu_seconds": round(cpu, 2),
            "load_average_1min": round(os.getloadavg()[0], 2),
        })
        if args.compare_eager:
            eager = drape(bv, bf, cloth, replace(settings, cuda_graph=False), device=device, progress=False)
            rows[-1].update(eager_seconds=round(eager.seconds, 3), speedup_over_eager=round(eager.seconds / run.seconds, 2))
    if not args.no_settle:
        rows += settle_rows(device)
    return rows


def settle_rows(device: str) -> list[dict]:
    """``settle_seconds`` of the t-shirt and the trousers, each settled alone on the default body."""
    from tailor_warp.body import build_body
    from tailor_warp.garments import build_garment
    from tailor_warp.sim.settle import settle

    body = build_body()
    rows = []
    for template in ("tshirt", "trousers"):
        garment = build_garment(template, body, device=device)
        before = resource.getrusage(resource.RUSAGE_SELF)
        [_], report = settle(body, [garment], device=device, progress=False)
        after = resource.getrusage(resource.RUSAGE_SELF)
        rows.append({
            "garment": template,
            "particles": len(garment.vertices),
            "settle_seconds": round(report.seconds, 3),
            "frames": report.frames,
            "settled_frame": report.settled_frame,
            "device": device,
            "cpu_seconds": round((after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime), 2),
            "load_average_1min": round(os.getloadavg()[0], 2),
        })
    return rows
