"""What the drape did to a garment: stability, settling, contact with the body, stretch, drift."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from tailor_warp.mesh import grain_strain, principal_stretches
from tailor_warp.sim.intersections import body_crossings, self_intersections
from tailor_warp.sim.report import Check
from tailor_warp.sim.thresholds import Thresholds


def vertex_strain(faces: np.ndarray, strain: np.ndarray, n_vertices: int) -> np.ndarray:
    """Per-vertex strain (V,): the largest strain of the triangles around each vertex (for a heat map)."""
    out = np.full(n_vertices, -np.inf)
    for k in range(3):
        np.maximum.at(out, faces[:, k], strain)
    out[~np.isfinite(out)] = 0.0
    return out


@dataclass
class DrapeTiming:
    """Where the drape stands in time: what the settling checks read.

    ``settled_frame`` is where the stop rule found static equilibrium (None: never);
    ``gravity_ramp_frames`` the frames gravity took to reach full strength.
    """

    settled_frame: int | None
    gravity_ramp_frames: int


def surface_inside_percent(points: np.ndarray, faces: np.ndarray, body_sdf, count: int, depth: float, seed: int = 0) -> float:
    """Percent of ``count`` points sampled uniformly over the surface that lie more than ``depth`` inside the body."""
    mesh = trimesh.Trimesh(np.asarray(points, dtype=np.float64), np.asarray(faces), process=False)
    samples, _ = trimesh.sample.sample_surface(mesh, count, seed=seed)
    return 100.0 * float(np.mean(-body_sdf(samples) > depth))


def static_window(positions: np.ndarray, timing: DrapeTiming, frames: int) -> slice:
    """The frames the static checks measure: those after ``settled_frame`` (the stop rule's own
    frames excluded), else the last ``frames`` frames."""
    last = len(positions) - 1
    start = timing.settled_frame if timing.settled_frame is not None and timing.settled_frame < last else last - frames
    return slice(max(start, 0), last + 1)


def drape_checks(
    positions: np.ndarray,
    faces: np.ndarray,
    rest_corners: np.ndarray,
    max_speed: np.ndarray,
    kinetic_energy: np.ndarray,
    masses: np.ndarray,
    body_vertices: np.ndarray,
    body_faces: np.ndarray,
    body_sdf,
    thresholds: Thresholds,
    timing: DrapeTiming,
    verify_frames: int = 10,
    device: str = "cpu",
    pattern_axes: bool = False,
) -> tuple[list[Check], dict[str, float], np.ndarray]:
    """The checks on one garment's drape, extra metrics for the report, and its per-vertex strain.

    ``positions`` is (T + 1, V, 3) with frame 0 the shape given to the drape; ``rest_corners`` (F,
    3, 2) the pattern the strain is measured against; ``kinetic_energy`` (T,) per frame;
    ``body_sdf(points)`` returns signed distances to the body (negative inside). With
    ``pattern_axes`` (``rest_corners`` is a sewing pattern, u along the weft and v along the grain)
    the metrics split the strain into weft and grain stretch and shear (:func:`~tailor_warp.mesh.grain_strain`).
    """
    start, final = positions[0].astype(np.float64), positions[-1].astype(np.float64)
    finite = bool(np.isfinite(positions).all())
    frames = len(positions) - 1
    checks = [
        Check("non_finite", 0 if finite else 1, thresholds.non_finite, stage="drape", note="1 = a position became NaN/inf"),
        Check("max_speed", float(max_speed.max()) if finite else float("inf"), thresholds.max_speed, "m/s", stage="drape"),
        Check("full_gravity_frames", frames - timing.gravity_ramp_frames, thresholds.full_gravity_frames, "frames", stage="drape",
              note="frames simulated after the gravity ramp", at_least=True),
        Check("settled", 0 if timing.settled_frame is None else 1, 1, stage="drape", at_least=True,
              note="1 = static equilibrium held at full gravity" + (f", from frame {timing.settled_frame}" if timing.settled_frame else "")),
    ]
    metrics: dict[str, float] = {"frames": int(frames)}
    if not finite:
        return checks, metrics, np.zeros(len(start))

    diag0 = np.linalg.norm(np.ptp(start, axis=0))
    growth = float(np.linalg.norm(np.ptp(final, axis=0)) / max(diag0, 1e-12))
    window = static_window(positions, timing, verify_frames)
    steps = np.linalg.norm(np.diff(positions[window].astype(np.float64), axis=0), axis=2)  # (W, V)
    non_static = float((100.0 * (steps > thresholds.static_motion).mean(axis=1)).max()) if len(steps) else 100.0
    energy = kinetic_energy[window.start:] if window.start < len(kinetic_energy) else kinetic_energy[-1:]
    energy_per_kg = float(energy.max() / max(masses.sum(), 1e-12))
    depth = -body_sdf(final)
    stretches = principal_stretches(rest_corners, final[faces])
    strain = stretches[:, 0] - 1.0
    moved = np.linalg.norm(final - start, axis=1)
    crossings = (body_crossings(final, faces, body_vertices, body_faces, device)
                 + body_crossings(body_vertices, body_faces, final, faces, device))
    inside = surface_inside_percent(final, faces, body_sdf, thresholds.surface_samples, thresholds.surface_inside_depth)
    window_note = f"frames {window.start}-{window.stop - 1}"
    checks += [
        Check("extent_growth", growth, thresholds.extent_growth, "x", stage="drape", note="bounding-box diagonal, final / start"),
        Check("kinetic_energy", energy_per_kg, thresholds.kinetic_energy, "J/kg", stage="drape", note=f"peak over {window_note}"),
        Check("static_equilibrium", non_static, thresholds.non_static_percent, "% vertices", stage="drape",
              note=f"most moving > {thresholds.static_motion * 1000:g} mm in a frame of {window_note}"),
        Check("body_crossings", crossings, thresholds.body_crossings, "edges", stage="drape",
              note="cloth edges through body triangles + body edges through cloth triangles"),
        Check("penetration_depth", max(float(depth.max()), 0.0), thresholds.penetration_depth, "m", stage="drape", note="deepest vertex inside the body"),
        Check("surface_inside", inside, thresholds.surface_inside_percent, "% samples", stage="drape",
              note=f"of {thresholds.surface_samples} surface samples more than {thresholds.surface_inside_depth * 1000:g} mm inside the body"),
        Check("self_intersections", self_intersections(final, faces, device), thresholds.self_intersections, "crossings", stage="drape"),
        Check("peak_strain", float(strain.max()), thresholds.peak_strain, stage="drape", note="largest principal stretch - 1 against the pattern"),
        Check("strain_p95", float(np.percentile(strain, 95)), thresholds.strain_p95, stage="drape"),
        Check("drift_mean", float(moved.mean()), thresholds.drift_mean, "m", stage="drape", note="start -> draped"),
        Check("drift_max", float(moved.max()), thresholds.drift_max, "m", stage="drape"),
    ]
    metrics.update(
        vertices_inside_body=int(np.count_nonzero(depth > 0.0)),
        strain_mean=float(strain.mean()),
        # the checks count stretch; compression (how far the least principal stretch falls below 1)
        # is where the pattern is larger than the garment: a band compressed so sits loose
        compression_p95=float(np.percentile(np.maximum(1.0 - stretches[:, 1], 0.0), 95)),
        kinetic_energy_peak=float(kinetic_energy.max()),
    )
    if pattern_axes:  # what strain_p95 is made of: stretch along the weft and the grain, and shear
        weft, grain, shear = grain_strain(rest_corners, final[faces])
        metrics.update(weft_stretch_p95=float(np.percentile(weft, 95)), grain_stretch_p95=float(np.percentile(grain, 95)),
                       shear_p95_deg=float(np.percentile(shear, 95)))
    return checks, metrics, vertex_strain(faces, strain, len(start))
