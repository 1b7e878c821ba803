"""Image files: 8-bit sRGB PNGs written with OpenImageIO, atomically."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tailor_warp.atomic import atomic_path


def write_png(path: Path | str, image: np.ndarray) -> Path:
    """Write an (H, W, 3) uint8 sRGB image as a PNG at ``path``; returns the path."""
    import OpenImageIO as oiio

    pixels = np.ascontiguousarray(image, dtype=np.uint8)
    path = Path(path)
    with atomic_path(path) as tmp:
        out = oiio.ImageOutput.create(str(tmp))
        if out is None:
            raise OSError(f"OpenImageIO cannot write {str(path)!r}: {oiio.geterror()}")
        spec = oiio.ImageSpec(pixels.shape[1], pixels.shape[0], 3, oiio.UINT8)
        spec.attribute("oiio:ColorSpace", "sRGB")
        ok = out.open(str(tmp), spec) and out.write_image(pixels)
        out.close()
        if not ok:
            raise OSError(f"OpenImageIO could not write {str(path)!r}: {out.geterror()}")
    return path
