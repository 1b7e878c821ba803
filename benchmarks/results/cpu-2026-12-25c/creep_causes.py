"""What carries a settled skirt's slow slide in the re-drape? One settled garment re-draped 120 frames with one
contact setting changed at a time; the mean drift, and how far its top and bottom rings moved down.

    python creep_causes.py TEMPLATE VARIANT[,VARIANT...]   (variants: base, eps1mm, eps1m, sub4, mu2, mu0, ke1e5, ke1e3, iters16, linN, nosc, damp0)
"""
import dataclasses
import pickle
import sys
import time
from pathlib import Path

import numpy as np
import trimesh

from tailor_warp.body import build_body
from tailor_warp.fit import FitSettings, fit_garment
from tailor_warp.garments import build_garment, find_template
from tailor_warp.sim import drape as drape_module
from tailor_warp.sim import simcheck
from tailor_warp.sim.drape import DrapeSettings
from tailor_warp.sim.fabrics import fabric_named
from tailor_warp.sim.settle import settle
from tailor_warp.spec import BodySpec, GarmentSpec

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
import settle_matrix

_, fits = settle_matrix._fit_bodies()
template, variants = sys.argv[1], sys.argv[2].split(",")
body = build_body(BodySpec())
pkl = Path(f"/tmp/{template}_settled.pkl")
if pkl.exists():
    settled = pickle.loads(pkl.read_bytes())
else:
    fit = dict(fits.get(template, {}))
    g = build_garment(template, body, find_template(template).cut_words(fit) or None, device="cpu")
    f, _ = fit_garment(g, body, GarmentSpec(category=g.category, template=template, fit=fit), settings=FitSettings(device="cpu"),
                       progress=False)
    [settled], _ = settle(body, [f], device="cpu", progress=False)
    pkl.write_bytes(pickle.dumps(settled))


def top_band(garment) -> np.ndarray:
    """The boundary edges (E, 2) of the garment's highest boundary loop: its waistband's edge."""
    mesh = trimesh.Trimesh(garment.vertices, garment.faces, process=False)
    edges = mesh.edges[trimesh.grouping.group_rows(mesh.edges_sorted, require_count=1)]
    loops = trimesh.graph.connected_components(edges)
    top = max(loops, key=lambda loop: np.asarray(garment.vertices)[list(loop), 1].mean())
    return edges[np.isin(edges[:, 0], list(top))]


band = top_band(settled)
body_mesh = trimesh.Trimesh(body.vertices, body.faces, process=False)
original_solver = drape_module._solver
for variant in variants:
    fabric = fabric_named(settled.fabric or "cotton")
    settings = DrapeSettings(frames=120, stop_when_settled=False, gravity_ramp_frames=0)
    epsilon = None
    if variant == "eps1mm":
        epsilon = 1e-3
    elif variant == "eps1m":
        epsilon = 1.0
    elif variant == "sub4":
        settings = dataclasses.replace(settings, substeps=4)
    elif variant == "mu2":
        fabric = dataclasses.replace(fabric, friction=min(2.0, 2 * fabric.friction))
    elif variant == "mu0":
        fabric = dataclasses.replace(fabric, friction=0.0)
    elif variant == "ke1e5":
        settings = dataclasses.replace(settings, contact_ke=1e5)
    elif variant == "ke1e3":
        settings = dataclasses.replace(settings, contact_ke=1e3)
    elif variant == "iters16":
        settings = dataclasses.replace(settings, iterations=16)
    elif variant.startswith("lin"):
        settings = dataclasses.replace(settings, linear_iterations=int(variant[3:]))
    elif variant == "nosc":
        settings = dataclasses.replace(settings, self_contact=False)
    elif variant == "damp0":
        settings = dataclasses.replace(settings, air_damping=0.0)
    elif variant != "base":
        raise SystemExit(f"unknown variant {variant}")

    def solver_with_epsilon(model, s, counts, epsilon=epsilon):
        solver = original_solver(model, s, counts)
        if epsilon is not None:
            solver.collision.friction_epsilon = epsilon
        return solver

    drape_module._solver = solver_with_epsilon
    started = time.perf_counter()
    res = simcheck(body, [settled], fabric=fabric, settings=settings, device="cpu", progress=False)
    p = next(iter(res.positions.values())).astype(np.float64)
    y0 = p[0][:, 1]
    top, bottom = y0 >= np.percentile(y0, 95), y0 <= np.percentile(y0, 5)
    drift = np.linalg.norm(p - p[0], axis=2).mean(axis=1)
    row = [f"{template} {variant:7s} ({time.perf_counter() - started:5.1f} s):"]
    for k in (0, 30, 55, 120):
        length = np.linalg.norm(p[k][band[:, 0]] - p[k][band[:, 1]], axis=1).sum()
        gap = trimesh.proximity.closest_point(body_mesh, p[k][np.unique(band)])[1]
        axis = p[k][top].mean(axis=0)
        hem_r = np.linalg.norm((p[k][bottom] - axis)[:, [0, 2]], axis=1).mean()
        if k == 0:  # the body's girth where the band sits: the longest loop of its section there
            section = body_mesh.section(plane_origin=[0.0, p[0][np.unique(band), 1].mean(), 0.0], plane_normal=[0.0, 1.0, 0.0])
            girth = max(np.linalg.norm(np.diff(loop, axis=0), axis=1).sum() for loop in section.discrete)
            row.append(f"body girth at the band {girth * 1e3:.1f} mm")
        row.append(f"f{k} hem r {hem_r * 1e3:.1f} mm drift {drift[k] * 1e3:5.2f} mm top dy {(p[k][top, 1] - y0[top]).mean() * 1e3:+6.2f} bottom dy "
                   f"{(p[k][bottom, 1] - y0[bottom]).mean() * 1e3:+6.2f} band {length * 1e3:.1f} mm, gap p10/50/90 "
                   f"{' '.join(f'{x * 1e3:.1f}' for x in np.percentile(gap, [10, 50, 90]))} mm")
    print(" | ".join(row), flush=True)
