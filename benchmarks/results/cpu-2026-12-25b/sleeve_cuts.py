"""The settled long-sleeve's sleeves flattened again cut in other ways: what an elbow seam (a mitre on the
plane halving the elbow's bend) or lengthwise seams (a two-piece sleeve) would leave of their strain.

Usage: python sleeve_cuts.py TEMPLATE_settled.pkl [BODY] (a pickle of ../cpu-2026-12-24-f/strain_where.py,
or of a garment settled on BODY of examples/fit_bodies.py). Every new piece keeps the old pattern's
coordinates as its start; tailor_warp.flatten re-flattens it as the settle does (ARAP, every sewn edge at its
3D length). Angles are around the arm from the outside of the elbow's bend. Output: sleeve_cuts.txt.
"""
import dataclasses
import pickle
import sys
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from tailor_warp.body import build_body
from tailor_warp.flatten import flattened_pattern, pattern_strain
from tailor_warp.garments.sizing import body_sizes
from tailor_warp.spec import BodySpec

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
import settle_matrix

g = pickle.loads(Path(sys.argv[1]).read_bytes())
body_name = sys.argv[2] if len(sys.argv) > 2 else "average"
sizes = body_sizes(build_body(BodySpec(**settle_matrix._fit_bodies()[0][body_name])))
panel_of_face = np.asarray(g.panel_of_face)
sleeves = [k for k, name in enumerate(g.panels) if name.startswith("sleeve")]
on_sleeve = np.isin(panel_of_face, sleeves)

shoulder, elbow, wrist = sizes.arm_axis
upper, fore = (elbow - shoulder) / np.linalg.norm(elbow - shoulder), (wrist - elbow) / np.linalg.norm(wrist - elbow)
halving = (upper + fore) / np.linalg.norm(upper + fore)
outside = upper * (upper @ fore) - fore
outside /= np.linalg.norm(outside)
centre = g.vertices[g.faces].mean(axis=1)
past_elbow, angle = np.zeros(len(centre), bool), np.zeros(len(centre))
for k in sleeves:
    m = panel_of_face == k
    side = np.array([1.0, 1.0, 1.0]) if centre[m, 0].mean() > 0 else np.array([-1.0, 1.0, 1.0])  # the right arm mirrors the left
    x = centre[m] - shoulder * side
    past_elbow[m] = (centre[m] - elbow * side) @ (halving * side) > 0
    radial = x - np.outer(x @ (upper * side), upper * side)
    angle[m] = np.degrees(np.arctan2(radial @ np.cross(upper * side, outside * side), radial @ (outside * side)))

rows = np.repeat(np.arange(len(centre)), 3)
incidence = sp.csr_matrix((np.ones(len(rows)), (rows, g.uv_faces.ravel())), shape=(len(centre), len(g.pattern_uv)))
touching = (incidence @ incidence.T).tocoo()


def pieces(labels: np.ndarray) -> np.ndarray:
    """Each face's new panel: its label's connected pieces (islands under 80 faces joined to a neighbour)."""
    labels = labels.copy()
    for _ in range(5):
        same = labels[touching.row] == labels[touching.col]
        graph = sp.csr_matrix((np.ones(same.sum()), (touching.row[same], touching.col[same])), shape=touching.shape)
        _, piece = connected_components(graph, directed=False)
        small = np.bincount(piece)[piece] < 80
        if not small.any():
            return piece
        for f in np.where(small)[0]:
            neighbours = touching.col[(touching.row == f)]
            other = neighbours[(labels[neighbours] != labels[f]) & ~small[neighbours]]
            if len(other):
                labels[f] = labels[other[0]]
    return piece


def report(name: str, labels: np.ndarray) -> None:
    panel = pieces(labels)
    key = panel[:, None] * len(g.pattern_uv) + g.uv_faces
    unique, inverse = np.unique(key.ravel(), return_inverse=True)
    uv = g.pattern_uv[unique % len(g.pattern_uv)]
    cut = dataclasses.replace(g, uv=uv, uv_faces=inverse.reshape(-1, 3), pattern_uv=uv, panel_of_face=panel,
                              panels=[f"p{p}" for p in range(panel.max() + 1)])
    strain = pattern_strain(cut.vertices, cut.faces, cut.uv_faces, flattened_pattern(cut)[0])
    print(f"{name} ({panel.max() + 1} panels): whole p95 {np.percentile(strain, 95) * 100:.2f} % peak {strain.max() * 100:.2f} %; "
          f"sleeves p95 {np.percentile(strain[on_sleeve], 95) * 100:.2f} % peak {strain[on_sleeve].max() * 100:.2f} %")


delivered = pattern_strain(g.vertices, g.faces, g.uv_faces, g.pattern_uv)
print(f"delivered, against its own pattern: sleeves p95 {np.percentile(delivered[on_sleeve], 95) * 100:.2f} %")
base = panel_of_face * 4
report("as cut, re-flattened", base)
report("an elbow seam (mitre)", base + past_elbow)
for half in (60, 90, 120):
    report(f"two pieces lengthwise, seams {half} degrees either side of the elbow's outside", base + 2 * (np.abs(angle) < half))
report("two pieces lengthwise at 90 degrees and an elbow seam", base + 2 * (np.abs(angle) < 90) + past_elbow)
