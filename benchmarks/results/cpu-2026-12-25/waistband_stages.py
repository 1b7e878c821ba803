"""A waist garment's band at each stage (built, fitted, settled): its 3D loop length and height, the body's
girth at that height (trimesh sections) and the band's mean distance from the body; then the settled band's
pattern length and a 240-frame re-drape of the settled garment (mean drift, lowest point).
Usage (from a scratch folder; it writes TEMPLATE_fitted.pkl and TEMPLATE_settled.pkl there):
    python benchmarks/results/cpu-2026-12-25/waistband_stages.py TEMPLATE"""
import pickle
import sys
import warnings
from pathlib import Path

import numpy as np
import trimesh

from tailor_warp.body import build_body
from tailor_warp.fit import FitSettings, fit_garment
from tailor_warp.garments import build_garment, find_template
from tailor_warp.sim import simcheck
from tailor_warp.sim.drape import DrapeSettings
from tailor_warp.sim.settle import settle
from tailor_warp.spec import BodySpec, GarmentSpec

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
import settle_matrix

warnings.filterwarnings("ignore")
bodies, fits = settle_matrix._fit_bodies()
t = sys.argv[1]
body = build_body(BodySpec())
body_mesh = trimesh.Trimesh(body.vertices, body.faces, process=False)


def girth(y: float) -> float:
    """The torso's girth at height y: the longest closed curve of the body's section there."""
    section = body_mesh.section(plane_origin=[0, y, 0], plane_normal=[0, 1, 0])
    return max(float(np.linalg.norm(np.diff(c, axis=0), axis=1).sum()) for c in section.discrete)


def band_pattern_length(g) -> float:
    """The waist loops' length in the pattern: each 3D band edge measured in a panel it belongs to."""
    corner = {}
    for f, u in zip(np.asarray(g.faces), np.asarray(g.uv_faces)):
        for k in range(3):
            corner[(f[k], f[(k + 1) % 3])] = (u[k], u[(k + 1) % 3])
            corner[(f[(k + 1) % 3], f[k])] = (u[(k + 1) % 3], u[k])
    p = np.asarray(g.pattern_uv)
    return float(sum(np.linalg.norm(p[corner[(a, b)][0]] - p[corner[(a, b)][1]])
                     for loop in g.boundaries["waist"] for a, b in zip(loop, np.roll(loop, -1))))


def report(stage: str, v: np.ndarray) -> None:
    for loop in g.boundaries["waist"]:
        y = float(v[loop][:, 1].mean())
        length = float(np.linalg.norm(np.roll(v[loop], -1, axis=0) - v[loop], axis=1).sum())
        off = float(np.abs(trimesh.proximity.signed_distance(body_mesh, v[loop])).mean())
        print(f"{stage:8s} band {length:.4f} m at y {y:.4f}; body girth there {girth(y):.4f} m; mean offset {off * 1000:.1f} mm", flush=True)


fit = dict(fits.get(t, {}))
g = build_garment(t, body, find_template(t).cut_words(fit) or None, device="cpu")
print(f"{t}: band cut to {band_pattern_length(g):.4f} m")
report("built", g.vertices)
fitted, _ = fit_garment(g, body, GarmentSpec(category=g.category, template=t, fit=fit), settings=FitSettings(device="cpu"), progress=False)
report("fitted", fitted.vertices)
[settled], _ = settle(body, [fitted], device="cpu", progress=False)
report("settled", settled.vertices)
print(f"settled band in its pattern {band_pattern_length(settled):.4f} m")
Path(f"{t}_fitted.pkl").write_bytes(pickle.dumps(fitted))
Path(f"{t}_settled.pkl").write_bytes(pickle.dumps(settled))
res = simcheck(body, [settled], settings=DrapeSettings(frames=240, stop_when_settled=False, gravity_ramp_frames=0), device="cpu", progress=False)
p = next(iter(res.positions.values())).astype(np.float64)
drift = np.linalg.norm(p - p[0], axis=2).mean(axis=1)
for k in (20, 55, 120, 239):
    print(f"re-drape frame {k:3d}: mean drift {drift[k] * 1000:.2f} mm, lowest y {p[k][:, 1].min():.4f} (start {p[0][:, 1].min():.4f})")
