"""The data that stages hand each other: plain numpy arrays in small dataclasses.

Conventions (docs/ARCHITECTURE.md): meters, Y up, the body faces +Z, X lateral, symmetry plane x = 0, feet on
y = 0. Transforms are 4x4 column-vector matrices (``p_world = T @ [p, 1]``, translation in
``T[:3, 3]``); the USD writers transpose them into USD's row-vector ``Matrix4d``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tailor_warp.spec import BodySpec, HairSpec

# The skeleton joint the head hangs from: hair is rigid-bound to it, the scalp is what it skins.
HEAD_JOINT = "head"


@dataclass
class Skeleton:
    """A joint hierarchy in its rest pose.

    ``joint_names[i]`` is the joint's own name; ``parents[i]`` is its parent's index (-1 for the
    root) and always smaller than ``i``. ``rest_world[i]`` is the joint's world transform at rest
    (the bind pose).
    """

    joint_names: list[str]
    parents: np.ndarray  # (J,) int
    rest_world: np.ndarray  # (J, 4, 4) float64


@dataclass
class Body:
    """A rest-pose body mesh with its rig, landmarks and measurements.

    ``uv``/``uv_faces`` are face-varying texture coordinates: corner ``k`` of face ``f`` uses
    ``uv[uv_faces[f, k]]``. Skinning: vertex ``v`` follows joints ``skin_joints[v]`` with weights
    ``skin_weights[v]`` (rows sum to 1). Landmarks are named points in meters (see
    ``tailor_warp.body.landmarks``); ``scalp`` lists the vertex indices where hair may grow.
    Measurements are in meters (heights, lengths, circumferences).
    """

    vertices: np.ndarray  # (V, 3) float64
    faces: np.ndarray  # (F, 3) int32
    uv: np.ndarray  # (T, 2) float32
    uv_faces: np.ndarray  # (F, 3) int32
    skeleton: Skeleton
    skin_joints: np.ndarray  # (V, K) int32
    skin_weights: np.ndarray  # (V, K) float32
    landmarks: dict[str, np.ndarray]
    scalp: np.ndarray  # (S,) int32 vertex indices
    measurements: dict[str, float]
    phenotypes: dict[str, float]  # the Anny phenotypes actually used, after mapping human inputs
    spec: BodySpec = field(default_factory=BodySpec)


@dataclass
class Garment:
    """A garment mesh built from a sewing pattern (or imported), in the body's frame.

    ``uv``/``uv_faces`` are face-varying, laid out as the flattened pattern. ``panel_of_face``
    names each face's panel by index into ``panels``. ``boundaries`` maps a label (``hem``,
    ``neck``, ``cuff_left``, ``waist``...) to its closed vertex loops. ``mirror[v]`` is the vertex
    that ``v`` maps to under x -> -x, or -1 where the garment is not symmetric there.

    ``pattern_uv`` is the sewing pattern the garment is sewn from: each uv point's panel
    coordinates in meters (grain along the second axis), indexed by ``uv_faces`` like ``uv``; the
    panels' outlines and seams follow from it (:mod:`tailor_warp.sewing`). ``None`` for a
    mesh that has no pattern. ``fitted_vertices`` keeps the fitted shape once a settle drape has
    replaced ``vertices`` with the garment as it hangs.
    """

    name: str
    template: str
    category: str  # "upper" | "lower" | "full"
    vertices: np.ndarray  # (V, 3) float64
    faces: np.ndarray  # (F, 3) int32
    uv: np.ndarray  # (T, 2) float32
    uv_faces: np.ndarray  # (F, 3) int32
    panels: list[str]
    panel_of_face: np.ndarray  # (F,) int32
    boundaries: dict[str, list[np.ndarray]]
    mirror: np.ndarray  # (V,) int32
    skin_joints: np.ndarray  # (V, K) int32
    skin_weights: np.ndarray  # (V, K) float32
    fabric: str = "cotton"
    design: dict[str, float | str] = field(default_factory=dict)
    pattern_uv: np.ndarray | None = None  # (T, 2) float64 meters
    fitted_vertices: np.ndarray | None = None  # (V, 3) float64


@dataclass
class Groom:
    """One set of strands that share points per strand and purpose (one USD BasisCurves prim).

    ``lengths`` are the straightened lengths each strand was grown to (its target); ``melanin``
    and ``melanin_redness`` are per strand, ``widths`` per point along every strand (tapered).
    """

    name: str
    points: np.ndarray  # (S, P, 3) float32
    lengths: np.ndarray  # (S,) float32
    root_faces: np.ndarray  # (S,) int64 body triangles the roots lie on
    widths: np.ndarray  # (P,) float32
    color_rgb: tuple[float, float, float]
    melanin: np.ndarray  # (S,) float32
    melanin_redness: np.ndarray  # (S,) float32
    purpose: str = "render"  # "render" or "guide"
    joint: str = HEAD_JOINT
    region: str = "scalp"

    @property
    def strands(self) -> int:
        return int(self.points.shape[0])

    @property
    def points_per_strand(self) -> int:
        return int(self.points.shape[1])


@dataclass
class Hair:
    """Every groom of one avatar, with what it was grown from and how long it took."""

    spec: HairSpec
    style: str
    density: str
    seed: int
    device: str
    grooms: list[Groom] = field(default_factory=list)
    seconds: float = 0.0
    penetration_m: float = 0.0  # deepest strand point inside the body (kernels.collision's signed distance)
    phases: dict[str, float] = field(default_factory=dict)  # seconds per phase (see the module docstring)

    def groom(self, name: str) -> Groom | None:
        return next((g for g in self.grooms if g.name == name), None)

    def figures(self) -> dict:
        """What report.json records: strands and points of the render grooms, seconds, device."""
        render = [g for g in self.grooms if g.purpose == "render"]
        return {
            "style": self.style,
            "length": self.spec.length,
            "facial_hair": self.spec.facial_hair,
            "density": self.density,
            "strands": int(sum(g.strands for g in render)),
            "points": int(sum(g.strands * g.points_per_strand for g in render)),
            "guides": int(sum(g.strands for g in self.grooms if g.purpose == "guide")),
            "grooms": {g.name: {"strands": g.strands, "points_per_strand": g.points_per_strand} for g in self.grooms},
            "seconds": round(self.seconds, 3),
            "phases": {name: round(seconds, 3) for name, seconds in self.phases.items()},
            "device": self.device,
            "penetration_mm": round(1e3 * self.penetration_m, 3),
        }
