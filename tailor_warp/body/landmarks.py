"""Named points on a rest-pose body, and the scalp where hair may grow.

"left" is the body's own left, which is +X (the body faces +Z with Y up). Joint landmarks are
joint centres (inside the body): ``elbow_*``, ``wrist_*``, ``hip_*`` (hip joints), ``knee_*``,
``ankle_*``, ``neck_base``. Surface landmarks lie on the skin: ``crown`` (top of the head),
``nose``, ``shoulder_*`` (top of the shoulder above the shoulder joint), ``heel_*``, ``toe_*``,
``crotch``. Level landmarks (``bust``, ``waist``, ``hips``) are the centres of the torso
cross-sections at the bust, natural waist and hip levels (see ``tailor_warp.body.measurements``).
"""

from __future__ import annotations

import numpy as np

from tailor_warp.joints import dominant_in, joint_position, subtree
from tailor_warp.types import HEAD_JOINT, Skeleton

SIDES = {"left": "L", "right": "R"}
# landmark stem -> the Anny joint (USD-safe name, without side) whose centre it is
JOINT_LANDMARKS = {
    "shoulder_joint": "upperarm01",
    "elbow": "lowerarm01",
    "wrist": "wrist",
    "hip": "upperleg01",
    "knee": "lowerleg01",
    "ankle": "foot",
}
ARM_ROOT = "upperarm01"
NECK_BASE_JOINT = "neck01"


def skeletal_landmarks(vertices: np.ndarray, skeleton: Skeleton, skin_joints: np.ndarray) -> dict[str, np.ndarray]:
    """Joint and surface landmarks (everything but the levels that need cross-sections)."""
    marks: dict[str, np.ndarray] = {"neck_base": joint_position(skeleton, NECK_BASE_JOINT)}
    for side, suffix in SIDES.items():
        for stem, joint in JOINT_LANDMARKS.items():
            marks[f"{stem}_{side}"] = joint_position(skeleton, f"{joint}_{suffix}")
        marks[f"shoulder_{side}"] = _surface_above(vertices, marks[f"shoulder_joint_{side}"])
        foot = dominant_in(skin_joints, subtree(skeleton, f"foot_{suffix}"))
        foot_vertices = vertices[foot]
        marks[f"heel_{side}"] = foot_vertices[np.argmin(foot_vertices[:, 2])]
        marks[f"toe_{side}"] = foot_vertices[np.argmax(foot_vertices[:, 2])]
    marks["hips_joint"] = 0.5 * (marks["hip_left"] + marks["hip_right"])
    head = vertices[dominant_in(skin_joints, subtree(skeleton, HEAD_JOINT))]
    marks["crown"] = vertices[np.argmax(vertices[:, 1])]
    marks["nose"] = head[np.argmax(head[:, 2])]
    marks["crotch"] = _crotch(vertices, marks)
    return marks


def _surface_above(vertices: np.ndarray, point: np.ndarray, radius: float = 0.02) -> np.ndarray:
    """The highest skin point within ``radius`` (horizontally) of ``point``."""
    near = np.linalg.norm(vertices[:, [0, 2]] - point[[0, 2]], axis=1) < radius
    near &= vertices[:, 1] > point[1]
    return vertices[near][np.argmax(vertices[near, 1])]


def _crotch(vertices: np.ndarray, marks: dict[str, np.ndarray]) -> np.ndarray:
    """Lowest skin point on the midline between the knees and the hip joints."""
    midline = np.abs(vertices[:, 0]) < 0.01
    band = (vertices[:, 1] > marks["knee_left"][1]) & (vertices[:, 1] < marks["hips_joint"][1])
    candidates = vertices[midline & band]
    return candidates[np.argmin(candidates[:, 1])]


def scalp_vertices(vertices: np.ndarray, skeleton: Skeleton, skin_joints: np.ndarray, marks: dict[str, np.ndarray]) -> np.ndarray:
    """Indices of head vertices where hair grows: above the hairline in front, down to the nape behind.

    The hairline sits 45 % of the way from the eyes to the crown over the face, and at 25 % of
    that distance below eye level over the ears and the back of the head.
    """
    head = dominant_in(skin_joints, subtree(skeleton, HEAD_JOINT))
    head &= ~dominant_in(skin_joints, subtree(skeleton, "eye_L") | subtree(skeleton, "eye_R"))
    eyes_y = 0.5 * (joint_position(skeleton, "eye_L")[1] + joint_position(skeleton, "eye_R")[1])
    span = marks["crown"][1] - eyes_y
    centre_z = vertices[head, 2].mean()
    front = vertices[:, 2] > centre_z
    hairline = np.where(front, eyes_y + 0.45 * span, eyes_y - 0.25 * span)
    return np.flatnonzero(head & (vertices[:, 1] > hairline)).astype(np.int32)
