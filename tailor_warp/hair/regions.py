"""Where hair grows on a body: the scalp, a mohawk's crest, the face regions of facial hair, the brows.

Every region is a set of body triangles whose three corners all pass the region's rule. The
scalp is ``Body.scalp`` less the ears and what lies in front of them below the eyes. Face
regions are placed from landmarks in units of ``drop``, the height of the eyes above the nose tip
(3.9 cm on the default body), so they follow the face's size:

- ``brow``: a band 0.32-0.6 drop above the eyes, 0.25-1.45 drop out from the midline, on the face.
- ``moustache``: between 0.15 drop above the mouth line and 0.2 drop below the nose tip, within
  0.7 drop of the midline. The mouth line sits 0.65 drop below the nose tip, the chin's lower
  edge 1.75 drop below it.
- ``chin``: from the chin's lower edge to 0.2 drop under the mouth line, within 0.55 drop.
- ``beard``: the lower face in front of the ears, below a line from the sideburns (0.3 drop under
  the eyes, 1.7 drop out) to the mouth corners, less the lips.
- ``neck``: under the jaw, down to 0.9 drop below the chin's edge (full beards).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tailor_warp.joints import dominant_in, joint_position, subtree
from tailor_warp.types import HEAD_JOINT, Body

PART_OFFSET_M = 0.025
HAIRLINE_BAND_M = 0.01
HAIRLINE_DENSITY = 0.35
CREST_HALF_WIDTH_M = 0.025
EYE_CLEARANCE_M = 0.03  # no hair root this close to an eye's centre
EAR_HALF_WIDTH_M = 0.076  # the ears stand out beyond this from the midline (default body: temples at 7.5 cm)


@dataclass(frozen=True)
class FaceFrame:
    """Landmark heights and widths that place the face regions (metres, the body's frame)."""

    eye_y: float
    eye_x: float
    nose: np.ndarray
    drop: float
    head: np.ndarray  # the head joint

    @property
    def mouth_y(self) -> float:
        return float(self.nose[1] - 0.65 * self.drop)

    @property
    def chin_y(self) -> float:
        return float(self.nose[1] - 1.75 * self.drop)


def face_frame(body: Body) -> FaceFrame:
    """The face's landmarks: eye level and spacing, nose tip, and the head joint."""
    left, right = joint_position(body.skeleton, "eye_L"), joint_position(body.skeleton, "eye_R")
    eye_y = 0.5 * float(left[1] + right[1])
    nose = np.asarray(body.landmarks["nose"], dtype=np.float64)
    return FaceFrame(eye_y, 0.5 * abs(float(left[0] - right[0])), nose, eye_y - float(nose[1]),
                     joint_position(body.skeleton, HEAD_JOINT))


def region_faces(body: Body, region: str) -> np.ndarray:
    """Indices of body triangles in ``region``: scalp, crest, brow, moustache, chin, beard or neck."""
    inside = region_vertices(body, region)
    return np.flatnonzero(inside[body.faces].all(axis=1)).astype(np.int64)


def region_vertices(body: Body, region: str) -> np.ndarray:
    """Boolean mask over body vertices of ``region`` (see the module docstring for the rules)."""
    v = body.vertices
    f = face_frame(body)
    scalp = np.zeros(len(v), dtype=bool)
    scalp[body.scalp] = True
    # Body.scalp also holds the ears, the cheeks in front of them, the mouth's inside and on some
    # bodies the eyelids (all of the head behind its mean depth, above the nape line): not those.
    scalp &= ~((v[:, 1] < f.eye_y) & (v[:, 2] > f.head[2] - 0.02))
    scalp &= ~((v[:, 1] < f.eye_y + 0.6 * f.drop) & (v[:, 2] > f.head[2]))  # the eyelids and brows
    for eye in ("eye_L", "eye_R"):
        scalp &= np.linalg.norm(v - joint_position(body.skeleton, eye), axis=1) > EYE_CLEARANCE_M
    scalp &= ~((np.abs(v[:, 0]) > EAR_HALF_WIDTH_M) & (v[:, 1] < f.eye_y + 0.9 * f.drop))
    if region == "scalp":
        return scalp
    if region == "crest":
        return scalp & (np.abs(v[:, 0]) < CREST_HALF_WIDTH_M)
    skin = skin_vertices(body)
    head = dominant_in(body.skin_joints, subtree(body.skeleton, HEAD_JOINT)) & skin & ~scalp
    front = v[:, 2] > f.head[2] - 0.1 * f.drop
    x, y = np.abs(v[:, 0]), v[:, 1]
    d = f.drop
    if region == "brow":
        return head & front & (y > f.eye_y + 0.32 * d) & (y < f.eye_y + 0.6 * d) & (x > 0.25 * d) & (x < 1.45 * d)
    lips = (x < 0.8 * d) & (y > f.mouth_y - 0.2 * d) & (y < f.mouth_y + 0.15 * d)
    if region == "moustache":
        return head & front & (x < 0.7 * d) & (y > f.mouth_y + 0.15 * d) & (y < f.nose[1] - 0.2 * d)
    if region == "chin":
        return head & front & (x < 0.55 * d) & (y > f.chin_y) & (y < f.mouth_y - 0.2 * d)
    if region == "beard":
        top = f.mouth_y + 0.15 * d + np.clip((x - 0.8 * d) / (0.9 * d), 0.0, 1.0) * (f.eye_y - 0.3 * d - f.mouth_y - 0.15 * d)
        return head & front & (y > f.chin_y - 0.4 * d) & (y < top) & (x < 1.7 * d) & ~lips
    if region == "neck":
        neck = skin & ~scalp & (v[:, 2] > f.head[2] - 0.3 * d) & (x < 1.4 * d)
        return neck & (y > f.chin_y - 0.9 * d) & (y < f.chin_y + 0.2 * d) & (v[:, 2] < f.nose[2] - 0.5 * d)
    raise ValueError(f"unknown hair region {region!r}")


def skin_vertices(body: Body) -> np.ndarray:
    """The skin surface: the body's largest connected component (not the eyeballs or the tongue)."""
    import igl
    import trimesh

    labels = trimesh.graph.connected_component_labels(igl.edges(body.faces.astype(np.int64)), node_count=len(body.vertices))
    return labels == np.bincount(labels).argmax()


def hairline_density(body: Body, points: np.ndarray) -> np.ndarray:
    """Keep-probability of scalp roots: 1 inside, falling to ``HAIRLINE_DENSITY`` at the scalp's edge.

    The distance to the edge is measured to the nearest non-scalp skin vertex (a KD-tree), searched
    only as far as the band: beyond it the density is 1 whatever the distance (and the search 5x faster).
    """
    from scipy.spatial import cKDTree

    scalp = region_vertices(body, "scalp")
    outside = body.vertices[~scalp & skin_vertices(body)]
    distance, _ = cKDTree(outside).query(points, distance_upper_bound=HAIRLINE_BAND_M, workers=-1)  # inf beyond the band
    ramp = np.clip(distance / HAIRLINE_BAND_M, 0.0, 1.0)
    return HAIRLINE_DENSITY + (1.0 - HAIRLINE_DENSITY) * ramp


def whorl(body: Body) -> np.ndarray:
    """The crown whorl that radial combs start from: 2 cm behind the top of the head."""
    return np.asarray(body.landmarks["crown"], dtype=np.float64) + np.array([0.0, -0.004, -0.02])


def tie_points(body: Body, gather: str) -> np.ndarray:
    """(T, 3) points where a gathered style's strands meet: one at the back for a ponytail or bun,
    two behind the ears for braids. They sit on the back of the head's surface, pushed out 1 cm."""
    f = face_frame(body)
    scalp = body.vertices[region_vertices(body, "scalp")]
    if gather in ("ponytail", "bun"):
        height = f.eye_y + (1.2 if gather == "bun" else 0.6) * f.drop
        band = scalp[(np.abs(scalp[:, 0]) < 0.012) & (np.abs(scalp[:, 1] - height) < 0.25 * f.drop)]
        back = band[np.argmin(band[:, 2])]
        return np.array([back + np.array([0.0, 0.0, -0.012])])
    points = []
    for side in (1.0, -1.0):
        band = scalp[(side * scalp[:, 0] > 0.0) & (np.abs(scalp[:, 1] - (f.eye_y - 0.3 * f.drop)) < 0.6 * f.drop)]
        back = band[np.argmin(band[:, 2] - 0.5 * side * band[:, 0])]  # behind the ear: back and out
        points.append(np.array([back[0] + side * 0.01, f.mouth_y, back[2] - 0.005]))
    return np.array(points)
