"""Joint lookups on a skeleton and its skin weights: pure functions on the shared data.

The body stage places landmarks and the scalp with them, and the hair stage finds the head and
the face with them; they live outside both stage packages so that neither imports the other
(docs/ARCHITECTURE.md: stages meet in shared data).
"""

from __future__ import annotations

import numpy as np

from tailor_warp.types import Skeleton


def joint_position(skeleton: Skeleton, name: str) -> np.ndarray:
    """World position of the joint called ``name`` at rest."""
    return skeleton.rest_world[skeleton.joint_names.index(name), :3, 3].copy()


def subtree(skeleton: Skeleton, name: str) -> np.ndarray:
    """Boolean mask over joints: ``name`` and all its descendants."""
    inside = np.zeros(len(skeleton.joint_names), dtype=bool)
    inside[skeleton.joint_names.index(name)] = True
    for j, parent in enumerate(skeleton.parents):  # parents come before children
        if parent >= 0 and inside[parent]:
            inside[j] = True
    return inside


def dominant_in(skin_joints: np.ndarray, joints: np.ndarray) -> np.ndarray:
    """Vertices whose strongest influence is one of the masked ``joints``."""
    return joints[skin_joints[:, 0]]
