"""The sewing pattern flattened again from a fitted garment, so pattern and 3D shape agree.

The fit moves a garment's vertices, not its pattern: afterwards the template pattern no longer
sews the fitted shape (a drape resting on it would pull the garment back toward the template).
Each panel is therefore flattened anew from its fitted triangles, first alone with libigl's ARAP
parametrisation started from the panel's previous pattern coordinates (so the grain keeps its
direction and a panel never flips), then all panels together (:func:`sewn_arap`), and each is
rotated back onto its previous coordinates (ARAP leaves rotation free).

The joint solve adds what no per-panel parametrisation has: sewn edges must have the same length
on both sides, or sewing would gather one panel onto the other, so the two sides of every sewn
edge are pulled to one length (the mean of theirs) while the triangles keep their shapes. And a
pattern may be larger than the fitted shape, not smaller: cloth takes up extra fabric in folds at
no cost, while a pattern smaller than the shape it must cover is stretch. Each pattern triangle's
target is therefore the fitted triangle enlarged by up to ``slack`` in any direction, never
shrunk, so a doubly curved panel (a skirt over the hips, a bodice over the bust) is cut with
ease where a flat piece cannot follow it instead of being stretched onto it.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import igl
import numpy as np
from scipy.sparse import coo_matrix, diags, identity
from scipy.sparse.linalg import factorized

from tailor_warp.errors import check_range
from tailor_warp.mesh import triangle_strain
from tailor_warp.sewing import SeamEdges, garment_seams, seam_length_mismatch
from tailor_warp.types import Garment

ARAP_ITERATIONS = 20  # local-global sweeps of each panel alone: a start for the joint solve, which refines it
SEWN_ITERATIONS = 40  # accelerated sweeps of the joint solve with the seams
ANDERSON_DEPTH = 5  # earlier steps the joint solve's acceleration combines
# a sewn edge's length error weighs as much as the same relative shape error of this many triangles:
# enough to hold both sides within micrometres without stiffening the solve
SEAM_WEIGHT = 1000.0
PATTERN_SLACK = 0.05  # how much larger than its 3D triangle a pattern triangle may be: ease the fabric takes up in folds


@dataclass
class FlattenReport:
    """How the re-flattened pattern compares with the one before it and with the fitted shape.

    ``area_change`` is each panel's area against the previous pattern (new / old - 1);
    ``seam_mismatch_*`` are |side a - side b| over the sewn edges [m]; ``strain_*`` is the fitted
    mesh's largest principal stretch - 1 against the new pattern, per triangle.
    """

    area_change: dict[str, float]
    seam_mismatch_max: float
    seam_mismatch_total: float
    strain_p95: float
    strain_peak: float

    def to_dict(self) -> dict:
        return asdict(self)


def vertex_of_uv(faces: np.ndarray, uv_faces: np.ndarray, n_uv: int) -> np.ndarray:
    """The 3D vertex (n_uv,) every pattern point is sewn into."""
    out = np.full(n_uv, -1, dtype=np.int64)
    out[np.asarray(uv_faces).ravel()] = np.asarray(faces).ravel()
    return out


def pattern_strain(vertices: np.ndarray, faces: np.ndarray, uv_faces: np.ndarray, pattern_uv: np.ndarray) -> np.ndarray:
    """Largest principal stretch - 1 (F,) of each 3D triangle against its flat pattern triangle."""
    rest = np.column_stack([np.asarray(pattern_uv, dtype=np.float64), np.zeros(len(pattern_uv))])
    deformed = np.asarray(vertices, dtype=np.float64)[vertex_of_uv(faces, uv_faces, len(pattern_uv))]
    return triangle_strain(rest, deformed, np.asarray(uv_faces))


def _panel_areas(pattern_uv: np.ndarray, uv_faces: np.ndarray, panel_of_face: np.ndarray, n_panels: int) -> np.ndarray:
    p = pattern_uv[uv_faces]
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    area = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    return np.bincount(panel_of_face, weights=area, minlength=n_panels)


def _arap(points3d: np.ndarray, faces: np.ndarray, start: np.ndarray) -> np.ndarray:
    """libigl's ARAP parametrisation of one panel, started from ``start`` with its first point held."""
    data = igl.ARAPData()
    data.max_iter = ARAP_ITERATIONS
    igl.arap_precomputation(points3d, faces, 2, np.array([0], dtype=np.int32), data)
    return igl.arap_solve(np.ascontiguousarray(start[:1], dtype=np.float64), data, np.ascontiguousarray(start, dtype=np.float64))


def _rotated_onto(moving: np.ndarray, target: np.ndarray) -> np.ndarray:
    """``moving`` rotated and translated (no reflection, no scale) onto ``target`` in least squares."""
    mc, tc = moving.mean(axis=0), target.mean(axis=0)
    u, _, vt = np.linalg.svd((moving - mc).T @ (target - tc))
    r = u @ vt
    if np.linalg.det(r) < 0:
        u[:, -1] *= -1
        r = u @ vt
    return (moving - mc) @ r + tc


def _local_frames(points3d: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each 3D triangle's area (F,) and the gradients (F, 3, 2) of its corners' hat functions in
    an orthonormal frame of its plane: a map ``u`` of the corners has Jacobian ``sum_k u_k g_k^T``."""
    p = points3d[faces]
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    n = np.cross(e1, e2)
    area = 0.5 * np.linalg.norm(n, axis=1)
    x = e1 / np.linalg.norm(e1, axis=1, keepdims=True)
    y = np.cross(n / (2.0 * area[:, None]), x)
    edges = np.stack([np.stack([np.einsum("ij,ij->i", e, x), np.einsum("ij,ij->i", e, y)], -1) for e in (e1, e2)], 1)
    g12 = np.transpose(np.linalg.inv(edges), (0, 2, 1))  # g_k . e_j = delta_kj: the columns of edges^-1
    return area, np.concatenate([-(g12[:, :1] + g12[:, 1:]), g12], axis=1)


def _rotation(angle: np.ndarray) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)


def _slack_targets(jacobian: np.ndarray, slack: float) -> np.ndarray:
    """The closest matrices (F, 2, 2) to ``jacobian`` (3D frame -> pattern) with positive
    determinant and singular values in [1, 1 + slack]: a rotation where slack is 0 (ARAP's local
    step), else a pattern up to ``slack`` larger than the 3D triangle in any direction but never
    smaller. The SVD of a 2 x 2 matrix in closed form, ``J = R(phi) diag(s1, s2) R(theta)`` with
    ``s2`` negative for a reflection (Blinn), so a reflected triangle's target turns its smaller axis."""
    e = 0.5 * (jacobian[:, 0, 0] + jacobian[:, 1, 1])
    f = 0.5 * (jacobian[:, 0, 0] - jacobian[:, 1, 1])
    g = 0.5 * (jacobian[:, 1, 0] + jacobian[:, 0, 1])
    h = 0.5 * (jacobian[:, 1, 0] - jacobian[:, 0, 1])
    q, r = np.hypot(e, h), np.hypot(f, g)
    a1, a2 = np.arctan2(g, f), np.arctan2(h, e)
    scale = np.clip(np.stack([q + r, q - r], -1), 1.0, 1.0 + slack)
    return _rotation(0.5 * (a2 + a1)) @ (scale[:, :, None] * _rotation(0.5 * (a2 - a1)))


def sewn_arap(points: np.ndarray, uv_faces: np.ndarray, start: np.ndarray, seams: SeamEdges, slack: float,
               iterations: int) -> np.ndarray:
    """All panels flattened together (local/global, Liu et al. 2008), started from ``start``
    (T, 2): each pattern triangle as close as it can be to its 3D triangle (up to ``slack``
    larger), and the two sides of every sewn edge pulled to one length, the mean of theirs."""
    area, grads = _local_frames(points, uv_faces)
    f, n = len(uv_faces), len(start)
    rows = np.arange(2 * f).reshape(f, 2)  # row 2t + d: the d-th frame component of triangle t's Jacobian
    grad = coo_matrix((grads.transpose(0, 2, 1).ravel(), (np.repeat(rows, 3, axis=1).ravel(),
                       np.tile(uv_faces, (1, 2)).ravel())), shape=(2 * f, n)).tocsr()
    weight = np.repeat(area, 2)
    sides = np.concatenate([seams.a, seams.b])  # side a of every sewn edge, then side b
    side_rows = np.arange(len(sides))
    difference = coo_matrix((np.concatenate([-np.ones(len(sides)), np.ones(len(sides))]),
                             (np.concatenate([side_rows, side_rows]), np.concatenate([sides[:, 0], sides[:, 1]]))),
                            shape=(len(sides), n)).tocsr()  # each side's edge vector
    edge_squared = np.mean(np.sum((points[uv_faces[:, 1]] - points[uv_faces[:, 0]]) ** 2, axis=1))
    seam_weight = SEAM_WEIGHT * area.mean() / max(edge_squared, 1e-12)
    stiffness = grad.T @ diags(weight) @ grad + seam_weight * difference.T @ difference
    # a pull towards the last iterate pins each panel's free translation (a singular system loses
    # it to round-off) and leaves the fixed point where it is
    regular = 1e-4 * float(stiffness.diagonal().mean())
    system = (stiffness + regular * identity(n)).tocsc()
    solve = factorized(system)
    n_edges = len(seams.a)

    def local_step(uv: np.ndarray) -> tuple[float, np.ndarray]:
        """The energy ``uv`` leaves against its own targets (each triangle's :func:`_slack_targets`,
        each sewn edge at the mean length of its two sides, in its own direction), and the
        global step's right-hand side for those targets."""
        jacobian = np.einsum("fkc,fkd->fcd", uv[uv_faces], grads)  # (F, 2 pattern, 2 frame)
        targets = _slack_targets(jacobian, slack).transpose(0, 2, 1).reshape(-1, 2)  # rows as grad's
        edge = difference @ uv
        length = np.linalg.norm(edge, axis=1)
        common = np.tile(0.5 * (length[:n_edges] + length[n_edges:]), 2)
        edge_target = edge / np.maximum(length, 1e-12)[:, None] * common[:, None]
        energy = np.sum(weight[:, None] * (grad @ uv - targets) ** 2) + seam_weight * np.sum((edge - edge_target) ** 2)
        return float(energy), grad.T @ (weight[:, None] * targets) + seam_weight * (difference.T @ edge_target)

    def global_step(uv: np.ndarray, rhs: np.ndarray) -> np.ndarray:
        rhs = rhs + regular * uv
        return np.column_stack([solve(rhs[:, 0]), solve(rhs[:, 1])])

    # local/global converges slowly on garments of 10^4 triangles: Anderson acceleration over the
    # last ANDERSON_DEPTH steps, kept only where it lowers the energy (Peng et al. 2018), does in
    # 40 sweeps better than 100 plain ones
    uv = np.array(start, dtype=np.float64)
    energy, rhs = local_step(uv)
    steps, residuals = [], []
    for _ in range(iterations):
        step = global_step(uv, rhs)
        steps.append(step.ravel())
        residuals.append(step.ravel() - uv.ravel())
        candidate = step
        if len(steps) > 1:
            d_residual = np.diff(np.array(residuals[-ANDERSON_DEPTH - 1:]), axis=0).T
            d_step = np.diff(np.array(steps[-ANDERSON_DEPTH - 1:]), axis=0).T
            theta = np.linalg.lstsq(d_residual, residuals[-1], rcond=None)[0]
            candidate = (steps[-1] - d_step @ theta).reshape(uv.shape)
        candidate_energy, candidate_rhs = local_step(candidate)
        if candidate is not step and candidate_energy >= energy:  # the plain step always lowers it
            candidate, (candidate_energy, candidate_rhs) = step, local_step(step)
            steps, residuals = steps[-1:], residuals[-1:]
        uv, energy, rhs = candidate, candidate_energy, candidate_rhs
    return uv


def flattened_pattern(garment: Garment, template: np.ndarray | None = None, slack: float = PATTERN_SLACK) -> tuple[np.ndarray, FlattenReport]:
    """The pattern (T, 2) [m] flattened from ``garment.vertices``, and how it compares.

    ``garment.pattern_uv`` is the previous pattern: the start of every panel's solve and the
    orientation it keeps. ``template`` is the pattern the panel areas are compared with (default:
    the previous pattern). ``slack``: how much larger than the 3D shape a pattern triangle may be.
    """
    if garment.pattern_uv is None:
        raise ValueError(f"garment {garment.name!r} has no pattern to flatten again")
    check_range("flatten", "slack", slack, 0.0, 0.2)
    old = np.asarray(garment.pattern_uv, dtype=np.float64)
    uv_faces = np.asarray(garment.uv_faces, dtype=np.int64)
    points = np.asarray(garment.vertices, dtype=np.float64)[vertex_of_uv(garment.faces, uv_faces, len(old))]
    panels = [np.unique(uv_faces[garment.panel_of_face == p]) for p in range(len(garment.panels))]
    free = old.copy()
    for p, used in enumerate(panels):
        if len(used) == 0:
            continue
        faces = np.searchsorted(used, uv_faces[garment.panel_of_face == p])
        pts = np.ascontiguousarray(points[used])
        free[used] = _rotated_onto(_arap(pts, faces, old[used]), old[used])
    seams = garment_seams(garment)
    new = sewn_arap(points, uv_faces, free, seams, slack, SEWN_ITERATIONS)
    for used in panels:
        if len(used):
            new[used] = _rotated_onto(new[used], old[used])
    strain = pattern_strain(garment.vertices, garment.faces, uv_faces, new)
    reference = old if template is None else np.asarray(template, dtype=np.float64)
    before = _panel_areas(reference, uv_faces, garment.panel_of_face, len(garment.panels))
    after = _panel_areas(new, uv_faces, garment.panel_of_face, len(garment.panels))
    mismatch = seam_length_mismatch(new, seams)
    report = FlattenReport(
        area_change={name: float(a / b - 1.0) for name, a, b in zip(garment.panels, after, before) if b > 0},
        seam_mismatch_max=float(mismatch.max()) if len(mismatch) else 0.0,
        seam_mismatch_total=float(mismatch.sum()),
        strain_p95=float(np.percentile(strain, 95)),
        strain_peak=float(strain.max()),
    )
    return new, report


__all__ = ["ARAP_ITERATIONS", "PATTERN_SLACK", "FlattenReport", "flattened_pattern", "pattern_strain", "sewn_arap", "vertex_of_uv"]
