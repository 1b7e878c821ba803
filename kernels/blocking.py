"""Blocking cylinders: keep garment openings (cuffs, hems, neck) from sliding over hands and feet.

Each cylinder is semi-infinite with one closed end: ``end`` is the axis point on the closed cap,
``direction`` the unit axis pointing into the open side, ``radius`` its radius. A point p is inside
when t = (p - end) . direction > 0 and its distance to the axis is below the radius; the loss is
mean_i sum_k t_ik [p_i inside cylinder k], pulling inside points back through the closed end.
The kernel takes plain arrays; placing cylinders from body landmarks is the fit stage's job.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import torch
import warp as wp

from tailor_warp.errors import InvalidParameterError


@dataclass(frozen=True)
class Cylinders:
    """K semi-infinite capped cylinders as plain arrays (see the module docstring)."""

    ends: np.ndarray  # (K, 3)
    directions: np.ndarray  # (K, 3), unit
    radii: np.ndarray  # (K,)
    # float32 copies per torch device, made once: a CUDA graph cannot copy from the host
    _on_device: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __len__(self) -> int:
        return len(self.radii)

    def tensors(self, device: torch.device) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """``(ends, directions, radii)`` as float32 tensors on ``device``."""
        key = str(device)
        if key not in self._on_device:
            self._on_device[key] = tuple(torch.as_tensor(np.ascontiguousarray(a), dtype=torch.float32, device=device)
                                         for a in (self.ends, self.directions, self.radii))
        return self._on_device[key]


def cylinders(ends: np.ndarray, directions: np.ndarray, radii: np.ndarray) -> Cylinders:
    """Checked :class:`Cylinders`; ``directions`` are normalized (zero vectors are rejected)."""
    e = np.asarray(ends, dtype=np.float64).reshape(-1, 3) if np.size(ends) else np.zeros((0, 3))
    d = np.asarray(directions, dtype=np.float64).reshape(-1, 3) if np.size(directions) else np.zeros((0, 3))
    r = np.asarray(radii, dtype=np.float64).reshape(-1)
    if not (len(e) == len(d) == len(r)):
        raise InvalidParameterError(f"cylinders have {len(e)} ends, {len(d)} directions and {len(r)} radii: expected the same count K of each")
    if not (np.isfinite(e).all() and np.isfinite(d).all() and np.isfinite(r).all()):
        raise InvalidParameterError("cylinder ends, directions or radii contain NaN or infinity: expected finite numbers")
    if (r <= 0).any():
        raise InvalidParameterError(f"cylinder radii {r[r <= 0].tolist()} are not positive: expected radii > 0 (meters)")
    norm = np.linalg.norm(d, axis=1)
    if (norm < 1e-12).any():
        raise InvalidParameterError(f"cylinder directions {np.flatnonzero(norm < 1e-12).tolist()} are zero: expected non-zero axis vectors")
    return Cylinders(e, d / norm[:, None], r)


@wp.kernel
def blocking_loss_kernel(
    points: wp.array(dtype=wp.vec3),
    ends: wp.array(dtype=wp.vec3),
    directions: wp.array(dtype=wp.vec3),
    radii: wp.array(dtype=wp.float32),
    scale: float,
    loss: wp.array(dtype=wp.float32),
):
    i, k = wp.tid()
    rel = points[i] - ends[k]
    t = wp.dot(rel, directions[k])
    if t > 0.0:
        radial = rel - t * directions[k]
        if wp.dot(radial, radial) < radii[k] * radii[k]:
            wp.atomic_add(loss, 0, t * scale)
