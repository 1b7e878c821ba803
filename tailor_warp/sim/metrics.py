"""What the drape did to a garment: stability, settling, contact with the body, stretch, drift."""

from __future__ import annotations

import numpy as np

from tailor_warp.sim.intersections import body_crossings, self_intersections
from tailor_warp.sim.report import Check
from tailor_warp.sim.thresholds import Thresholds


def triangle_strain(rest: np.ndarray, deformed: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Largest principal stretch minus one (F,) of each triangle, from its deformation gradient.

    Each rest triangle gets a 2D orthonormal frame; ``F = [d1 d2] Dm^-1`` maps it onto the deformed
    edges (3 x 2), and its largest singular value is the stretch along the most stretched direction.
    """
    r = rest[faces]
    d = deformed[faces]
    e1, e2 = r[:, 1] - r[:, 0], r[:, 2] - r[:, 0]
    u = e1 / np.linalg.norm(e1, axis=1, keepdims=True)
    n = np.cross(e1, e2)
    w = np.cross(n / np.linalg.norm(n, axis=1, keepdims=True), u)
    dm = np.stack([np.stack([np.einsum("ij,ij->i", e1, u), np.einsum("ij,ij->i", e2, u)], -1),
                   np.stack([np.einsum("ij,ij->i", e1, w), np.einsum("ij,ij->i", e2, w)], -1)], 1)  # (F, 2, 2)
    ds = np.stack([d[:, 1] - d[:, 0], d[:, 2] - d[:, 0]], axis=-1)  # (F, 3, 2)
    deformation = ds @ np.linalg.inv(dm)
    return np.linalg.svd(deformation, compute_uv=False)[:, 0] - 1.0


def vertex_strain(faces: np.ndarray, strain: np.ndarray, n_vertices: int) -> np.ndarray:
    """Per-vertex strain (V,): the largest strain of the triangles around each vertex (for a heat map)."""
    out = np.full(n_vertices, -np.inf)
    for k in range(3):
        np.maximum.at(out, faces[:, k], strain)
    out[~np.isfinite(out)] = 0.0
    return out


def drape_checks(
    positions: np.ndarray,
    faces: np.ndarray,
    max_speed: np.ndarray,
    kinetic_energy: np.ndarray,
    masses: np.ndarray,
    body_vertices: np.ndarray,
    body_faces: np.ndarray,
    body_sdf,
    thresholds: Thresholds,
    device: str = "cpu",
) -> tuple[list[Check], dict[str, float], np.ndarray]:
    """The checks on one garment's drape, extra metrics for the report, and its per-vertex strain.

    ``positions`` is (T + 1, V, 3) with frame 0 the fitted shape; ``body_sdf(points)`` returns signed
    distances to the body (negative inside).
    """
    rest, final = positions[0].astype(np.float64), positions[-1].astype(np.float64)
    finite = bool(np.isfinite(positions).all())
    checks = [
        Check("non_finite", 0 if finite else 1, thresholds.non_finite, stage="drape", note="1 = a position became NaN/inf"),
        Check("max_speed", float(max_speed.max()) if finite else float("inf"), thresholds.max_speed, "m/s", stage="drape"),
    ]
    metrics: dict[str, float] = {"frames": int(len(positions) - 1)}
    if not finite:
        return checks, metrics, np.zeros(len(rest))

    diag0 = np.linalg.norm(np.ptp(rest, axis=0))
    growth = float(np.linalg.norm(np.ptp(final, axis=0)) / max(diag0, 1e-12))
    energy_per_kg = float(kinetic_energy[-1] / max(masses.sum(), 1e-12))
    step = np.linalg.norm(positions[-1].astype(np.float64) - positions[-2], axis=1) if len(positions) > 1 else np.zeros(len(rest))
    non_static = 100.0 * float(np.mean(step > thresholds.static_motion))
    depth = -body_sdf(final)
    strain = triangle_strain(rest, final, faces)
    moved = np.linalg.norm(final - rest, axis=1)
    checks += [
        Check("extent_growth", growth, thresholds.extent_growth, "x", stage="drape", note="bounding-box diagonal, final / fitted"),
        Check("kinetic_energy", energy_per_kg, thresholds.kinetic_energy, "J/kg", stage="drape", note="last frame"),
        Check("static_equilibrium", non_static, thresholds.non_static_percent, "% vertices", stage="drape",
              note=f"moving > {thresholds.static_motion * 1000:g} mm in the last frame"),
        Check("body_crossings", body_crossings(final, faces, body_vertices, body_faces, device), thresholds.body_crossings, "edges", stage="drape"),
        Check("penetration_depth", max(float(depth.max()), 0.0), thresholds.penetration_depth, "m", stage="drape", note="deepest vertex inside the body"),
        Check("self_intersections", self_intersections(final, faces, device), thresholds.self_intersections, "crossings", stage="drape"),
        Check("peak_strain", float(strain.max()), thresholds.peak_strain, stage="drape", note="largest principal stretch - 1"),
        Check("strain_p95", float(np.percentile(strain, 95)), thresholds.strain_p95, stage="drape"),
        Check("drift_mean", float(moved.mean()), thresholds.drift_mean, "m", stage="drape", note="fitted -> draped"),
        Check("drift_max", float(moved.max()), thresholds.drift_max, "m", stage="drape"),
    ]
    metrics.update(
        vertices_inside_body=int(np.count_nonzero(depth > 0.0)),
        strain_mean=float(strain.mean()),
        kinetic_energy_peak=float(kinetic_energy.max()),
    )
    return checks, metrics, vertex_strain(faces, strain, len(rest))
