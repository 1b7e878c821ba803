"""Strands in the preview pictures: polylines splatted into the ray-cast image with a depth test.

Each strand segment is cut into samples about a pixel apart; a sample is drawn where it lies in
front of the mesh the ray caster hit at that pixel (and in front of every other strand sample
there), in the groom's colour lit the way hair is (Kajiya-Kay: diffuse from the sine of the angle
between the strand and the light, a tight highlight), darker toward the roots where a real groom
shadows itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tailor_warp.camera import Camera

SAMPLE_SPACING_PX = 1.5
DEPTH_TOLERANCE_M = 0.002  # a strand this far behind the hit surface still shows (hair lies on the skin)


@dataclass
class PreviewStrands:
    """Strands to draw: (S, P, 3) points, one sRGB colour in [0, 1]."""

    points: np.ndarray
    color: tuple[float, float, float]


def preview_strands(hair) -> list[PreviewStrands]:
    """The render grooms of a ``Hair`` as strands to draw (guides are left out)."""
    return [PreviewStrands(g.points, g.color_rgb) for g in hair.grooms if g.purpose == "render" and g.strands]


def strand_bounds(strands: list[PreviewStrands], lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The box [lo, hi] grown to hold every strand point."""
    for s in strands:
        flat = s.points.reshape(-1, 3)
        lo, hi = np.minimum(lo, flat.min(axis=0)), np.maximum(hi, flat.max(axis=0))
    return lo, hi


def draw_strands(image: np.ndarray, depth: np.ndarray, camera: Camera, strands: list[PreviewStrands], thickness: int = 1) -> np.ndarray:
    """``image`` (H, W, 3) uint8 with the strands drawn over it where they are in front of ``depth``.

    ``camera`` is the preview's orthographic :class:`tailor_warp.camera.Camera`; ``depth`` its
    ray hits' distances (inf where the ray missed); ``thickness`` the splat's side in pixels.
    """
    height, width = depth.shape
    to_camera = -camera.direction
    key = -0.45 * camera.right + 0.6 * camera.up + 0.66 * to_camera
    key /= np.linalg.norm(key)
    half = (key + to_camera) / np.linalg.norm(key + to_camera)
    pixels, depths, shades = [], [], []
    for strand in strands:
        p = np.asarray(strand.points, dtype=np.float64)
        a, b = p[:, :-1].reshape(-1, 3), p[:, 1:].reshape(-1, 3)
        along = np.tile(np.arange(p.shape[1] - 1) / (p.shape[1] - 1), p.shape[0])
        n = np.maximum(1, np.ceil(np.linalg.norm(b - a, axis=1) / camera.pixel_size() / SAMPLE_SPACING_PX).astype(np.int64))
        segment = np.repeat(np.arange(len(a)), n)
        f = (np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)) / np.repeat(n, n)
        rel = a[segment] + f[:, None] * (b - a)[segment] - camera.position
        col = np.floor(rel @ camera.right / camera.pixel_size() + 0.5 * width).astype(np.int64)
        row = np.floor(0.5 * height - rel @ camera.up / camera.pixel_size()).astype(np.int64)
        z = rel @ camera.direction
        ok = (row >= 0) & (row < height) & (col >= 0) & (col < width)
        ok[ok] = z[ok] <= depth.reshape(-1)[row[ok] * width + col[ok]] + DEPTH_TOLERANCE_M
        segment, f = segment[ok], f[ok]
        tangent = (b - a) / np.maximum(np.linalg.norm(b - a, axis=1, keepdims=True), 1e-12)
        t = tangent[segment]
        diffuse = np.sqrt(np.clip(1.0 - (t @ key) ** 2, 0.0, 1.0))
        highlight = np.sqrt(np.clip(1.0 - (t @ half) ** 2, 0.0, 1.0)) ** 60
        shadow = 0.45 + 0.55 * (along[segment] + f / (p.shape[1] - 1))
        base = _to_linear(np.asarray(strand.color, dtype=np.float64))
        lit = base[None, :] * (0.18 + 0.75 * diffuse * shadow)[:, None] + (0.12 * highlight * shadow)[:, None]
        for dr in range(thickness):
            for dc in range(thickness):
                r, c = row[ok] + dr, col[ok] + dc
                inside = (r < height) & (c < width)
                pixels.append(r[inside] * width + c[inside])
                depths.append(z[ok][inside])
                shades.append(lit[inside])
    out = _to_linear(image.astype(np.float64) / 255.0).reshape(-1, 3)
    if pixels:
        pixel, z, lit = np.concatenate(pixels), np.concatenate(depths), np.concatenate(shades)
        nearest = np.full(height * width, np.inf)
        np.minimum.at(nearest, pixel, z)  # a z-buffer over the strand samples
        front = z == nearest[pixel]
        out[pixel[front]] = lit[front]
    srgb = np.where(out <= 0.0031308, out * 12.92, 1.055 * np.clip(out, 0.0, None) ** (1.0 / 2.4) - 0.055)
    return (np.clip(srgb, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8).reshape(height, width, 3)


def _to_linear(srgb: np.ndarray) -> np.ndarray:
    return np.where(srgb <= 0.04045, srgb / 12.92, ((srgb + 0.055) / 1.055) ** 2.4)
