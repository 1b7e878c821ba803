"""A garment sewn from its flat panels, GarmentCode's way: the test that physics, not our placement, decides the settle.

Each panel of the garment's sewing pattern (``Garment.pattern_uv``, one chart per panel) is laid
flat in 3D: the rigid placement of its pattern coordinates that best matches where the panel sits
on the garment (Kabsch), pushed out along its plane's normal until every point is ``clearance``
outside the body. The flat panels are one cloth whose particles are the pattern's points, so every
sewn vertex of the garment has one copy per panel side; :class:`~tailor_warp.sim.drape.Sewing`
pulls the copies together at zero gravity, then holds them closed while gravity ramps up and the
garment settles on the body like any drape. The sewn garment's vertices are the means of the
copies. :func:`chamfer_mean` compares it with a garment of the same topology.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.spatial import cKDTree

from tailor_warp.errors import InvalidParameterError
from tailor_warp.kernels.collision import body_mesh, signed_distance
from tailor_warp.sim.drape import Cloth, Drape, DrapeSettings, Sewing, drape
from tailor_warp.sim.fabrics import fabric_named
from tailor_warp.types import Body, Garment
from tailor_warp.waistband import interfaced_faces

CLEARANCE_M = 0.02  # how far outside the body every flat panel starts
OFFSET_STEP_M = 0.005
MAX_OFFSET_M = 0.6


@dataclass
class FlatPanels:
    """The garment's panels laid flat around the body: one particle per pattern point."""

    points: np.ndarray  # (T, 3) placed pattern points
    faces: np.ndarray  # (F, 3) the garment's uv_faces
    vertex_of: np.ndarray  # (T,) the garment vertex each pattern point is a copy of
    offsets: np.ndarray  # (P,) how far each panel was pushed out [m]

    def groups(self) -> np.ndarray:
        """Per point, the sewn vertex it is a copy of (numbered from 0), or -1 where it is the only copy."""
        copies = np.bincount(self.vertex_of)
        sewn = copies[self.vertex_of] > 1
        numbers = -np.ones(len(copies), dtype=np.int64)
        numbers[copies > 1] = np.arange(int((copies > 1).sum()))
        return np.where(sewn, numbers[self.vertex_of], -1)


def _rigid_fit(source: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotation R and translation t minimising ||source @ R.T + t - target|| (Kabsch, no reflection)."""
    cs, ct = source.mean(axis=0), target.mean(axis=0)
    u, _, vt = np.linalg.svd((source - cs).T @ (target - ct))
    d = np.sign(np.linalg.det(vt.T @ u.T))
    rotation = vt.T @ np.diag([1.0, 1.0, d]) @ u.T
    return rotation, ct - cs @ rotation.T


def flat_panels(garment: Garment, body: Body, clearance: float = CLEARANCE_M) -> FlatPanels:
    """Every panel of ``garment`` laid flat near its place on the body, ``clearance`` outside it."""
    if garment.pattern_uv is None:
        raise InvalidParameterError(f"garment {garment.name!r} has no sewing pattern: only a garment built from a template "
                                    "(or imported with its pattern) can be sewn from flat panels")
    uv_faces = np.asarray(garment.uv_faces, dtype=np.int64)
    vertex_of = np.zeros(len(garment.pattern_uv), dtype=np.int64)
    vertex_of[uv_faces.ravel()] = np.asarray(garment.faces, dtype=np.int64).ravel()
    pattern = np.concatenate([garment.pattern_uv, np.zeros((len(garment.pattern_uv), 1))], axis=1)
    points = np.zeros_like(pattern)
    offsets = np.zeros(len(garment.panels))
    centre = garment.vertices.mean(axis=0)
    skin = body_mesh(body.vertices, body.faces, device="cpu")  # one BVH for every query
    for p in range(len(garment.panels)):
        ids = np.unique(uv_faces[garment.panel_of_face == p])
        if len(ids) == 0:
            continue
        rotation, shift = _rigid_fit(pattern[ids], garment.vertices[vertex_of[ids]])
        placed = pattern[ids] @ rotation.T + shift
        normal = rotation[:, 2]
        out = placed.mean(axis=0) - np.array([centre[0], placed.mean(axis=0)[1], centre[2]])
        normal = normal if normal @ out >= 0.0 else -normal  # away from the body's vertical axis
        for offset in np.arange(0.0, MAX_OFFSET_M + OFFSET_STEP_M, OFFSET_STEP_M):
            if signed_distance(placed + offset * normal, skin).min() >= clearance:
                break
        else:
            raise InvalidParameterError(f"panel {garment.panels[p]!r} of {garment.name!r} cannot be placed {clearance} m "
                                        f"outside the body within {MAX_OFFSET_M} m of its place")
        points[ids] = placed + offset * normal
        offsets[p] = offset
    return FlatPanels(points=points, faces=uv_faces, vertex_of=vertex_of, offsets=offsets)


@dataclass
class SewnGarment:
    """The flat panels and their drape: sewn, then settled."""

    panels: FlatPanels
    drape: Drape

    @property
    def vertices(self) -> np.ndarray:
        """(V, 3) the garment as it settled: each vertex the mean of its copies."""
        return self.vertices_at(-1)

    def seam_gap(self, frame: int = -1) -> float:
        """How far open the seams are at ``frame`` [m]: twice the largest distance of a copy from its
        vertex (the mean of its copies), which is the gap itself where a vertex has two copies."""
        q = self.drape.positions[0][frame]
        gaps = np.linalg.norm(q - self.vertices_at(frame)[self.panels.vertex_of], axis=1)
        return float(2.0 * gaps.max())

    def vertices_at(self, frame: int) -> np.ndarray:
        """(V, 3) each garment vertex as the mean of its copies at drape frame ``frame``."""
        q = self.drape.positions[0][frame].astype(np.float64)
        count = np.bincount(self.panels.vertex_of)
        sums = np.stack([np.bincount(self.panels.vertex_of, q[:, k], minlength=len(count)) for k in range(3)], axis=1)
        return sums / np.maximum(count, 1)[:, None]


SEW_SETTINGS = DrapeSettings(frames=360)


def sew(body: Body, garment: Garment, settings: DrapeSettings = SEW_SETTINGS, sewing_frames: int = 90, pull: float = 0.1,
        device: str = "cpu", progress: bool = False) -> SewnGarment:
    """``garment`` sewn from its flat panels on ``body`` and settled (at most ``settings.frames`` frames in all)."""
    panels = flat_panels(garment, body)
    corners = np.asarray(garment.pattern_uv, dtype=np.float64)[panels.faces]
    cloth = Cloth(garment.name, panels.points, panels.faces, fabric_named(garment.fabric), pattern=corners,
                  interfaced=interfaced_faces(garment))  # the garment's faces, in its order
    sewing = Sewing(groups=panels.groups(), frames=sewing_frames, pull=pull)
    result = drape(body.vertices, body.faces, [cloth], replace(settings, frames=max(settings.frames, sewing_frames + settings.min_frames)),
                   device=device, progress=progress, sewing=sewing)
    return SewnGarment(panels=panels, drape=result)


def chamfer_mean(a: np.ndarray, b: np.ndarray) -> float:
    """The symmetric mean Chamfer distance [m] between point sets ``a`` and ``b``: the mean of both
    directions' mean nearest-point distance."""
    return 0.5 * float(cKDTree(b).query(a)[0].mean() + cKDTree(a).query(b)[0].mean())


__all__ = ["FlatPanels", "SewnGarment", "chamfer_mean", "flat_panels", "sew"]
