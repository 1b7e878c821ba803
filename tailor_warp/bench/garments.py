"""``tailor bench garments``: seconds per template build and per retarget, with mesh quality figures.

    tailor bench garments [--templates tshirt,trousers] [--json]

Builds each template on an average body (the Anny model is built first and not timed), then
retargets the first one onto a heavier body. Figures per template: build seconds, vertices,
minimum triangle angle, share of edges within 35 % of the 1 cm target, deepest point of 20k
surface samples inside the body (negative is inside).
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--templates", default="tshirt,trousers,skirt_aline,dress_sheath",
                        help="comma-separated template names (default: %(default)s)")


def measure(args: argparse.Namespace) -> list[dict]:
    import igl
    import trimesh

    from tailor_warp.body import build_body
    from tailor_warp.garments import build_garment, retarget_garment
    from tailor_warp.kernels import body_mesh, signed_distance
    from tailor_warp.spec import BodySpec

    body = build_body(BodySpec())
    collider = body_mesh(body.vertices, body.faces)
    rows, first = [], None
    for name in [n.strip() for n in args.templates.split(",") if n.strip()]:
        started = time.perf_counter()
        garment = build_garment(name, body)
        seconds = time.perf_counter() - started
        first = first or garment
        v, f = garment.vertices, garment.faces
        edges = igl.edges(f)
        lengths = np.linalg.norm(v[edges[:, 0]] - v[edges[:, 1]], axis=1)
        samples, _ = trimesh.sample.sample_surface(trimesh.Trimesh(v, f, process=False), 20_000, seed=0)
        rows.append({
            "template": name, "build_s": round(seconds, 2), "vertices": len(v), "triangles": len(f),
            "min_angle_deg": round(float(np.degrees(igl.internal_angles(v, f)).min()), 1),
            "edges_within_35pct": round(float(np.mean(np.abs(lengths / 0.01 - 1) <= 0.35)), 3),
            "deepest_mm": round(1000 * float(signed_distance(samples, collider).min()), 2),
        })
    if first is not None:
        other = build_body(BodySpec(phenotypes={"gender": 1.0, "weight": 0.9}))
        started = time.perf_counter()
        retarget_garment(first, body.vertices, other)
        rows.append({"template": f"{first.template} retarget", "build_s": round(time.perf_counter() - started, 2)})
    return rows
