"""Blocking cylinders (Tailor's L_blk) placed from the body's landmarks and the garment category.

Each cylinder closes near a joint and opens away from the garment, so garment samples that slide
past the joint (a sleeve over the hand, a trouser leg over the foot, a collar up the face, a
skirt's waistband up the torso) are pulled back through the closed end:

- wrists (tops and dresses): closing 1.5 cm past the wrist joint, along the forearm into the hand;
  radius 6 cm, wider than the hand and narrower than the torso it hangs beside.
- ankles (bottoms and dresses): closing at the ankle joint, pointing down into the foot; radius 7 cm.
- neck (tops and dresses): closing halfway up from the neck base to the nose, pointing to the
  crown; radius 10 cm, the head's.
- waist (bottoms only): closing 2 cm above the natural waist, pointing up the torso, radius 1.3 x
  the waist's own (from its circumference). A dress covers the torso, so it has no waist cylinder:
  its top is held by the neck and, through collisions, the shoulders.
"""

from __future__ import annotations

import math

import numpy as np

from tailor_warp.spec import FULL, LOWER, UPPER
from tailor_warp.types import Body

WRIST_RADIUS = 0.06
WRIST_OFFSET = 0.015
ANKLE_RADIUS = 0.07
HEAD_RADIUS = 0.10
WAIST_OFFSET = 0.02
WAIST_RADIUS_FACTOR = 1.3

UP = np.array([0.0, 1.0, 0.0])


def blocking_cylinders(body: Body, category: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str]]:
    """``(ends (K, 3), directions (K, 3), radii (K,), names)`` in meters for a garment of ``category``."""
    lm = body.landmarks
    rows: list[tuple[str, np.ndarray, np.ndarray, float]] = []
    if category in (UPPER, FULL):
        for side in ("left", "right"):
            axis = lm[f"wrist_{side}"] - lm[f"elbow_{side}"]
            axis = axis / np.linalg.norm(axis)
            rows.append((f"wrist_{side}", lm[f"wrist_{side}"] + WRIST_OFFSET * axis, axis, WRIST_RADIUS))
        neck_top = lm["neck_base"] + 0.5 * (lm["nose"] - lm["neck_base"])[1] * UP
        axis = lm["crown"] - neck_top
        rows.append(("neck", neck_top, axis / np.linalg.norm(axis), HEAD_RADIUS))
    if category in (LOWER, FULL):
        for side in ("left", "right"):
            rows.append((f"ankle_{side}", lm[f"ankle_{side}"], -UP, ANKLE_RADIUS))
    if category == LOWER:
        radius = WAIST_RADIUS_FACTOR * body.measurements["waist_circumference"] / (2 * math.pi)
        rows.append(("waist", lm["waist"] + WAIST_OFFSET * UP, UP, radius))
    names = [r[0] for r in rows]
    ends = np.array([r[1] for r in rows], dtype=np.float64).reshape(-1, 3)
    directions = np.array([r[2] for r in rows], dtype=np.float64).reshape(-1, 3)
    radii = np.array([r[3] for r in rows], dtype=np.float64)
    return ends, directions, radii, names
