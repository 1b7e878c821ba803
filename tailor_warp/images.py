"""Images: files written with OpenImageIO, atomically (8-bit sRGB PNGs and texture maps), and bilinear lookups at USD ``st``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tailor_warp.atomic import atomic_path


def write_png(path: Path | str, image: np.ndarray) -> Path:
    """Write an (H, W, 3) uint8 sRGB image as a PNG at ``path``; returns the path."""
    import OpenImageIO as oiio

    return write_image(Path(path), np.ascontiguousarray(image, dtype=np.uint8), oiio.UINT8, "sRGB", OSError)


def write_image(path: Path, pixels: np.ndarray, kind, color_space: str, error: type[OSError],
                compression: str | None = None) -> Path:
    """Write (H, W, C) ``pixels`` as OpenImageIO type ``kind`` tagged ``color_space`` at ``path``,
    atomically (a failed write leaves no partial file); returns the path.

    The format follows the suffix; ``compression`` is OpenImageIO's ``Compression`` attribute
    (``"jpeg:90"``). A file OpenImageIO cannot create or write raises ``error``: the layer
    writers' textures raise ``OutputPathError``, :func:`write_png` a plain ``OSError``.
    """
    import OpenImageIO as oiio

    with atomic_path(path) as tmp:
        out = oiio.ImageOutput.create(str(tmp))
        if out is None:
            raise error(f"OpenImageIO cannot write {str(path)!r}: {oiio.geterror()}")
        spec = oiio.ImageSpec(pixels.shape[1], pixels.shape[0], pixels.shape[2], kind)
        spec.attribute("oiio:ColorSpace", color_space)
        if compression is not None:
            spec.attribute("Compression", compression)
        ok = out.open(str(tmp), spec) and out.write_image(np.ascontiguousarray(pixels))
        out.close()
        if not ok:
            raise error(f"OpenImageIO could not write {str(path)!r}: {out.geterror()}")
    return path


def bilinear_at_st(image: np.ndarray, st: np.ndarray) -> np.ndarray:
    """(N, C) bilinear lookups of an (H, W, C) image at (N, 2) USD ``st``, clamped to the edge texels.

    ``st`` (0, 0) is the bottom-left corner of the image and texel centres sit half a texel in, as
    renderers read USD textures; the result keeps the precision of ``image`` times float64 weights,
    so each caller casts it as its consumer needs (the preview shades in float64, bakes store float32).
    """
    rows, cols = image.shape[:2]
    x = np.clip(st[:, 0] * cols - 0.5, 0.0, cols - 1.0)
    y = np.clip((1.0 - st[:, 1]) * rows - 0.5, 0.0, rows - 1.0)
    x0, y0 = np.floor(x).astype(np.int64), np.floor(y).astype(np.int64)
    x1, y1 = np.minimum(x0 + 1, cols - 1), np.minimum(y0 + 1, rows - 1)
    fx, fy = (x - x0)[:, None], (y - y0)[:, None]
    top = image[y0, x0] * (1 - fx) + image[y0, x1] * fx
    bottom = image[y1, x0] * (1 - fx) + image[y1, x1] * fx
    return top * (1 - fy) + bottom * fy
