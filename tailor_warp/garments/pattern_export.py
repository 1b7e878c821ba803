"""A garment's sewing pattern as files a user opens: an SVG drawing and a GarmentCode-style JSON.

The SVG (millimetres, one unit = 1 mm) draws every panel flat, side by side on one row in the
garment's panel order: one ``<path>`` per panel outline (``id`` = the panel's name), every seam run
drawn over the outline and labelled on both panels it joins (``S1``, ``S2``...), a grain line
along each panel's second pattern axis, and a 10 cm scale bar. The JSON follows GarmentCode's
specification in spirit: ``panels`` with their outline ``vertices`` (cm, the panel's own
coordinates) and ``edges`` (outline segments ``[i, i + 1]``), and ``stitches``, each a pair of
``{"panel", "edges"}`` naming the outline segments sewn together, in matching order.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from tailor_warp.sewing import garment_seams, panel_outlines
from tailor_warp.types import Garment

GAP = 0.05  # m between panels laid out side by side
SCALE_BAR = 0.10  # m


@dataclass
class SeamRun:
    """One seam: a connected run of sewn edges, as outline segment indices on each side."""

    panel_a: int
    edges_a: list[int]
    panel_b: int
    edges_b: list[int]


def _outline_segments(outline: np.ndarray) -> dict[tuple[int, int], int]:
    """Outline segment index of every (uv, uv) pair along the closed outline, both directions."""
    out = {}
    for k, (i, j) in enumerate(zip(outline.tolist(), np.roll(outline, -1).tolist())):
        out[(i, j)] = out[(j, i)] = k
    return out


def seam_runs(garment: Garment, outlines: list[np.ndarray]) -> list[SeamRun]:
    """The garment's seams as runs of outline segments (each run connected on its ``a`` side)."""
    seams = garment_seams(garment)
    if len(seams.a) == 0:
        return []
    n_uv = len(garment.pattern_uv)
    segments = [_outline_segments(o) for o in outlines]
    runs = []
    for pa, pb in sorted(set(zip(seams.panel_a.tolist(), seams.panel_b.tolist()))):
        pair = np.flatnonzero((seams.panel_a == pa) & (seams.panel_b == pb))
        edges = seams.a[pair]
        graph = coo_matrix((np.ones(len(pair)), (edges[:, 0], edges[:, 1])), shape=(n_uv, n_uv))
        _, component = connected_components(graph, directed=False)
        for c in np.unique(component[edges[:, 0]]):
            members = pair[component[edges[:, 0]] == c]
            runs.append(SeamRun(pa, [segments[pa][tuple(e)] for e in seams.a[members].tolist()],
                                pb, [segments[pb][tuple(e)] for e in seams.b[members].tolist()]))
    return runs


def _layout(garment: Garment, outlines: list[np.ndarray]) -> list[np.ndarray]:
    """Per panel, the offset (2,) [m] that lays it on one row left to right, bottoms aligned."""
    uv = garment.pattern_uv
    offsets, x = [], 0.0
    for o in outlines:
        lo, hi = uv[o].min(axis=0), uv[o].max(axis=0)
        offsets.append(np.array([x - lo[0], -lo[1]]))
        x += hi[0] - lo[0] + GAP
    return offsets


def pattern_svg(garment: Garment) -> str:
    """The SVG drawing of the garment's pattern (see the module docstring)."""
    outlines = [loops[0] for loops in panel_outlines(garment.uv_faces, garment.panel_of_face, len(garment.panels))]
    uv = np.asarray(garment.pattern_uv, dtype=np.float64)
    offsets = _layout(garment, outlines)
    height = max(float(np.ptp(uv[o][:, 1])) for o in outlines)
    width = sum(float(np.ptp(uv[o][:, 0])) for o in outlines) + GAP * (len(outlines) - 1)
    margin = 0.03
    w_mm, h_mm = 1000 * (width + 2 * margin), 1000 * (height + 3 * margin)

    def xy(points: np.ndarray, p: int) -> np.ndarray:
        # SVG's y runs down: flip so the pattern's v (the grain, up the garment) points up the page
        q = points + offsets[p]
        return np.column_stack([1000 * (q[:, 0] + margin), 1000 * (height + margin - q[:, 1])])

    svg = ET.Element("svg", xmlns="http://www.w3.org/2000/svg", width=f"{w_mm:.1f}mm", height=f"{h_mm:.1f}mm",
                     viewBox=f"0 0 {w_mm:.1f} {h_mm:.1f}")
    ET.SubElement(svg, "title").text = f"{garment.name}: sewing pattern ({garment.template}), units mm"
    for p, (name, outline) in enumerate(zip(garment.panels, outlines)):
        pts = xy(uv[outline], p)
        d = "M " + " L ".join(f"{x:.2f} {y:.2f}" for x, y in pts) + " Z"
        ET.SubElement(svg, "path", id=name, d=d, fill="none", stroke="black", **{"stroke-width": "0.8"})
        centre = pts.mean(axis=0)
        span = 0.3 * float(np.ptp(pts[:, 1]))
        ET.SubElement(svg, "line", x1=f"{centre[0]:.2f}", y1=f"{centre[1] + span:.2f}", x2=f"{centre[0]:.2f}",
                      y2=f"{centre[1] - span:.2f}", stroke="gray", **{"stroke-dasharray": "6 3", "class": "grain"})
        text = ET.SubElement(svg, "text", x=f"{centre[0] + 4:.2f}", y=f"{centre[1]:.2f}", **{"font-size": "14"})
        text.text = name
    for k, run in enumerate(seam_runs(garment, outlines), start=1):
        for p, edges in ((run.panel_a, run.edges_a), (run.panel_b, run.edges_b)):
            ring = xy(uv[outlines[p]], p)
            for e in edges:
                a, b = ring[e], ring[(e + 1) % len(ring)]
                ET.SubElement(svg, "line", x1=f"{a[0]:.2f}", y1=f"{a[1]:.2f}", x2=f"{b[0]:.2f}", y2=f"{b[1]:.2f}",
                              stroke="crimson", **{"stroke-width": "1.6", "class": f"seam S{k}"})
            mid = ring[edges[len(edges) // 2]]
            label = ET.SubElement(svg, "text", x=f"{mid[0]:.2f}", y=f"{mid[1]:.2f}", fill="crimson", **{"font-size": "12", "class": "seam-label"})
            label.text = f"S{k}"
    y = 1000 * (height + 2 * margin)
    x0 = 1000 * margin
    ET.SubElement(svg, "line", x1=f"{x0:.2f}", y1=f"{y:.2f}", x2=f"{x0 + 1000 * SCALE_BAR:.2f}", y2=f"{y:.2f}",
                  stroke="black", id="scale-bar", **{"stroke-width": "2"})
    ET.SubElement(svg, "text", x=f"{x0:.2f}", y=f"{y - 4:.2f}", **{"font-size": "12"}).text = "10 cm"
    return ET.tostring(svg, encoding="unicode", xml_declaration=True)


def pattern_json(garment: Garment) -> dict:
    """The garment's pattern as a GarmentCode-style specification (see the module docstring)."""
    outlines = [loops[0] for loops in panel_outlines(garment.uv_faces, garment.panel_of_face, len(garment.panels))]
    uv = np.asarray(garment.pattern_uv, dtype=np.float64)
    panels = {}
    for name, outline in zip(garment.panels, outlines):
        n = len(outline)
        panels[name] = {
            "vertices": np.round(100.0 * uv[outline], 4).tolist(),
            "edges": [{"endpoints": [i, (i + 1) % n]} for i in range(n)],
        }
    stitches = [[{"panel": garment.panels[r.panel_a], "edges": r.edges_a}, {"panel": garment.panels[r.panel_b], "edges": r.edges_b}]
                for r in seam_runs(garment, outlines)]
    return {
        "pattern": {"panels": panels, "panel_order": list(garment.panels), "stitches": stitches},
        "properties": {"units_in_meter": 100, "name": garment.name, "template": garment.template,
                       "curvature_coords": "none (polyline outlines)", "grain": "along +y of every panel"},
    }


def pattern_json_text(garment: Garment) -> str:
    return json.dumps(pattern_json(garment), indent=1)


__all__ = ["SeamRun", "pattern_json", "pattern_json_text", "pattern_svg", "seam_runs"]
