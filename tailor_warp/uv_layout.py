"""Pattern pieces packed into the unit UV square at one texel density, grain along V.

Pieces keep their orientation (the pattern's v, the fabric grain, stays along texture V) and
their relative size (one scale for all, so a print has the same size on every panel). They are
packed on shelves, tallest first, into a square-ish strip, with a gutter between islands so
texture filtering never bleeds one panel into another.
"""

from __future__ import annotations

import numpy as np

GUTTER = 0.02  # m of pattern space between islands


def pack_pieces(uv: np.ndarray, piece_of_uv: np.ndarray) -> np.ndarray:
    """Texture coordinates in [0, 1]² for pattern-space ``uv`` (meters), island by island."""
    pieces = np.unique(piece_of_uv)
    lo = np.array([uv[piece_of_uv == p].min(axis=0) for p in pieces])
    size = np.array([uv[piece_of_uv == p].max(axis=0) for p in pieces]) - lo
    width = max(float(np.sqrt((size + GUTTER).prod(axis=1).sum()) * 1.15), float(size[:, 0].max()) + GUTTER)
    order = np.argsort(-size[:, 1], kind="stable")
    offset = np.zeros_like(lo)
    x = y = shelf = 0.0
    for i in order:
        if x > 0 and x + size[i, 0] > width:
            x, y, shelf = 0.0, y + shelf + GUTTER, 0.0
        offset[i] = (x, y)
        x += size[i, 0] + GUTTER
        shelf = max(shelf, size[i, 1])
    extent = max(float((offset + size)[:, 0].max()), float((offset + size)[:, 1].max()))
    out = np.empty_like(uv, dtype=np.float64)
    for k, p in enumerate(pieces):
        sel = piece_of_uv == p
        out[sel] = (uv[sel] - lo[k] + offset[k]) / extent
    return out.astype(np.float32)
