"""Why the shorts slide off the hips in the converged settle (issue 18): the shorts fitted on the
average body (cached in FIT), settled one pass at a time as settle() does (and a fourth), and after
every pass the waistband measured: its mean height, its 3D length, the length its pattern cuts it at, and the body's
girth at that height (the convex hull of the body's slice there, the length a band around it needs).

    .venv/bin/python benchmarks/results/cpu-2026-12-24-e/shorts_slide.py [TEMPLATE]
"""

import dataclasses
import importlib
import os
import pickle
import sys

import numpy as np
import trimesh
from scipy.spatial import ConvexHull

from tailor_warp.body import build_body
from tailor_warp.fit import FitSettings, fit_garment
from tailor_warp.flatten import vertex_of_uv
from tailor_warp.garments import build_garment
from tailor_warp.sim.drape import Cloth, drape
from tailor_warp.sim.settle import SETTLE
from tailor_warp.sim.simcheck import garment_fabric, garment_pattern
from tailor_warp.spec import BodySpec, GarmentSpec

settle_module = importlib.import_module("tailor_warp.sim.settle")
TEMPLATE = sys.argv[1] if len(sys.argv) > 1 else "shorts"
FITS = {"shorts": {"length": "above-knee"}, "trousers": {"length": "ankle"}, "skirt_aline": {"length": "midi", "flare": "a-line"}}
FIT = f"/tmp/fit-{TEMPLATE}-average.pickle"

body = build_body(BodySpec())
if os.path.exists(FIT):
    with open(FIT, "rb") as f:
        fitted = pickle.load(f)
else:
    garment = build_garment(TEMPLATE, body)
    fitted, _ = fit_garment(garment, body, GarmentSpec(category=garment.category, template=TEMPLATE, fit=FITS[TEMPLATE]),
                            settings=FitSettings(), progress=False)
    with open(FIT, "wb") as f:
        pickle.dump(fitted, f)
mesh = trimesh.Trimesh(body.vertices, body.faces, process=False)


def girth(y: float) -> float:
    """The convex-hull perimeter of the body's torso slice at height y (arms left out by |x| < 0.25)."""
    section = mesh.section(plane_origin=[0, y, 0], plane_normal=[0, 1, 0])
    points = np.vstack([e for e in section.discrete])[:, [0, 2]]
    points = points[np.abs(points[:, 0]) < 0.25]
    hull = ConvexHull(points)
    return float(hull.area)  # in 2D, scipy's "area" is the perimeter


def band(g, label: str = "waist") -> str:
    loops = g.boundaries[label]
    rows = []
    for loop in loops:
        p = g.vertices[loop]
        length3d = float(np.linalg.norm(p - np.roll(p, -1, axis=0), axis=1).sum())
        rows.append((float(p[:, 1].mean()), length3d))
    # the pattern's waist: sum of the pattern edges along waist boundary points (each panel's waist edge)
    waist = np.isin(vertex_of_uv(g.faces, g.uv_faces, len(g.pattern_uv)), np.concatenate(loops))
    uf = np.asarray(g.uv_faces)
    e = np.vstack([uf[:, [0, 1]], uf[:, [1, 2]], uf[:, [2, 0]]])
    e = np.sort(e, axis=1)
    uniq, count = np.unique(e, axis=0, return_counts=True)
    boundary = uniq[(count == 1) & waist[uniq].all(axis=1)]
    pattern_length = float(np.linalg.norm(g.pattern_uv[boundary[:, 0]] - g.pattern_uv[boundary[:, 1]], axis=1).sum())
    y, l3 = rows[0]
    return f"waist y {y:.3f} m, 3D {l3 * 100:.1f} cm, pattern {pattern_length * 100:.1f} cm, body girth there {girth(y) * 100:.1f} cm"


print(f"{TEMPLATE} fitted: {band(fitted)}; hips: body girth max over y in [0.8, 1.0] "
      f"{max(girth(y) for y in np.linspace(0.8, 1.0, 21)) * 100:.1f} cm", flush=True)
current = fitted
for p in range(4):  # settle()'s passes, one at a time (a fourth to see where it goes)
    g, _ = settle_module._reflattened(current, fitted.pattern_uv)
    cloth = Cloth(g.name, g.vertices, g.faces, garment_fabric(g, None), pattern=garment_pattern(g))
    run = drape(body.vertices, body.faces, [cloth], dataclasses.replace(SETTLE, gravity_ramp_frames=0) if p else SETTLE, progress=False)
    current = dataclasses.replace(g, vertices=run.positions[0][-1].astype(np.float64))
    print(f"pass {p + 1}: frames [{run.frames}], settled [{run.settled_frame}]; {band(current)}", flush=True)
