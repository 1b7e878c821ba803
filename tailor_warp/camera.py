"""The one camera of previews, texture views and the ISM normal renders: orthographic or perspective.

Conventions (docs/ARCHITECTURE.md): pixel (row, col) has its centre at
``(col + 0.5 - W / 2, H / 2 - row - 0.5)`` pixels from the image centre along (``right``, ``up``):
row 0 is the image's top, ``up`` points along image -row and ``right`` along image +column.
An orthographic camera casts parallel rays along ``direction`` from those points on the image plane
through ``position``; a perspective camera casts from the eye ``position`` through those points on
the plane at unit depth, its pixel size following from ``fov_deg``, the *vertical* field of view.
These are the rays of :func:`tailor_warp.raycast.camera_ray`, which takes the camera as
(position, direction, right, up, ``pixel_size(1.0)``, width, height, perspective).

Plain numpy: importing it loads neither Warp nor torch.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Camera"]


@dataclass
class Camera:
    """An orthographic (``fov_deg is None``, ``ortho_pixel_size`` given) or perspective (``fov_deg`` given) camera.

    ``position`` is, orthographic, the point of the image plane on the image's centre line (behind
    the subject) and, perspective, the eye. ``right``, ``up`` and ``direction`` are unit and
    mutually perpendicular. Read the pixel size with :meth:`pixel_size`, for either kind.
    """

    position: np.ndarray  # (3,)
    direction: np.ndarray  # (3,) unit, the view axis, from the camera into the scene
    right: np.ndarray  # (3,) unit, image +column
    up: np.ndarray  # (3,) unit, image -row
    width: int
    height: int
    ortho_pixel_size: float | None = None  # orthographic: the world size of one (square) pixel
    fov_deg: float | None = None  # perspective: the vertical field of view in degrees

    def __post_init__(self):
        if (self.fov_deg is None) == (self.ortho_pixel_size is None):
            raise ValueError(  # a caller's bug, not the user's input (exit 1)
                f"camera: fov_deg={self.fov_deg!r}, ortho_pixel_size={self.ortho_pixel_size!r}: "
                "expected exactly one (perspective or orthographic)"
            )

    @classmethod
    def looking_along(cls, position: np.ndarray, direction: np.ndarray, up: np.ndarray, width: int, height: int,
                      ortho_pixel_size: float | None = None, fov_deg: float | None = None) -> Camera:
        """The camera at ``position`` looking along ``direction`` with image-up ``up``: ``right = direction x up``."""
        right = np.cross(direction, up)
        right /= np.linalg.norm(right)
        return cls(position, direction, right, up, width, height, ortho_pixel_size, fov_deg)

    def pixel_size(self, depth: np.ndarray | float = 1.0) -> np.ndarray | float:
        """World size of one pixel at ``depth`` along the view axis (orthographic: the same everywhere)."""
        if self.fov_deg is None:
            return self.ortho_pixel_size
        return np.asarray(depth) * (2.0 * np.tan(np.radians(self.fov_deg) / 2.0) / self.height)

    def pixel_origins(self) -> np.ndarray:
        """(H, W, 3) where an orthographic camera's rays start: the pixel centres on the image plane, row 0 at the top.

        (A perspective camera's rays all start at ``position``.)
        """
        cols = (np.arange(self.width) + 0.5 - 0.5 * self.width) * self.pixel_size()
        rows = (0.5 * self.height - np.arange(self.height) - 0.5) * self.pixel_size()
        return self.position + rows[:, None, None] * self.up + cols[None, :, None] * self.right

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Continuous (col, row) of ``points`` (integers at pixel centres) and their depth along the axis."""
        rel = np.asarray(points, dtype=np.float64) - self.position
        depth = rel @ self.direction
        scale = self.pixel_size(depth)
        scale = np.where(np.abs(scale) > 1e-12, scale, 1e-12)
        col = (rel @ self.right) / scale + 0.5 * self.width - 0.5
        row = 0.5 * self.height - 0.5 - (rel @ self.up) / scale
        return col, row, depth

    def reach(self, points: np.ndarray) -> float:
        """A ray length past every one of ``points`` (N, 3): the farthest one's distance from ``position``, plus 1.

        No ray hit among those points lies farther along its ray, orthographic or perspective.
        """
        return float(np.linalg.norm(np.asarray(points, dtype=np.float64) - self.position, axis=1).max()) + 1.0
