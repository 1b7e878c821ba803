"""Garments in a pose: the posed-penetration check, and the kinematic pose sequence simcheck drapes through.

The check is measured apart from the code it judges (``garments/skinning.py`` transfers the weights
and :mod:`tailor_warp.posing` poses with our own numpy skinning): body and garment are posed by
UsdSkel's own linear blend skinning (``UsdSkel.ConcatJointTransforms`` from the pose's local
joint transforms, then ``UsdSkel.SkinPointsLBS``), and insideness is libigl's winding-number
signed distance to the posed body.

Where the posed body intersects itself (a lowered arm sinking into a heavy torso, the thighs
pressed together) no cloth between the two skins can be outside both, so those garment vertices
are not counted (the issue's "except where the body itself intersects"). The rule: a body vertex
is *self-intersecting* when the point :data:`SELF_PROBE_M` out along its normal is inside the posed
body (winding number above 1/2: that skin lies inside, or within a millimetre of, another body
part); a garment vertex is *excluded* when its closest point on the posed body lies within
:data:`SELF_REACH_M` of a self-intersecting vertex (cloth caught in the crease where skin meets
skin, within about one garment edge of the contact). The excluded share is reported beside the
result, so the rule cannot hide a garment: it only ever drops vertices at body contacts.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from tailor_warp.types import Body, Garment, Skeleton

# a garment vertex more than this inside the posed body counts as penetrating (the 2 mm)
INSIDE_DEPTH_M = 0.002
# the limit: at most this share of a garment's vertices penetrating in any test pose
INSIDE_FRACTION_LIMIT = 0.005
SELF_PROBE_M = 0.001
SELF_REACH_M = 0.02
# simcheck --pose: the body reaches the pose over this many frames (2/3 s at 60 fps), before the
# earliest frame a drape may settle (55), so the checks always read the cloth in the whole pose
POSE_FRAMES = 40


@dataclass(frozen=True)
class PosedPenetration:
    """One garment in one pose: shares of its vertices (0-1) and the deepest counted one [m]."""

    inside: float  # more than INSIDE_DEPTH_M inside the posed body, excluded vertices not counted
    excluded: float  # closest body point in a self-intersecting region of the posed body
    deepest: float  # deepest counted vertex inside the body (0 when none is)

    @property
    def passed(self) -> bool:
        return self.inside <= INSIDE_FRACTION_LIMIT


def usdskel_skinned_points(
    skeleton: Skeleton, rotations: np.ndarray, points: np.ndarray, joints: np.ndarray, weights: np.ndarray
) -> np.ndarray:
    """``points`` (N, 3) skinned by UsdSkel to the pose given as per-joint local ``rotations`` (J, 3, 3).

    The pose's local transforms are the rest local transforms turned by each joint's rotation
    (the SkelAnimation convention of :mod:`tailor_warp.posing`); everything from there,
    joint concatenation, bind inverses and the blend, is UsdSkel's.
    """
    from pxr import Gf, UsdSkel, Vt

    def row_major(matrix: np.ndarray) -> Gf.Matrix4d:  # our column-vector 4x4 to USD's row-vector Matrix4d
        return Gf.Matrix4d(*np.asarray(matrix, dtype=np.float64).T.ravel().tolist())

    bind = [row_major(m) for m in skeleton.rest_world]
    parents = [int(p) for p in skeleton.parents]
    local = []
    for j, parent in enumerate(parents):
        rest = bind[j] if parent < 0 else bind[j] * bind[parent].GetInverse()
        turn = np.eye(4)
        turn[:3, :3] = rotations[j]
        local.append(row_major(turn) * rest)  # row vectors: the rotation acts first, in the joint's frame
    world = UsdSkel.ConcatJointTransforms(UsdSkel.Topology(Vt.IntArray(parents)), Vt.Matrix4dArray(local))
    skinning = Vt.Matrix4dArray([b.GetInverse() * w for b, w in zip(bind, world)])
    out = Vt.Vec3fArray.FromNumpy(np.asarray(points, dtype=np.float32))
    influences = joints.shape[1]
    ok = UsdSkel.SkinPointsLBS(Gf.Matrix4d(1.0), skinning, Vt.IntArray(np.asarray(joints, dtype=np.int32).ravel().tolist()),
                               Vt.FloatArray(np.asarray(weights, dtype=np.float32).ravel().tolist()), influences, out)
    if not ok:
        raise RuntimeError("UsdSkel.SkinPointsLBS refused the skinning data")
    return np.asarray(out, dtype=np.float64)


def self_intersecting(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(V,) bool: body vertices whose skin lies inside (or within SELF_PROBE_M of) another part of the body."""
    import igl

    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    normals = np.nan_to_num(igl.per_vertex_normals(vertices, faces))
    return igl.winding_number(vertices, faces, vertices + SELF_PROBE_M * normals) > 0.5


def posed_penetration(body_vertices: np.ndarray, body_faces: np.ndarray, points: np.ndarray) -> PosedPenetration:
    """How far garment ``points`` lie inside the posed body (``body_vertices``, ``body_faces``), per the module's rule."""
    import igl
    from scipy.spatial import cKDTree

    body_vertices = np.asarray(body_vertices, dtype=np.float64)
    faces = np.asarray(body_faces, dtype=np.int64)
    signed, _, closest, _ = igl.signed_distance(np.asarray(points, dtype=np.float64), body_vertices, faces,
                                                sign_type=igl.SIGNED_DISTANCE_TYPE_WINDING_NUMBER)
    crossing = self_intersecting(body_vertices, faces)
    excluded = np.zeros(len(signed), dtype=bool)
    if crossing.any():
        distance, _ = cKDTree(body_vertices[crossing]).query(closest, distance_upper_bound=SELF_REACH_M)
        excluded = np.isfinite(distance)
    counted = (signed < -INSIDE_DEPTH_M) & ~excluded
    deepest = float(-signed[counted].min()) if counted.any() else 0.0
    return PosedPenetration(float(counted.mean()), float(excluded.mean()), deepest)


def garment_in_pose(body: Body, garment: Garment, rotations: np.ndarray) -> PosedPenetration:
    """:func:`posed_penetration` of ``garment`` skinned with its own weights, body and garment posed by UsdSkel."""
    posed_body = usdskel_skinned_points(body.skeleton, rotations, body.vertices, body.skin_joints, body.skin_weights)
    cloth = usdskel_skinned_points(body.skeleton, rotations, garment.vertices, garment.skin_joints, garment.skin_weights)
    return posed_penetration(posed_body, body.faces, cloth)


def pose_sequence(body: Body, pose: str, frames: int) -> Callable[[float], np.ndarray]:
    """The body's vertices at drape fraction ``s`` of ``frames``: rest to ``pose`` over the first POSE_FRAMES, then held.

    The amount grows linearly with time; at 60 fps a hand travels well under the drape's
    contact reach (particle radius plus gap, 8 mm) per substep.
    """
    from tailor_warp.posing import pose_between, pose_body

    def at(s: float) -> np.ndarray:
        return pose_body(body, pose_between(body.skeleton, pose, min(1.0, s * frames / POSE_FRAMES)))

    return at


def pose_check(body: Body, garment: Garment, pose: str):
    """The report's ``posed_skin_inside`` check: ``garment`` skinned by its own weights into ``pose``."""
    from tailor_warp.posing import named_pose
    from tailor_warp.sim.report import Check

    result = garment_in_pose(body, garment, named_pose(body.skeleton, pose))
    return Check("posed_skin_inside", 100.0 * result.inside, 100.0 * INSIDE_FRACTION_LIMIT, "%", stage="pose",
                 note=f"vertices > {INSIDE_DEPTH_M * 1000:g} mm inside the body skinned to {pose!r} by UsdSkel, deepest "
                      f"{result.deepest * 1000:.0f} mm; {100.0 * result.excluded:.2f} % at body self-contact not counted")
