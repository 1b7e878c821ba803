"""L_angle: a barrier on the fitted triangles' small corner angles, so the fit keeps the mesh usable.

For a corner with edge vectors a, b, cot(theta) = (a . b) / |a x b|; the term is the mean over
faces of sum over corners of relu(cot(theta) - cot(theta_0))^2. It is exactly zero while every
angle is at least theta_0 and grows without bound as an angle closes (cot -> infinity), so it only
acts on triangles the other losses are squashing. cot is scale-free: the term is the same in
meters and in the fit's normalized frame, and it does not resist a uniform stretch or shrink.
"""

from __future__ import annotations

import math

import torch


def angle_barrier(vertices: torch.Tensor, faces: torch.Tensor, min_angle_deg: float) -> torch.Tensor:
    """Mean over ``faces`` of sum over corners of relu(cot(angle) - cot(min_angle_deg))^2."""
    p = vertices[faces]  # (F, 3 corners, 3)
    a = p.roll(-1, dims=1) - p  # corner k -> k + 1
    b = p.roll(-2, dims=1) - p  # corner k -> k + 2
    dot = (a * b).sum(-1)
    # |a x b| is twice the face area for all three corners; the clamp keeps a degenerate face finite
    cross = torch.linalg.cross(a[:, 0], b[:, 0]).norm(dim=-1).clamp_min(1e-12)
    excess = torch.relu(dot / cross[:, None] - 1.0 / math.tan(math.radians(min_angle_deg)))
    return (excess**2).sum(1).mean()
