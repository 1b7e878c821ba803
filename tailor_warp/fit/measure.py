"""Measurement guidance, the offline default: the garment's own measurements pulled to the targets.

Every measurement is a differentiable function of the garment's vertices (meters, torch) read off
its labelled boundary loops or its surface samples:

- ``hem_height``: mean height above the floor of the vertices of every ``hem*`` loop; the loss
  pulls every hem vertex to the target (the root mean square of their deviations), so the hem
  comes out level, not only right on average.
- ``sleeve_end``: mean over ``cuff*`` loops of the loop centroid's position along its arm, as arc
  length from the shoulder over the elbow to the wrist (projected onto the nearer bone); the loss
  pulls each cuff to the target (root mean square over the cuffs), so both sleeves end alike.
- ``ease``: mean signed distance to the body of surface samples in the fitted band (see
  :mod:`tailor_warp.fit.targets`); the distance's gradient is the unit vector from the closest
  body point, held fixed, which is exact.
- ``flare``: summed perimeter of the hem loops over the template's.
- ``neckline_depth``: neck base height minus a soft minimum (5 mm temperature) of the heights of
  the ``neck*`` loop vertices in front of the neck.

The loss is the sum of squared errors in the fit's normalized units (error / scale; flare's error
as a hem circumference), so each target weighs like a distance in the frame the other losses use.
"""

from __future__ import annotations

import numpy as np
import torch
import warp as wp

from tailor_warp.fit.targets import Target, ease_band
from tailor_warp.kernels import BodyMesh, sample_surface
from tailor_warp.kernels.torch_bridge import closest_on_body
from tailor_warp.types import Body, Garment

EASE_SAMPLES = 4000
NECK_SOFTMIN = 0.005
RMS_FLOOR = 1e-5  # m: keeps the root mean square differentiable at a perfect fit


def loops_labelled(garment: Garment, prefix: str) -> list[tuple[str, np.ndarray]]:
    """``(label, loop)`` for every boundary loop whose label starts with ``prefix``."""
    return [(label, np.asarray(loop)) for label, loops in garment.boundaries.items()
            if label.startswith(prefix) for loop in loops if len(loop) >= 3]


class GarmentMeasures:
    """The measurements of one garment on one body, as differentiable functions of its vertices."""

    def __init__(self, garment: Garment, body: Body, body_mesh: BodyMesh, device: str = "cpu") -> None:
        """Index tensors live on ``device``, where the vertices to measure will be (a CUDA graph
        cannot copy them from the host)."""
        self.body_mesh = body_mesh
        self.floor = float(body.vertices[:, 1].min())

        def indices(a) -> torch.Tensor:
            return torch.as_tensor(np.asarray(a), dtype=torch.int64, device=device)

        self.faces = indices(garment.faces)
        hems = loops_labelled(garment, "hem")
        self.hem_loops = [indices(loop) for _, loop in hems]
        self.hem_vertices = torch.cat(self.hem_loops) if hems else None
        lm = body.landmarks
        self.cuffs = []
        for label, loop in loops_labelled(garment, "cuff"):
            side = "left" if label.endswith("left") else "right" if label.endswith("right") else \
                ("left" if garment.vertices[loop, 0].mean() > 0 else "right")  # the body's left is +X
            arm = np.stack([lm[f"shoulder_{side}"], lm[f"elbow_{side}"], lm[f"wrist_{side}"]])
            self.cuffs.append((indices(loop), torch.as_tensor(arm, device=device)))
        neck = [loop for _, loop in loops_labelled(garment, "neck")]
        self.neck_base = lm["neck_base"]
        front = [loop[garment.vertices[loop, 2] > self.neck_base[2]] for loop in neck]
        front = [f for f in front if len(f)]
        self.neck_front = indices(np.concatenate(front)) if front else None
        self.band = ease_band(body, garment.category)
        self.hem_perimeter0 = float(self.hem_perimeter(torch.as_tensor(garment.vertices, device=device))) if hems else 0.0

    def hem_perimeter(self, v: torch.Tensor) -> torch.Tensor:
        return sum((v[loop] - v[loop.roll(-1)]).norm(dim=1).sum() for loop in self.hem_loops)

    def cuff_positions(self, v: torch.Tensor) -> torch.Tensor:
        """(C,) each cuff's position along its arm."""
        return torch.stack([_arc_position(v[loop].mean(0), arm.to(v)) for loop, arm in self.cuffs])

    def errors(self, v: torch.Tensor, targets: list[Target], seed: int | torch.Tensor = 0) -> dict[str, torch.Tensor]:
        """Each target's error in meters as the loss sees it: per hem vertex and per cuff (root mean
        square), flare as a hem circumference, the others as measured minus target.

        Nothing here waits for the device (``seed`` may be a device tensor), so a CUDA graph can
        capture it: an ease band without samples gives an ease error of zero."""
        measured = self.measure(v, seed=seed, kinds={t.kind for t in targets} - {"hem_height", "sleeve_end", "ease"})
        errors = {}
        for t in targets:
            if t.kind == "hem_height":
                deviation = v[self.hem_vertices, 1] - self.floor - t.value
            elif t.kind == "sleeve_end":
                deviation = self.cuff_positions(v) - t.value
            elif t.kind == "ease":
                ease, count = self.ease(v, seed)
                errors[t.kind] = (ease - t.value) * (count > 0)
                continue
            else:
                if t.kind in measured:
                    errors[t.kind] = (measured[t.kind] - t.value) * (self.hem_perimeter0 if t.kind == "flare" else 1.0)
                continue
            errors[t.kind] = (deviation.square().mean() + RMS_FLOOR**2).sqrt()
        return errors

    def measure(self, v: torch.Tensor, seed: int | torch.Tensor = 0, kinds: set[str] | None = None) -> dict[str, torch.Tensor]:
        """The measurements this garment has (of ``kinds``, default all), from vertices ``v`` (V, 3) in meters."""
        out: dict[str, torch.Tensor] = {}
        if self.hem_vertices is not None:
            out["hem_height"] = v[self.hem_vertices, 1].mean() - self.floor
            out["flare"] = self.hem_perimeter(v) / self.hem_perimeter0
        if self.cuffs:
            out["sleeve_end"] = self.cuff_positions(v).mean()
        if self.neck_front is not None:
            y = v[self.neck_front, 1]
            softmin = -NECK_SOFTMIN * torch.logsumexp(-y / NECK_SOFTMIN, dim=0)
            out["neckline_depth"] = float(self.neck_base[1]) - softmin
        if kinds is None or "ease" in kinds:
            ease, count = self.ease(v, seed)
            if int(count) > 0:  # a band without samples has no ease
                out["ease"] = ease
        return out

    def ease(self, v: torch.Tensor, seed: int | torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """``(mean signed distance to the body of the samples in the ease band, their count)``; the
        mean is 0 when the count is."""
        points, _, _ = sample_surface(v, self.faces.to(v.device), EASE_SAMPLES, seed=seed)
        low, high, half_width = self.band
        keep = ((points[:, 1] > low) & (points[:, 1] < high) & (points[:, 0].abs() < half_width)).to(v.dtype)
        closest, signs = closest_on_body(points.detach().to(self.body_mesh_device), self.body_mesh)
        distance = signs.to(v) * (points - closest.to(v)).norm(dim=1)
        count = keep.sum()
        return (keep * distance).sum() / count.clamp(min=1.0), count

    @property
    def body_mesh_device(self) -> torch.device:
        return wp.device_to_torch(self.body_mesh.device)


def _arc_position(point: torch.Tensor, arm: torch.Tensor) -> torch.Tensor:
    """Arc length from ``arm[0]`` of ``point`` projected onto the polyline ``arm`` (shoulder, elbow, wrist).

    The bone nearest the point is picked on the device (no Python branch on a tensor, and a gather,
    not an index by a 0-d tensor, which torch reads back), so a fit iteration on CUDA never waits
    for the GPU here.
    """
    a, b = arm[:-1], arm[1:]
    axis = b - a
    length = axis.norm(dim=1)
    t = ((point - a) * axis).sum(1) / length  # distance along each bone, unclamped
    distance = (point - (a + axis * (t / length).clamp(0, 1)[:, None])).norm(dim=1)
    start = torch.cat([length.new_zeros(1), length.cumsum(0)[:-1]])
    return (start + t).gather(0, distance.argmin().reshape(1)).squeeze(0)


class MeasureGuidance:
    """L_guidance from measurement targets (see the module docstring); vertices come normalized."""

    capturable = True  # nothing in the loss waits for the device or depends on a host-side iteration

    def __init__(self, measures: GarmentMeasures, targets: list[Target], center: np.ndarray, scale: float) -> None:
        self.measures = measures
        self.targets = targets
        self.center = torch.as_tensor(center, device=measures.faces.device)
        self.scale = float(scale)

    def loss(self, vertices: torch.Tensor, faces: torch.Tensor, iteration: int | torch.Tensor, iterations: int) -> torch.Tensor:
        if not self.targets:
            return vertices.new_zeros(())
        v = vertices * self.scale + self.center.to(vertices)
        errors = self.measures.errors(v, self.targets, seed=iteration)
        return sum((e / self.scale) ** 2 for e in errors.values())
