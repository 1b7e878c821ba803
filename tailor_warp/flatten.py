"""The sewing pattern flattened again from a fitted garment, so pattern and 3D shape agree.

The fit moves a garment's vertices, not its pattern: afterwards the template pattern no longer
sews the fitted shape (a drape resting on it would pull the garment back toward the template).
Each panel is therefore flattened anew from its fitted triangles by an ARAP parametrisation
(:mod:`tailor_warp.arap`, libigl's energy), started from the panel's previous pattern
coordinates (so the grain keeps its direction and a panel never flips), and rotated back onto
them (ARAP leaves rotation free).

Sewn edges must have the same length on both sides, or sewing would gather one panel onto the
other. Both sides of a sewn edge are flattened from the same 3D edge, so each panel's outline is
redrawn with its sewn edges at their 3D length (directions from the free ARAP solve; the gap this
leaves in the closed outline is spread over the panel's open edges, a hem or a neckline, or over
all its edges when it has none), then the interior is solved again with that outline fixed.

A waistband keeps the length it was cut to (:mod:`tailor_warp.waistband`): the fit and the
placement leave it standing off the body, longer than cut, and flattened at that length every
flatten would loosen it further until the garment slid onto the hips. So the panels are flattened
from the shape the band gives them drawn in to its cut length (:func:`~tailor_warp.waistband.band_drawn_in`),
and the band's edges are then redrawn at their cut length like sewn ones.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from tailor_warp.arap import arap_uv
from tailor_warp.mesh import principal_stretches
from tailor_warp.sewing import garment_seams, panel_outlines, seam_length_mismatch
from tailor_warp.types import Garment
from tailor_warp.waistband import band_drawn_in, band_lengths

ARAP_ITERATIONS = 60  # local-global sweeps; the panels' strain stops falling well before


@dataclass
class FlattenReport:
    """How the re-flattened pattern compares with the one before it and with the fitted shape.

    ``area_change`` is each panel's area against the previous pattern (new / old - 1);
    ``seam_mismatch_*`` are |side a - side b| over the sewn edges [m]; ``strain_*`` is the fitted
    mesh's largest principal stretch - 1 against the new pattern, per triangle, and
    ``compression_p95`` how far its least principal stretch falls below 1 (0 where it does not):
    where the new pattern is larger than the shape it was flattened from, as ARAP leaves it at a
    free edge such as a waistband.
    """

    area_change: dict[str, float]
    seam_mismatch_max: float
    seam_mismatch_total: float
    strain_p95: float
    strain_peak: float
    compression_p95: float

    def to_dict(self) -> dict:
        return asdict(self)


def vertex_of_uv(faces: np.ndarray, uv_faces: np.ndarray, n_uv: int) -> np.ndarray:
    """The 3D vertex (n_uv,) every pattern point is sewn into."""
    out = np.full(n_uv, -1, dtype=np.int64)
    out[np.asarray(uv_faces).ravel()] = np.asarray(faces).ravel()
    return out


def pattern_stretches(vertices: np.ndarray, faces: np.ndarray, uv_faces: np.ndarray, pattern_uv: np.ndarray) -> np.ndarray:
    """The principal stretches (F, 2), largest first, of each 3D triangle against its flat pattern triangle."""
    uv_faces = np.asarray(uv_faces)
    deformed = np.asarray(vertices, dtype=np.float64)[vertex_of_uv(faces, uv_faces, len(pattern_uv))]
    return principal_stretches(np.asarray(pattern_uv, dtype=np.float64)[uv_faces], deformed[uv_faces])


def pattern_strain(vertices: np.ndarray, faces: np.ndarray, uv_faces: np.ndarray, pattern_uv: np.ndarray) -> np.ndarray:
    """Largest principal stretch - 1 (F,) of each 3D triangle against its flat pattern triangle."""
    return pattern_stretches(vertices, faces, uv_faces, pattern_uv)[:, 0] - 1.0


def _panel_areas(pattern_uv: np.ndarray, uv_faces: np.ndarray, panel_of_face: np.ndarray, n_panels: int) -> np.ndarray:
    p = pattern_uv[uv_faces]
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    area = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    return np.bincount(panel_of_face, weights=area, minlength=n_panels)


def _rotated_onto(moving: np.ndarray, target: np.ndarray) -> np.ndarray:
    """``moving`` rotated and translated (no reflection, no scale) onto ``target`` in least squares."""
    mc, tc = moving.mean(axis=0), target.mean(axis=0)
    u, _, vt = np.linalg.svd((moving - mc).T @ (target - tc))
    r = u @ vt
    if np.linalg.det(r) < 0:
        u[:, -1] *= -1
        r = u @ vt
    return (moving - mc) @ r + tc


def _redrawn_outline(loop_uv: np.ndarray, target: np.ndarray, sewn: np.ndarray) -> np.ndarray:
    """The closed outline with edge ``i`` (point i -> i+1) of length ``target[i]`` in its own direction.

    The gap the new lengths leave is taken up by the open edges in proportion to their length
    (by every edge when all are sewn)."""
    d = np.roll(loop_uv, -1, axis=0) - loop_uv
    edges = d / np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12) * target[:, None]
    weight = np.where(sewn, 0.0, target) if (~sewn).any() else target
    edges -= edges.sum(axis=0) * (weight / weight.sum())[:, None]
    out = loop_uv[0] + np.concatenate([np.zeros((1, 2)), np.cumsum(edges[:-1], axis=0)])
    return out - out.mean(axis=0) + loop_uv.mean(axis=0)


def flattened_pattern(garment: Garment, template: np.ndarray | None = None, under: list[np.ndarray] = ()) -> tuple[np.ndarray, FlattenReport]:
    """The pattern (T, 2) [m] flattened from ``garment.vertices``, and how it compares.

    ``garment.pattern_uv`` is the previous pattern: the start of every panel's solve and the
    orientation it keeps. ``template`` is the pattern the garment was cut as: the panel areas are
    compared with it and its waistband keeps its length in it (default: the previous pattern), or
    passes round the points ``under`` (the garments worn under it, :func:`~tailor_warp.waistband.band_lengths`).
    """
    if garment.pattern_uv is None:
        raise ValueError(f"garment {garment.name!r} has no pattern to flatten again")
    old = np.asarray(garment.pattern_uv, dtype=np.float64)
    reference = old if template is None else np.asarray(template, dtype=np.float64)
    n_uv = len(old)
    sewn_into = vertex_of_uv(garment.faces, garment.uv_faces, n_uv)
    held = band_lengths(garment, reference, under)
    points = band_drawn_in(garment, held)[sewn_into]
    seams = garment_seams(garment)
    seam_length = {}
    for side in (seams.a, seams.b):
        for i, j in side.tolist():
            seam_length[(min(i, j), max(i, j))] = float(np.linalg.norm(points[i] - points[j]))
    new = old.copy()
    outlines = panel_outlines(garment.uv_faces, garment.panel_of_face, len(garment.panels))
    for p in range(len(garment.panels)):
        tri = np.asarray(garment.uv_faces)[garment.panel_of_face == p]
        if len(tri) == 0:
            continue
        used, local = np.unique(tri, return_inverse=True)
        faces = local.reshape(-1, 3).astype(np.int64)
        pts = np.ascontiguousarray(points[used])
        anchor = np.array([0])
        free = _rotated_onto(arap_uv(pts, faces, anchor, old[used][anchor], old[used], ARAP_ITERATIONS), old[used])
        position = {int(u): k for k, u in enumerate(used)}
        fixed, fixed_uv = [], []
        for loop in outlines[p]:
            ring = [position[int(u)] for u in loop]
            pairs = [(min(a, b), max(a, b)) for a, b in zip(loop.tolist(), np.roll(loop, -1).tolist())]
            band = [held.get(tuple(sorted((int(sewn_into[a]), int(sewn_into[b]))))) for a, b in pairs]
            sewn = np.array([key in seam_length or length is not None for key, length in zip(pairs, band)])
            free_len = np.linalg.norm(np.roll(free[ring], -1, axis=0) - free[ring], axis=1)
            target = np.array([length if length is not None else seam_length.get(key, own)
                               for key, length, own in zip(pairs, band, free_len)])
            fixed += ring
            fixed_uv.append(_redrawn_outline(free[ring], target, sewn))
        fixed_idx = np.array(fixed, dtype=np.int64)
        new[used] = arap_uv(pts, faces, fixed_idx, np.concatenate(fixed_uv), free, ARAP_ITERATIONS)
    stretches = pattern_stretches(garment.vertices, garment.faces, garment.uv_faces, new)
    strain = stretches[:, 0] - 1.0
    before = _panel_areas(reference, garment.uv_faces, garment.panel_of_face, len(garment.panels))
    after = _panel_areas(new, garment.uv_faces, garment.panel_of_face, len(garment.panels))
    mismatch = seam_length_mismatch(new, seams)
    report = FlattenReport(
        area_change={name: float(a / b - 1.0) for name, a, b in zip(garment.panels, after, before) if b > 0},
        seam_mismatch_max=float(mismatch.max()) if len(mismatch) else 0.0,
        seam_mismatch_total=float(mismatch.sum()),
        strain_p95=float(np.percentile(strain, 95)),
        strain_peak=float(strain.max()),
        compression_p95=float(np.percentile(np.maximum(1.0 - stretches[:, 1], 0.0), 95)),
    )
    return new, report


__all__ = ["ARAP_ITERATIONS", "FlattenReport", "flattened_pattern", "pattern_strain", "pattern_stretches", "vertex_of_uv"]
