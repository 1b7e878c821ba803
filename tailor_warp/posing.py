"""Posing a skeleton and linear-blend skinning of arbitrary points.

A pose is one rotation per joint, expressed in the joint's own rest frame (the convention of a
USD SkelAnimation: posed local transform = rest local transform @ rotation). Joints keep their
rest offsets from their parents, so bone lengths never change. Skinning follows UsdSkel's
linear blend: ``p' = sum_k w_k (posed_world[j_k] @ inverse(rest_world[j_k])) p``.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from tailor_warp.errors import InvalidParameterError, check_range, unknown_name_error
from tailor_warp.types import Body, Skeleton

# Arms-down target: the upper arm this many degrees out from straight down, so hands clear the hips.
ARMS_DOWN_ABDUCTION_DEG = 12.0
SHOULDER_JOINTS = {"left": "upperarm01_L", "right": "upperarm01_R"}
WRIST_JOINTS = {"left": "wrist_L", "right": "wrist_R"}


def rest_local(skeleton: Skeleton) -> np.ndarray:
    """Joint transforms relative to their parents at rest (J, 4, 4); the root's is its world."""
    local = skeleton.rest_world.copy()
    has_parent = skeleton.parents >= 0
    parents = skeleton.parents[has_parent]
    local[has_parent] = np.linalg.inv(skeleton.rest_world[parents]) @ skeleton.rest_world[has_parent]
    return local


def rotations_array(skeleton: Skeleton, rotations: Mapping[str, np.ndarray] | np.ndarray | None) -> np.ndarray:
    """A pose as a (J, 3, 3) array: from an array, a {joint name: 3x3} mapping, or None (rest)."""
    count = len(skeleton.joint_names)
    out = np.tile(np.eye(3), (count, 1, 1))
    if rotations is None:
        return out
    if isinstance(rotations, Mapping):
        for name, rotation in rotations.items():
            if name not in skeleton.joint_names:
                raise unknown_name_error("joint", name, skeleton.joint_names)
            out[skeleton.joint_names.index(name)] = np.asarray(rotation, dtype=np.float64)
        return out
    array = np.asarray(rotations, dtype=np.float64)
    if array.shape != (count, 3, 3):
        raise InvalidParameterError(f"pose has shape {array.shape}: expected ({count}, 3, 3) rotations, one per joint")
    return array


def pose_skeleton(skeleton: Skeleton, rotations: Mapping[str, np.ndarray] | np.ndarray | None) -> np.ndarray:
    """World transforms (J, 4, 4) of the skeleton posed by per-joint local ``rotations``."""
    local = rest_local(skeleton)
    local[:, :3, :3] = local[:, :3, :3] @ rotations_array(skeleton, rotations)
    world = np.empty_like(local)
    for j, parent in enumerate(skeleton.parents):  # parents come before children
        world[j] = local[j] if parent < 0 else world[parent] @ local[j]
    return world


def skin_points(
    points: np.ndarray, skin_joints: np.ndarray, skin_weights: np.ndarray, skeleton: Skeleton, posed_world: np.ndarray
) -> np.ndarray:
    """Rest-pose ``points`` (N, 3) moved by linear blend skinning to the skeleton's ``posed_world``."""
    skinning = posed_world @ np.linalg.inv(skeleton.rest_world)  # (J, 4, 4)
    blended = np.einsum("nk,nkij->nij", skin_weights.astype(np.float64), skinning[skin_joints])
    return np.einsum("nij,nj->ni", blended[:, :3, :3], points) + blended[:, :3, 3]


def pose_body(body: Body, rotations: Mapping[str, np.ndarray] | np.ndarray | None) -> np.ndarray:
    """The body's vertices (V, 3) in the pose given by per-joint local ``rotations``."""
    posed = pose_skeleton(body.skeleton, rotations)
    return skin_points(body.vertices, body.skin_joints, body.skin_weights, body.skeleton, posed)


def transfer_skin_weights(body: Body, points: np.ndarray, influences: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """Skin weights (joints, weights), each (N, influences), for points on or near the body.

    Each point takes the weights at its closest point on the body surface: the barycentric blend
    of that triangle's vertex weights, then the strongest ``influences`` kept (strongest first)
    and renormalised to sum to 1. This is how garments and hair follow the body's skeleton.
    """
    import igl

    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if not np.isfinite(points).all():
        raise InvalidParameterError("points to skin contain NaN or infinite coordinates: expected finite positions in meters")
    _, face, closest = igl.point_mesh_squared_distance(points, body.vertices, body.faces.astype(np.int64))
    corners = body.vertices[body.faces[face]]
    bary = igl.barycentric_coordinates(closest, corners[:, 0].copy(), corners[:, 1].copy(), corners[:, 2].copy())
    count = len(body.skeleton.joint_names)
    vertex = body.faces[face]  # (N, 3)
    slots = np.arange(len(points))[:, None, None] * count + body.skin_joints[vertex]  # (N, 3, K)
    blended = bary[:, :, None] * body.skin_weights[vertex]
    dense = np.bincount(slots.ravel(), blended.ravel(), minlength=len(points) * count).reshape(-1, count)
    joints = np.argsort(-dense, axis=1, kind="stable")[:, :influences]
    weights = np.take_along_axis(dense, joints, axis=1)
    weights /= weights.sum(axis=1, keepdims=True)
    return joints.astype(np.int32), weights.astype(np.float32)


def arms_down_pose(body: Body, amount: float = 1.0) -> np.ndarray:
    """Rotations (J, 3, 3) lowering both arms from the rest A-pose towards the sides.

    ``amount`` 0 is the rest pose and 1 brings each upper arm (shoulder to wrist, seen from the
    front) to ``ARMS_DOWN_ABDUCTION_DEG`` from straight down; values between interpolate the
    angle, so a sequence of amounts is a smooth kinematic arms-down motion. The rotation is about
    the forward axis (Z) through the shoulder joint.
    """
    amount = check_range("pose", "amount", amount, 0.0, 1.0)
    skeleton = body.skeleton
    rotations = rotations_array(skeleton, None)
    target = np.radians(ARMS_DOWN_ABDUCTION_DEG)
    for side, sign in (("left", 1.0), ("right", -1.0)):
        j = skeleton.joint_names.index(SHOULDER_JOINTS[side])
        shoulder = skeleton.rest_world[j]
        arm = skeleton.rest_world[skeleton.joint_names.index(WRIST_JOINTS[side]), :3, 3] - shoulder[:3, 3]
        abduction = np.arctan2(sign * arm[0], -arm[1])  # angle out from straight down, in the frontal plane
        angle = -sign * amount * (abduction - target)
        c, s = np.cos(angle), np.sin(angle)
        about_z = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        q = shoulder[:3, :3]
        rotations[j] = q.T @ about_z @ q  # the world rotation, seen from the joint's rest frame
    return rotations


def rotation_about(axis: str, degrees: float) -> np.ndarray:
    """The 3x3 right-handed rotation by ``degrees`` about the world axis ``axis`` ("x", "y" or "z")."""
    c, s = np.cos(np.radians(degrees)), np.sin(np.radians(degrees))
    i, j = {"x": (1, 2), "y": (2, 0), "z": (0, 1)}[axis]
    rotation = np.eye(3)
    rotation[i, i], rotation[i, j], rotation[j, i], rotation[j, j] = c, -s, s, c
    return rotation


def world_rotations_pose(skeleton: Skeleton, world: Mapping[str, np.ndarray]) -> np.ndarray:
    """Local rotations (J, 3, 3) turning each named joint's subtree by a world-frame rotation about the joint.

    ``world[name]`` is expressed in the rest pose's world axes and composes after its ancestors'
    (a knee bent about X stays bent about the thigh's own X when the hip swings too): the local
    rotation is ``Q^T R Q`` with ``Q`` the joint's rest world rotation.
    """
    rotations = rotations_array(skeleton, None)
    for name, rotation in world.items():
        if name not in skeleton.joint_names:
            raise unknown_name_error("joint", name, skeleton.joint_names)
        j = skeleton.joint_names.index(name)
        q = skeleton.rest_world[j, :3, :3]
        rotations[j] = q.T @ np.asarray(rotation, dtype=np.float64) @ q
    return rotations


def _sides(joint: str, left: np.ndarray, right: np.ndarray) -> dict[str, np.ndarray]:
    return {f"{joint}_L": left, f"{joint}_R": right}


# Test poses of a garment's skinning, from the A-pose (arms 48 deg below horizontal, legs straight):
# joint -> world-frame rotation. Signs: Y up, the body faces +Z, its left is +X; a positive turn
# about X swings a downward limb backwards (-Z).
POSES: dict[str, dict[str, np.ndarray]] = {
    # upper arms lowered 45 deg towards the sides (about the forward axis)
    "arms-down": _sides("upperarm01", rotation_about("z", -45.0), rotation_about("z", 45.0)),
    # upper arms raised 60 deg to the front (about the lateral axis)
    "arms-forward": _sides("upperarm01", rotation_about("x", -60.0), rotation_about("x", -60.0)),
    # both knees bent 30 deg, the shins swinging back
    "knee-bend": _sides("lowerleg01", rotation_about("x", 30.0), rotation_about("x", 30.0)),
    # the contact pose of a walk: left leg forward, right leg back with its knee bent, arms lowered and swinging opposite
    "walk": {
        **_sides("upperleg01", rotation_about("x", -25.0), rotation_about("x", 10.0)),
        **_sides("lowerleg01", rotation_about("x", 5.0), rotation_about("x", 20.0)),
        **_sides("upperarm01", rotation_about("x", 20.0) @ rotation_about("z", -35.0),
                 rotation_about("x", -20.0) @ rotation_about("z", 35.0)),
    },
}


def named_pose(skeleton: Skeleton, name: str) -> np.ndarray:
    """Local rotations (J, 3, 3) of the test pose ``name`` (a key of :data:`POSES`)."""
    return pose_between(skeleton, name, 1.0)


def pose_between(skeleton: Skeleton, name: str, amount: float) -> np.ndarray:
    """Local rotations (J, 3, 3) ``amount`` of the way from rest (0) to the test pose ``name`` (1).

    Each joint's world turn is scaled along its own axis (its rotation vector times ``amount``),
    so a sequence of amounts is a smooth kinematic motion into the pose.
    """
    from scipy.spatial.transform import Rotation

    if name not in POSES:
        raise unknown_name_error("pose", name, POSES)
    amount = check_range("pose", "amount", amount, 0.0, 1.0)
    turns = {joint: Rotation.from_rotvec(amount * Rotation.from_matrix(r).as_rotvec()).as_matrix() for joint, r in POSES[name].items()}
    return world_rotations_pose(skeleton, turns)
