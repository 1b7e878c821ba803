"""The settled pencil skirt's pattern flattened again with its panels split into gores by turn: what more
seams would leave of the re-flatten's strain against the 2-panel cut.

Usage: python gores.py skirt_pencil_settled.pkl (the pickle ../cpu-2026-12-24-f/strain_where.py skirt_pencil
writes). Faces go to gores by the turn of their centre (0 = front, 90 = the body's left); each gore starts
from its LSCM layout scaled to metric, then tailor_warp.flatten re-flattens it as the settle does (ARAP,
every sewn edge at its 3D length), turned with its grain up the body as the templates' panels are. Output:
gores_skirt_pencil.txt.
"""
import dataclasses
import pickle
import sys

import igl
import numpy as np

from tailor_warp.flatten import flattened_pattern, pattern_strain

with open(sys.argv[1], "rb") as f:
    g = pickle.load(f)
c = g.vertices[g.faces].mean(axis=1)
turn = np.degrees(np.arctan2(c[:, 0], c[:, 2]))


def gore_of_face(edges: list[float]) -> np.ndarray:
    """Each face's gore: the turn interval between ``edges`` (degrees, ascending) it falls in, the last wrapping past 180."""
    t = np.where(turn < edges[0], turn + 360.0, turn)
    return np.searchsorted(np.array(edges[1:]), t, side="right")


def _edge_length(x: np.ndarray, faces: np.ndarray) -> float:
    return float(np.linalg.norm(x[faces[:, 1]] - x[faces[:, 0]], axis=1).sum())


def _grain_up(layout: np.ndarray, points: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """``layout`` turned so that its v axis runs up the body (the templates' grain: v along world Y), mirrored
    first if LSCM laid it out reflected (the templates' pattern triangles all wind counter-clockwise)."""
    e1, e2 = layout[faces[:, 1]] - layout[faces[:, 0]], layout[faces[:, 2]] - layout[faces[:, 0]]
    if np.mean(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0] > 0) < 0.5:
        layout = layout * np.array([-1.0, 1.0])
    up = np.linalg.lstsq(np.c_[layout, np.ones(len(layout))], points[:, 1], rcond=None)[0][:2]
    angle = np.arctan2(up[0], up[1])  # of the uv direction along which height grows, from +v
    rotation = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    return layout @ rotation.T


def repaneled(panel_of_face: np.ndarray):
    """The garment cut into the panels ``panel_of_face``: a pattern point per (vertex, panel), LSCM layouts."""
    key = panel_of_face[:, None] * len(g.vertices) + g.faces
    uniq, inverse = np.unique(key.ravel(), return_inverse=True)
    uv_faces = inverse.reshape(-1, 3)
    uv = np.zeros((len(uniq), 2))
    points = g.vertices[uniq % len(g.vertices)]
    for p in range(panel_of_face.max() + 1):
        used, local = np.unique(uv_faces[panel_of_face == p], return_inverse=True)
        faces, v = local.reshape(-1, 3), points[used]
        loop = igl.boundary_loop(faces)
        layout, _ = igl.lscm(v, faces, np.array([loop[0], loop[len(loop) // 2]]), np.array([[0.0, 0.0], [1.0, 0.0]]))
        uv[used] = _grain_up(layout * _edge_length(v, faces) / _edge_length(layout, faces), v, faces)
    return dataclasses.replace(g, uv=uv, uv_faces=uv_faces, pattern_uv=uv, panel_of_face=panel_of_face,
                               panels=[f"gore{p}" for p in range(panel_of_face.max() + 1)])


s = pattern_strain(g.vertices, g.faces, g.uv_faces, g.pattern_uv)
print(f"delivered, against its own pattern: p95 {np.percentile(s, 95) * 100:.2f} % peak {s.max() * 100:.2f} %")
_, report = flattened_pattern(g)
print(f"its 2 panels re-flattened from the settled shape: p95 {report.strain_p95 * 100:.2f} % peak {report.strain_peak * 100:.2f} %")
cuts = {"2 (seams at the sides, +-90)": [-90, 90], "4 (seams at +-45, +-135)": [-135, -45, 45, 135],
        "6 (seams at the sides, +-30, +-150)": [-150, -90, -30, 30, 90, 150],
        "8 (seams every 45 from +-22.5)": [-157.5, -112.5, -67.5, -22.5, 22.5, 67.5, 112.5, 157.5]}
for name, edges in cuts.items():
    _, report = flattened_pattern(repaneled(gore_of_face(edges)))
    print(f"{name}: re-flattened p95 {report.strain_p95 * 100:.2f} % peak {report.strain_peak * 100:.2f} %")
