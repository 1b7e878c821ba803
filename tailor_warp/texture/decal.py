"""A text-free decal: a user's image placed on a garment's chest or back through a projection.

The image is laid into an orthographic front (chest) or back view of the garment, centred on the
garment's midline at :data:`PLACEMENT_HEIGHT` of its height, ``width_cm`` wide, and baked into
the pattern texture like any view (:func:`tailor_warp.texture.bake.bake`, premultiplied by the
image's alpha), so it follows the cloth's curvature and lands on whichever panels the
projection crosses. The albedo is composited over in linear light.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tailor_warp.camera import Camera
from tailor_warp.errors import InputFileError, InvalidParameterError
from tailor_warp.texture.bake import bake
from tailor_warp.texture.procedural import linear_from_srgb, srgb_from_linear
from tailor_warp.texture.render import render_views
from tailor_warp.types import Garment

PLACEMENTS = {"chest": np.array([0.0, 0.0, -1.0]), "back": np.array([0.0, 0.0, 1.0])}  # view directions
PLACEMENT_HEIGHT = 0.72  # of the garment's height above its lowest point: the chest / upper back
_VIEW_PIXELS = 1024


def read_decal(path: Path | str) -> np.ndarray:
    """(H, W, 4) float32 RGBA in [0, 1] (sRGB colour) read with OpenImageIO; opaque where the file has no alpha."""
    import OpenImageIO as oiio

    image = oiio.ImageBuf(str(path))
    if image.has_error or image.spec().nchannels < 3:
        raise InputFileError(f"decal {str(path)!r} could not be read as an RGB(A) image: {image.geterror() or 'too few channels'}")
    pixels = np.asarray(image.get_pixels(oiio.FLOAT), dtype=np.float32)
    if pixels.shape[2] == 3:
        pixels = np.concatenate([pixels, np.ones_like(pixels[:, :, :1])], axis=2)
    return pixels[:, :, :4]


def apply_decal(albedo: np.ndarray, garment: Garment, decal: np.ndarray, placement: str = "chest", width_cm: float = 20.0,
                occluders: tuple | list = (), device: str | None = None) -> tuple[np.ndarray, float]:
    """``albedo`` (S, S, 3 sRGB) with ``decal`` (H, W, 4 RGBA) composited on; also the fraction of it that landed."""
    if placement not in PLACEMENTS:
        raise InvalidParameterError(f"decal placement {placement!r} is unknown: expected one of {', '.join(PLACEMENTS)}")
    if not width_cm > 0.0:
        raise InvalidParameterError(f"decal width {width_cm!r} cm is invalid: expected a positive width")
    lo, hi = garment.vertices.min(axis=0), garment.vertices.max(axis=0)
    direction = PLACEMENTS[placement]
    centre = np.array([0.0, lo[1] + PLACEMENT_HEIGHT * (hi[1] - lo[1]), 0.5 * (lo[2] + hi[2])])
    extent = 1.2 * width_cm / 100.0 * max(1.0, decal.shape[0] / decal.shape[1])
    reach = float(np.linalg.norm(hi - lo)) + 1.0
    camera = Camera.looking_along(centre - reach * direction, direction, np.array([0.0, 1.0, 0.0]), _VIEW_PIXELS, _VIEW_PIXELS,
                                  ortho_pixel_size=extent / _VIEW_PIXELS)
    render = render_views(garment.vertices, garment.faces, garment.uv, garment.uv_faces, [camera], occluders, device)[0]
    image = _placed(decal, camera, width_cm / 100.0)
    size = albedo.shape[0]
    rgba = np.concatenate([linear_from_srgb(image[:, :, :3]) * image[:, :, 3:], image[:, :, 3:]], axis=2)
    baked, weight = bake([rgba], [render], size, front_back=None)
    alpha = np.where(weight > 0.0, baked[:, :, 3], 0.0)[:, :, None]
    linear = linear_from_srgb(albedo) * (1.0 - alpha) + np.where(weight[:, :, None] > 0.0, baked[:, :, :3], 0.0)
    landed = float((image[:, :, 3] * render.mask).sum() / max(image[:, :, 3].sum(), 1e-9))
    return srgb_from_linear(linear).astype(np.float32), landed


def _placed(decal: np.ndarray, camera: Camera, width: float) -> np.ndarray:
    """The decal resampled into the view: ``width`` meters wide, centred, transparent around it."""
    import OpenImageIO as oiio

    pixel = camera.pixel_size()
    cols = max(round(width / pixel), 1)
    rows = max(round(cols * decal.shape[0] / decal.shape[1]), 1)
    resized = oiio.ImageBufAlgo.resize(oiio.ImageBuf(np.ascontiguousarray(decal)), roi=oiio.ROI(0, cols, 0, rows, 0, 1, 0, 4))
    pixels = np.clip(np.asarray(resized.get_pixels(oiio.FLOAT)), 0.0, 1.0)
    out = np.zeros((camera.height, camera.width, 4), dtype=np.float32)
    top, left = (camera.height - rows) // 2, (camera.width - cols) // 2
    out[top : top + rows, left : left + cols] = pixels[: camera.height, : camera.width]
    return out
