"""The fit report: what the fit achieved, measured independently of the losses it minimized.

Penetration and blocking are counted on fresh surface samples in meters (signed distance by
libigl's winding number, blocking by the cylinder test in numpy); targets and the pass/fail
checks come from :mod:`tailor_warp.fit.verdict`; symmetry as the mean distance (mm) from each
sample's mirror image to its nearest sample (scipy's KD-tree); triangle quality from the corner
angles; a face counts as flipped when the fit folded it over an edge neighbour (normals opposed)
where the template was not folded.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import igl
import numpy as np
import trimesh
from scipy.spatial import cKDTree

from tailor_warp.fit.verdict import Check
from tailor_warp.mesh import edge_face_pairs


@dataclass
class TargetResult:
    """One measurement target before and after the fit, measured independently of the loss
    (:mod:`tailor_warp.fit.verdict`; lengths in meters, flare as a ratio): ``error_cm`` is the
    worst hem vertex's deviation or the worse cuff's error, ``spread_cm`` the hem's spread or the
    difference between the cuffs, ``parts`` each cuff's signed error (cm)."""

    kind: str
    source: str
    target: float
    before: float
    after: float
    error_cm: float
    spread_cm: float | None = None
    parts: dict[str, float] = field(default_factory=dict)


@dataclass
class FitReport:
    """Figures of one fit; ``to_dict()`` is what report.json stores under the garment's name."""

    template: str
    guidance: str
    vertices: int
    faces: int
    iterations: int
    seconds: float
    samples: int
    penetration_share: float  # of samples more than 2 mm inside the body
    penetration_max_mm: float
    penetration_share_before: float
    blocked_share: float  # of samples inside a blocking cylinder
    blocked_share_before: float
    symmetry_error_mm: float | None  # None when the spec does not ask for symmetric geometry
    min_angle_before_deg: float
    min_angle_after_deg: float
    flipped_faces: int  # folded over a neighbour by the fit
    folded_faces_before: int
    folded_faces_after: int
    cuda_graph: bool = False  # the iterations replayed one captured CUDA graph (tailor_warp.fit.graph)
    iterations_seconds: float = 0.0  # of ``seconds``, the iterations alone (no setup, no report)
    targets: list[TargetResult] = field(default_factory=list)
    final_losses: dict[str, float] = field(default_factory=dict)
    checks: list[Check] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        """Whether every check passed (a fit with no checks has not been judged, and fails)."""
        return bool(self.checks) and all(c.passed for c in self.checks)

    def failures(self) -> list[str]:
        """One line per failed check, naming it, its value and its limit."""
        return [c.line() for c in self.checks if not c.passed]

    def to_dict(self) -> dict[str, Any]:
        return {**dataclasses.asdict(self), "passed": self.passed, "failures": self.failures()}


def folded_faces(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Boolean (F,): the face's normal opposes an edge neighbour's (the surface folds over there)."""
    n = igl.per_face_normals(np.asarray(vertices, dtype=np.float64), np.asarray(faces, dtype=np.int64), np.zeros(3))
    pairs = edge_face_pairs(faces)
    opposed = pairs[(n[pairs[:, 0]] * n[pairs[:, 1]]).sum(1) < 0]
    folded = np.zeros(len(faces), dtype=bool)
    folded[opposed.ravel()] = True
    return folded


def flipped_faces(before: np.ndarray, after: np.ndarray, faces: np.ndarray) -> int:
    """Faces the fit flipped over a neighbour: folded after the fit and not before.

    Counting normals that turned is not enough: the fit also unfolds creases the template came
    with (turning those faces by more than 90 degrees, rightly).
    """
    return int((folded_faces(after, faces) & ~folded_faces(before, faces)).sum())


def inside_cylinders(points: np.ndarray, ends: np.ndarray, directions: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Boolean (N,): the point is inside at least one semi-infinite cylinder."""
    inside = np.zeros(len(points), dtype=bool)
    for e, d, r in zip(ends, directions, radii):
        rel = points - e
        t = rel @ d
        radial = np.linalg.norm(rel - t[:, None] * d, axis=1)
        inside |= (t > 0) & (radial < r)
    return inside


def mirror_error_mm(points: np.ndarray) -> float:
    """Mean distance (mm) from each point's mirror image across x = 0 to the nearest point."""
    mirrored = points * np.array([-1.0, 1.0, 1.0])
    distance, _ = cKDTree(points).query(mirrored)
    return float(distance.mean() * 1000.0)


def area_samples(vertices: np.ndarray, faces: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` points drawn uniformly by area on the mesh (trimesh; independent of the Warp sampler)."""
    points, _ = trimesh.sample.sample_surface(trimesh.Trimesh(vertices, faces, process=False), n, seed=rng)
    return points
