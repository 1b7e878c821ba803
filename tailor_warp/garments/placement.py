"""Panels wrapped around the body parts they cover: the garment's starting shape before relaxing.

Every level of a part (a height of the torso or a leg, a distance along the arm) carries a ring:
an ellipse around the torso shaped like the body's own section there, or a circle around a limb's
axis, with the girth the pattern asks for. A panel point at level v lands on that ring at an arc
position given by its u (see :class:`tailor_warp.garments.pattern.Placement`). Tops bend over the
shoulders: above the armpits the ring flattens toward the shoulder line, so a front and a back
panel meet along their shoulder seam on top of the body.
"""

from __future__ import annotations

import numpy as np

from tailor_warp.errors import InvalidParameterError
from tailor_warp.garments.pattern import Panel, Placement
from tailor_warp.garments.sizing import Sizes

SHOULDER_LIFT = 0.02  # m the shoulder seam is placed above the top of the body
DOME = 0.13  # m below the shoulder line over which a top curves from upright to flat
_PHI = np.linspace(0.0, 2.0 * np.pi, 257)


def ellipse_points(s: np.ndarray, girth: np.ndarray, aspect: np.ndarray) -> np.ndarray:
    """(x, z) on ellipses of perimeter ``girth`` and depth/width ``aspect`` at arc length ``s``.

    Arc length runs from the front (0, +b) toward +x.
    """
    x, z = np.broadcast_to(np.sin(_PHI), (len(s), len(_PHI))), aspect[:, None] * np.cos(_PHI)
    arc = np.concatenate([np.zeros((len(s), 1)), np.cumsum(np.hypot(np.diff(x, axis=1), np.diff(z, axis=1)), axis=1)], axis=1)
    scale = girth / arc[:, -1]  # semi-width a
    target = np.mod(s, girth) / scale
    k = np.clip((arc < target[:, None]).sum(axis=1) - 1, 0, len(_PHI) - 2)
    rows = np.arange(len(s))
    t = (target - arc[rows, k]) / np.maximum(arc[rows, k + 1] - arc[rows, k], 1e-12)
    phi = _PHI[k] + t * (_PHI[k + 1] - _PHI[k])
    return np.stack([scale * np.sin(phi), scale * aspect * np.cos(phi)], axis=1)


def horizontal_extent(outline: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(u_min, u_max) of the closed ``outline`` along the horizontal lines at heights ``v``."""
    lo_v, hi_v = outline[:, 1].min(), outline[:, 1].max()
    y = np.clip(v, lo_v + 1e-7, hi_v - 1e-7)[:, None]
    a, b = outline, np.roll(outline, -1, axis=0)
    crosses = (a[None, :, 1] > y) != (b[None, :, 1] > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        u = a[None, :, 0] + (y - a[None, :, 1]) * (b[None, :, 0] - a[None, :, 0]) / (b[None, :, 1] - a[None, :, 1])
    return np.where(crosses, u, np.inf).min(axis=1), np.where(crosses, u, -np.inf).max(axis=1)


def _arc(placement: Placement, turns: tuple[float, float], girth: np.ndarray, points: np.ndarray, outline: np.ndarray) -> np.ndarray:
    u = points[:, 0]
    if placement.anchor == "center":
        return turns[0] * girth + u
    if placement.anchor != "span":
        raise InvalidParameterError(f"placement anchor {placement.anchor!r} is unknown: expected 'center' or 'span'")
    lo, hi = horizontal_extent(outline, points[:, 1])
    t = np.clip((u - lo) / np.maximum(hi - lo, 1e-9), 0.0, 1.0)
    return girth * (turns[0] + (turns[1] - turns[0]) * t)


def _torso(sizes: Sizes, y: np.ndarray, s: np.ndarray, girth: np.ndarray) -> np.ndarray:
    body_girth, hw, hd, cz = sizes.torso_at(y)
    aspect = np.clip(hd / np.maximum(hw, 1e-6), 0.45, 1.0)
    # a ring much larger than the body (a flared hem) hangs rounder than the body's section
    aspect = aspect + (1.0 - aspect) * np.clip(2.0 * (girth / np.maximum(body_girth, 1e-6) - 1.2), 0.0, 1.0)
    xz = ellipse_points(s, girth, aspect)
    return np.stack([xz[:, 0], y, cz + xz[:, 1]], axis=1)


def shoulder_line(sizes: Sizes, x: np.ndarray) -> np.ndarray:
    """Height of a top's shoulder seam above lateral position ``x``, as placed on the body."""
    (nx, ny), (sx, sy) = sizes.neck_point, sizes.shoulder_point
    return np.interp(np.abs(x), [nx, sx], [ny, sy]) + SHOULDER_LIFT


def shoulder_excess(sizes: Sizes) -> float:
    """How much longer a panel is over the shoulder dome than the dome is high.

    The dome (see :func:`_shoulder_flatten`) is a quarter of a parabola from the torso's half
    depth at the armpits to the seam; patterns add this much above the shoulder line so the
    front and back reach the seam without stretching.
    """
    _, _, depth, _ = sizes.torso_at(np.array([sizes.heights["armpit"]]))
    t = np.linspace(0.0, 1.0, 400)
    y, z = DOME * t, float(depth[0]) * np.sqrt(1.0 - t)
    return float(np.hypot(np.diff(y), np.diff(z)).sum()) - DOME


def _shoulder_flatten(sizes: Sizes, p: np.ndarray) -> np.ndarray:
    """Bend a top's torso over the shoulders: depth shrinks to nothing at the shoulder line.

    Panels reach ``shoulder_excess`` above the shoulder line, so the band below it is squeezed
    in height to end at the line; curving over the dome gives that length back.
    """
    ridge = shoulder_line(sizes, p[:, 0])
    start = ridge - DOME
    excess = shoulder_excess(sizes)
    y = np.where(p[:, 1] > start, start + (p[:, 1] - start) * DOME / (DOME + excess), p[:, 1])
    factor = np.sqrt(np.clip((ridge - y) / DOME, 0.0, 1.0))
    _, _, _, cz = sizes.torso_at(y)
    out = p.copy()
    out[:, 2] = cz + (p[:, 2] - cz) * factor
    out[:, 1] = np.minimum(y, ridge)
    return out


def _limb_frame(axis_points: np.ndarray, level: np.ndarray, by_height: bool) -> tuple[np.ndarray, np.ndarray]:
    """Centre and unit tangent (pointing toward the body) of a limb axis polyline at ``level``.

    Arms are measured by distance from the shoulder joint (negative toward the wrist, positive
    past the joint); legs by height.
    """
    p0, p1, p2 = axis_points
    if by_height:
        ys = np.array([p2[1], p1[1], p0[1]])
        f = np.clip(level, ys[0] - 1.0, ys[2] + 1.0)
        center = np.stack([np.interp(f, ys, [p2[k], p1[k], p0[k]]) for k in range(3)], axis=1)
        # beyond the ends, continue straight along the end segments
        below, above = f < ys[0], f > ys[2]
        center[below] = p2 + (p2 - p1) * ((ys[0] - f[below]) / (p1[1] - p2[1]))[:, None]
        center[above] = p0 + (p0 - p1) * ((f[above] - ys[2]) / (p0[1] - p1[1]))[:, None]
        d_upper, d_lower = (p0 - p1), (p1 - p2)
        w = np.clip((level - (p1[1] - 0.05)) / 0.1, 0.0, 1.0)[:, None]
    else:
        upper, lower = np.linalg.norm(p1 - p0), np.linalg.norm(p2 - p1)
        d_upper, d_lower = (p0 - p1) / upper, (p1 - p2) / lower
        along = -level  # distance from the shoulder toward the wrist
        center = np.where((along <= upper)[:, None], p0 - d_upper * along[:, None], p1 - d_lower * (along - upper)[:, None])
        w = np.clip((upper + 0.05 - along) / 0.1, 0.0, 1.0)[:, None]
    tangent = w * d_upper / np.linalg.norm(d_upper) + (1 - w) * d_lower / np.linalg.norm(d_lower)
    return center, tangent / np.linalg.norm(tangent, axis=1, keepdims=True)


def _arm_axis(sizes: Sizes, bone: str) -> np.ndarray:
    """The arm's axis (shoulder joint, elbow, wrist), or with ``bone`` one bone's straight line
    through the elbow, as long as the arm on both sides of it."""
    shoulder, elbow, wrist = sizes.arm_axis
    if bone == "upper":
        return np.stack([shoulder, elbow, elbow + (elbow - shoulder) * np.linalg.norm(wrist - elbow) / np.linalg.norm(elbow - shoulder)])
    if bone == "lower":
        return np.stack([elbow - (wrist - elbow) * np.linalg.norm(elbow - shoulder) / np.linalg.norm(wrist - elbow), elbow, wrist])
    if bone:
        raise InvalidParameterError(f"arm placement bone {bone!r} is unknown: expected 'upper', 'lower' or none")
    return sizes.arm_axis


def _limb(center: np.ndarray, tangent: np.ndarray, s: np.ndarray, girth: np.ndarray) -> np.ndarray:
    front = np.array([0.0, 0.0, 1.0]) - tangent[:, 2:3] * tangent
    front /= np.linalg.norm(front, axis=1, keepdims=True)
    side = np.cross(tangent, front)
    theta = 2.0 * np.pi * s / girth
    radius = (girth / (2.0 * np.pi))[:, None]
    return center + radius * (np.cos(theta)[:, None] * front + np.sin(theta)[:, None] * side)


def _cone(sizes: Sizes, pl: Placement, points: np.ndarray) -> np.ndarray:
    """The wrap of an annulus piece around the cone of ``pl``, isometric, or fluted (see Placement)."""
    rel = points - [0.0, pl.apex]
    rho = np.linalg.norm(rel, axis=1)
    alpha = np.arctan2(rel[:, 0], -rel[:, 1])  # 0 straight down the fold, positive toward +u
    k = pl.spread
    theta = np.angle(np.exp(1j * (2.0 * np.pi * pl.turn + alpha / k)))  # in [-pi, pi], 0 at the front
    _, _, _, cz = sizes.torso_at(np.array([pl.apex_height]))
    if not pl.flutes:
        y = pl.apex_height - rho * np.sqrt(1.0 - k * k)
        return np.stack([k * rho * np.sin(theta), y, cz[0] + k * rho * np.cos(theta)], axis=1)
    below = np.maximum(rho - pl.top_rho, 0.0)
    y = pl.apex_height - pl.top_rho * np.sqrt(1.0 - k * k) - below * np.sqrt(1.0 - pl.hang**2)
    mean = k * pl.top_rho + pl.hang * below
    radius, theta = _fluted_ring(mean, k * rho, pl.flutes, theta)
    return np.stack([radius * np.sin(theta), y, cz[0] + radius * np.cos(theta)], axis=1)


def _fluted_ring(mean: np.ndarray, radius: np.ndarray, flutes: int, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Where points at angles ``theta`` (N,) of circles of ``radius`` (N,) land on wavy rings
    ``r(phi) = mean + a cos(flutes phi)`` as long as those circles: (radius on the ring, phi), each
    point as far along its ring (by arc length from phi = 0) as it was along its circle.

    Each ring's amplitude ``a`` (0 where ``mean >= radius``) is found by bisection on the ring's
    length, summed over :data:`_PHI`; ``a < mean``, so a ring never passes through its axis.
    """
    dphi = np.diff(_PHI)

    def lengths(a: np.ndarray) -> np.ndarray:  # (N, len(_PHI)) arc length from phi = 0
        r = mean[:, None] + a[:, None] * np.cos(flutes * _PHI)
        dr = -flutes * a[:, None] * np.sin(flutes * _PHI)
        speed = np.hypot(r, dr)
        return np.concatenate([np.zeros((len(a), 1)), np.cumsum(0.5 * (speed[:, 1:] + speed[:, :-1]) * dphi, axis=1)], axis=1)

    target = 2.0 * np.pi * radius
    low, high = np.zeros_like(mean), np.where(mean < radius, 0.95 * mean, 0.0)
    for _ in range(40):
        mid = 0.5 * (low + high)
        short = lengths(mid)[:, -1] < target
        low, high = np.where(short, mid, low), np.where(short, high, mid)
    a = 0.5 * (low + high)
    along = lengths(a)
    walked = np.abs(theta) / (2.0 * np.pi) * along[:, -1]
    phi = np.array([np.interp(w, s, _PHI) for w, s in zip(walked, along)])
    return mean + a * np.cos(flutes * phi), np.sign(theta) * phi


def place_panel(panel: Panel, points: np.ndarray, outline: np.ndarray, sizes: Sizes) -> np.ndarray:
    """3D positions (N, 3) of a left-side panel's 2D ``points`` wrapped around its body part."""
    pl = panel.placement
    if pl.anchor == "cone":
        return _cone(sizes, pl, points)
    level = points[:, 1] + pl.v0
    girth = np.interp(level, pl.levels, pl.girths)
    s = _arc(pl, (pl.turn, pl.turn_end), girth, points, outline)
    if pl.part == "torso":
        p = _torso(sizes, level, s, girth)
        return _shoulder_flatten(sizes, p) if pl.anchor == "center" else p
    if pl.part == "arm":
        return _limb(*_limb_frame(_arm_axis(sizes, pl.bone), level, by_height=False), s, girth)
    if pl.part == "leg":
        p = _limb(*_limb_frame(sizes.leg_axis, level, by_height=True), s, girth)
        if pl.hip_blend is None:
            return p
        low, high = pl.hip_blend
        w = np.clip((level - low) / max(high - low, 1e-6), 0.0, 1.0)
        w = (w * w * (3 - 2 * w))[:, None]
        hip_girth = np.interp(level, pl.hip_levels, pl.hip_girths)
        hip = _torso(sizes, level, _arc(pl, pl.hip_turns, hip_girth, points, outline), hip_girth)
        return (1 - w) * p + w * hip
    raise InvalidParameterError(f"panel {panel.name!r} placement part {pl.part!r} is unknown: expected torso, arm or leg")
