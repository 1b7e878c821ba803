"""Checks on a garment mesh before it is simulated: can Newton take it, and is it sound at rest?"""

from __future__ import annotations

import warnings

import igl
import numpy as np

from tailor_warp.sim.intersections import self_intersections
from tailor_warp.sim.report import Check
from tailor_warp.sim.thresholds import Thresholds


def newton_mesh_issues(vertices: np.ndarray, faces: np.ndarray, thresholds: Thresholds) -> list[str]:
    """The problems Newton's ``validate_triangle_mesh`` reports (it warns; we collect the lines)."""
    from newton.utils import validate_triangle_mesh

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        validate_triangle_mesh(
            vertices, faces, min_area=thresholds.min_triangle_area, max_aspect_ratio=thresholds.max_aspect_ratio
        )
    lines = [line.strip(" -") for w in caught for line in str(w.message).splitlines()[1:]]
    return [line for line in lines if line and not line.startswith("Consider")]


def triangle_areas_and_aspects(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-triangle area [m^2] and aspect ratio (longest edge / shortest altitude)."""
    p = vertices[faces]
    edges = np.linalg.norm(p - np.roll(p, -1, axis=1), axis=2)
    area = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    longest = edges.max(axis=1)
    altitude = 2.0 * area / np.maximum(longest, 1e-30)
    return area, longest / np.maximum(altitude, 1e-30)


def non_manifold_edges(faces: np.ndarray) -> int:
    """Number of undirected edges shared by more than two triangles."""
    _, _, edge_of, _, _ = igl.unique_edge_map(np.asarray(faces, dtype=np.int64))
    return int(np.count_nonzero(np.bincount(edge_of) > 2))


def mesh_checks(vertices: np.ndarray, faces: np.ndarray, thresholds: Thresholds, device: str = "cpu") -> tuple[list[Check], list[str]]:
    """The pre-simulation checks of one garment mesh, and Newton's own messages about it."""
    issues = newton_mesh_issues(vertices, faces, thresholds)
    area, aspect = triangle_areas_and_aspects(vertices, faces)
    degenerate = area < thresholds.min_triangle_area
    slivers = (aspect > thresholds.max_aspect_ratio) & ~degenerate
    checks = [
        Check("newton_mesh_issues", len(issues), thresholds.newton_mesh_issues, "issues", note="; ".join(issues)),
        Check("non_manifold_edges", non_manifold_edges(faces), thresholds.non_manifold_edges, "edges"),
        Check("degenerate_triangles", int(degenerate.sum()), thresholds.degenerate_triangles, "triangles",
              note=f"area < {thresholds.min_triangle_area:g} m^2"),
        Check("sliver_triangles", int(slivers.sum()), thresholds.sliver_triangles, "triangles",
              note=f"aspect > {thresholds.max_aspect_ratio:g}"),
    ]
    # crossings are only meaningful on a mesh whose triangles are real triangles
    if not degenerate.any():
        checks.append(Check("rest_self_intersections", self_intersections(vertices, faces, device), thresholds.rest_self_intersections, "crossings"))
    return checks, issues
