"""Pattern coordinates of every texel: where on its panel, in meters, a texel lies, with the panels
placed so that a print continues across the seams a cutter would match.

A garment's texture coordinates are its flat pattern pieces packed into the unit square at one
scale, grain along V (:mod:`tailor_warp.uv_layout`), so each chart (UV island) maps to
its panel's coordinates by a scale and a shift. Where the garment carries its sewing pattern
(``Garment.pattern_uv``, meters, as drawn: a panel cut on the fold has the garment's midline on
u = 0) that map is fitted to it; otherwise a chart's own centre line in u and lowest point in v are
its origin, at the layout's scale. Each chart is then shifted so that a fabric printed in pattern
coordinates lines up across seams:

- a seam whose two sides are translates of each other in pattern space (a side seam, a centre
  seam) fixes the two charts' relative shift in the direction the seam runs along: v where it runs
  along the grain (horizontal stripes continue across a side seam), u where it runs across;
- a seam whose sides are not translates (a sleeve cap into an armhole) is matched in v at one
  point, its notch: the lowest (in v) of its points where three or more pieces meet, as a
  cutter matches a sleeve's stripes to the bodice's at the underarm;
- charts no seam fixes keep their coordinates.

Texels outside every chart take the coordinates of the nearest chart texel's chart, extrapolated,
so texture filtering at a chart's border reads the same print.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from tailor_warp.sewing import seam_edges
from tailor_warp.texture.bake import TexelMap
from tailor_warp.texture.render import SurfaceMesh

MATCH_TOLERANCE = 0.002  # m: a seam's sides are translates when their offsets agree within this
_RUN_DIRECTION_RATIO = 2.0  # a seam runs "along" an axis when its extent there is this many times the other
_GAUGE_WEIGHT = 1e-4  # pull of a chart's own coordinates against the seam constraints


@dataclass
class PatternSpace:
    """Every texel's chart and pattern coordinates (meters, u across the grain, v along it)."""

    size: int
    chart: np.ndarray  # (size, size) int32, the chart a texel belongs to (nearest chart outside them)
    inside: np.ndarray  # (size, size) bool, texel centre inside a chart
    q: np.ndarray  # (size, size, 2) float32 pattern coordinates
    transforms: np.ndarray  # (C, 3, 2) per chart: q = [s, t, 1] @ transforms[c]
    meters_per_uv: float  # the pattern's scale

    @property
    def texel_size(self) -> float:
        """Pattern size of one texel (m)."""
        return self.meters_per_uv / self.size


def chart_labels(surface: SurfaceMesh) -> np.ndarray:
    """(T,) chart of every texture coordinate: islands connected through shared coordinates."""
    a = surface.uv_faces.ravel()
    b = np.roll(surface.uv_faces, 1, axis=1).ravel()
    graph = coo_matrix((np.ones(len(a)), (a, b)), shape=(len(surface.uv), len(surface.uv)))
    return connected_components(graph, directed=False)[1]


def chart_transforms(surface: SurfaceMesh, labels: np.ndarray, pattern_uv: np.ndarray | None = None) -> np.ndarray:
    """(C, 3, 2) affine maps from st to pattern coordinates, shifted to match across translate seams."""
    uv = surface.uv
    count = int(labels.max()) + 1
    transforms = np.zeros((count, 3, 2))
    for chart in range(count):
        points = uv[labels == chart]
        if pattern_uv is not None:
            rows = np.column_stack([points, np.ones(len(points))])
            transforms[chart] = np.linalg.lstsq(rows, np.asarray(pattern_uv, dtype=np.float64)[labels == chart], rcond=None)[0]
        else:
            lo, hi = points.min(axis=0), points.max(axis=0)
            transforms[chart, :2] = np.eye(2) * surface.meters_per_uv
            transforms[chart, 2] = -np.array([0.5 * (lo[0] + hi[0]), lo[1]]) * surface.meters_per_uv
    q = np.einsum("nk,nkd->nd", np.column_stack([uv, np.ones(len(uv))]), transforms[labels])
    rows: list[list[tuple[int, int, float, float]]] = [[], []]  # per axis: (chart a, chart b, q_a - q_b, weight)
    junction = _junctions(surface, labels)
    for a_side, b_side in _seam_runs(surface, labels):
        chart_a, chart_b = labels[a_side[0]], labels[b_side[0]]
        if chart_a == chart_b:
            continue
        extent = np.ptp(q[a_side], axis=0)
        offset = q[a_side] - q[b_side]
        translate = np.ptp(offset, axis=0) <= MATCH_TOLERANCE
        for axis in (0, 1):
            runs_along = extent[axis] >= _RUN_DIRECTION_RATIO * extent[1 - axis]
            if runs_along and translate[axis]:
                rows[axis].append((chart_a, chart_b, float(offset[:, axis].mean()), float(len(a_side))))
        notches = np.flatnonzero(junction[a_side])
        if not translate.all() and len(notches):
            notch = notches[np.argmin(q[a_side[notches], 1])]
            rows[1].append((chart_a, chart_b, float(offset[notch, 1]), float(len(a_side))))
    for axis in (0, 1):
        # shift_b - shift_a = q_a - q_b on every matched seam; a weak pull keeps free charts in place
        matrix = [np.eye(count) * _GAUGE_WEIGHT]
        target = [np.zeros(count)]
        for chart_a, chart_b, offset, weight in rows[axis]:
            row = np.zeros(count)
            row[chart_b], row[chart_a] = weight, -weight
            matrix.append(row[None, :])
            target.append(np.array([offset * weight]))
        transforms[:, 2, axis] += np.linalg.lstsq(np.concatenate(matrix), np.concatenate(target), rcond=None)[0]
    return transforms


def pattern_space(surface: SurfaceMesh, texels: TexelMap, pattern_uv: np.ndarray | None = None) -> PatternSpace:
    """Pattern coordinates of every texel of ``texels``' texture (see the module's rules)."""
    size = texels.size
    labels = chart_labels(surface)
    transforms = chart_transforms(surface, labels, pattern_uv)
    chart_of_face = labels[surface.uv_faces[:, 0]]
    inside = texels.charts
    chart = np.where(inside, chart_of_face[np.maximum(texels.face, 0)], -1)
    if not inside.all():
        nearest = ndimage.distance_transform_edt(~inside, return_distances=False, return_indices=True)
        chart = chart[nearest[0], nearest[1]]
    s = ((np.arange(size) + 0.5) / size).astype(np.float32)
    t = (1.0 - (np.arange(size) + 0.5) / size).astype(np.float32)
    q = np.empty((size, size, 2), dtype=np.float32)
    table = transforms.astype(np.float32)
    for axis in (0, 1):
        q[..., axis] = s[None, :] * table[chart, 0, axis] + t[:, None] * table[chart, 1, axis] + table[chart, 2, axis]
    scale = float(np.mean(np.abs(np.linalg.det(transforms[:, :2]))) ** 0.5)
    return PatternSpace(size, chart.astype(np.int32), inside, q, transforms, scale)


def _junctions(surface: SurfaceMesh, labels: np.ndarray) -> np.ndarray:
    """(T,) bool: texture coordinates whose 3D vertex is shared by three or more charts."""
    vertex = np.full(len(surface.uv), -1, dtype=np.int64)
    vertex[surface.uv_faces.ravel()] = surface.faces.ravel()
    pairs = np.unique(np.column_stack([vertex, labels]), axis=0)
    charts_per_vertex = np.bincount(pairs[:, 0][pairs[:, 0] >= 0], minlength=len(surface.vertices))
    return charts_per_vertex[np.maximum(vertex, 0)] >= 3


def _seam_runs(surface: SurfaceMesh, labels: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """Every seam as two matched chains of texture coordinates: side a's points and side b's, in step."""
    seams = seam_edges(surface.faces, surface.uv_faces, np.zeros(len(surface.faces), dtype=np.int64))
    if len(seams.a) == 0:
        return []
    # Side a is the lower-numbered chart, so a seam's edges all face the same way.
    swap = labels[seams.a[:, 0]] > labels[seams.b[:, 0]]
    side_a = np.where(swap[:, None], seams.b, seams.a)
    side_b = np.where(swap[:, None], seams.a, seams.b)
    # Sewn edges join into runs through the side-a points they share, per pair of charts.
    pair_key = labels[side_a[:, 0]] * (int(labels.max()) + 1) + labels[side_b[:, 0]]
    graph = coo_matrix((np.ones(len(side_a)), (side_a[:, 0], side_a[:, 1])), shape=(len(surface.uv),) * 2)
    _, component = connected_components(graph, directed=False)
    run_of_edge = component[side_a[:, 0]] * (int(pair_key.max()) + 1) + pair_key
    runs = []
    for run in np.unique(run_of_edge):
        edges = np.flatnonzero(run_of_edge == run)
        a_points, first = np.unique(side_a[edges].ravel(), return_index=True)
        runs.append((a_points, side_b[edges].ravel()[first]))
    return runs
