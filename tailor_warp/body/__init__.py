"""Body stage: Anny parametric bodies in our convention.

Frame: meters, Y up, the body faces +Z, X lateral, symmetry plane x = 0, soles on y = 0. "left"
is always the body's own left, which is +X (Anny's ``.L`` bones). Anny itself is Z up and faces
-Y; the conversion happens once, in ``tailor_warp.body.model``.

Joint names are Anny's bone labels made USD-safe (``upperarm01.L`` -> ``upperarm01_L``); the same
names are used in ``Body.skeleton`` and in the USD Skeleton. Skin weights keep every influence
Anny defines (up to 9 per vertex), strongest first, rows summing to 1.

The mesh (13 718 vertices, 27 420 triangles, the same for every body) is Anny's "anny"
topology: one closed skin surface plus two closed eyeballs and a closed tongue as separate
components (all watertight).

Human inputs (``BodySpec.age_years``, ``BodySpec.height_cm``) and the defaults of unset
phenotypes are documented in ``tailor_warp.body.human``; landmarks in
``tailor_warp.body.landmarks``; measurements in ``tailor_warp.body.measurements``.

Public API:

- ``build_body(spec) -> Body``: the rest-pose body (Anny model built once per process).
- ``write_avatar(out_dir_or_avatar_path, body, layer_format="usdc") -> Path``: avatar.usda + body layer + skin texture.
- ``read_body(avatar_usda_path) -> Body``: the body back from those files alone.
- ``pose_skeleton(skeleton, rotations) -> (J, 4, 4)``: world transforms from per-joint local
  rotations; ``skin_points(points, skin_joints, skin_weights, skeleton, posed_world)``: linear
  blend skinning of any points; ``pose_body(body, rotations)``: the body's vertices posed;
  ``arms_down_pose(body, amount) -> (J, 3, 3)``: the A-pose arms lowered towards the sides;
  ``rest_local(skeleton) -> (J, 4, 4)``: joint transforms relative to their parents.
- ``transfer_skin_weights(body, points, influences=4) -> (joints, weights)``: skin weights for
  garment or hair points from the closest point on the body surface.
- ``anny_age(years)`` / ``age_years(anny_age)``: Anny's calibrated age mapping.
"""

from pathlib import Path

from tailor_warp.body.build import build_body
from tailor_warp.body.human import age_years, anny_age
from tailor_warp.posing import (
    arms_down_pose,
    pose_body,
    pose_skeleton,
    rest_local,
    skin_points,
    transfer_skin_weights,
)
from tailor_warp.types import Body


def write_avatar(out: str | Path, body: Body, layer_format: str = "usdc") -> Path:
    """Write avatar.usda, the body layer (``body.usdc``, or ``body.usda`` for ``layer_format="usda"``)
    and the skin texture; returns the avatar.usda path.

    ``out`` is a folder or a path ending in ``.usda``. The skin albedo is computed here, by the
    body stage, and handed to the writer (``tailor_warp.usd.avatar``, which runs no stage);
    imported on call so that importing the body stage (and ``tailor --help``) does not load USD.
    """
    from tailor_warp.body.skin import skin_albedo
    from tailor_warp.usd.avatar import write_avatar as write

    return write(out, body, skin_albedo(body), layer_format)


def read_body(avatar_usda_path: str | Path) -> Body:
    """The ``Body`` stored in an avatar written by :func:`write_avatar` (see ``tailor_warp.usd.body``)."""
    from tailor_warp.usd.body import read_body as read

    return read(avatar_usda_path)


__all__ = [
    "age_years",
    "anny_age",
    "arms_down_pose",
    "build_body",
    "pose_body",
    "pose_skeleton",
    "read_body",
    "rest_local",
    "skin_points",
    "transfer_skin_weights",
    "write_avatar",
]
