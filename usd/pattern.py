"""The sewing pattern on a garment Mesh.

Beside the packed texture ``st``, the garment layer carries the pattern it is sewn from:

- ``primvars:tailor:pattern`` (float2[], face-varying, indexed like ``st``): every corner's panel
  coordinates in meters, grain along the second axis; a panel laid flat is its triangles drawn
  with these coordinates.
- ``tailor:patternOutlineSizes`` / ``tailor:patternOutlinePanels`` / ``tailor:patternOutlineIndices``
  (int[]): each panel's boundary loops as indices into the pattern primvar's values, one run of
  ``sizes[i]`` indices per loop, loop ``i`` belonging to panel ``panels[i]`` (an index into
  ``tailor:panels``); the first loop of a panel is its outline.
- ``tailor:seamIndices`` (int[], 4 per sewn edge): ``a0 a1 b0 b1``, the two sides of one mesh
  edge sewn from two panel edges, as pattern indices (``a0`` and ``b0`` meet at one 3D vertex).
"""

from __future__ import annotations

import numpy as np
from pxr import Sdf, Usd, UsdGeom, Vt

from tailor_warp.sewing import garment_seams, panel_outlines
from tailor_warp.types import Garment
from tailor_warp.usd.stage import set_tailor_attribute

PATTERN_PRIMVAR = "tailor:pattern"


def author_pattern(prim: Usd.Prim, garment: Garment) -> None:
    """Write the garment's pattern on ``prim`` (when it has one)."""
    if garment.pattern_uv is None:
        return
    primvar = UsdGeom.PrimvarsAPI(prim).CreatePrimvar(PATTERN_PRIMVAR, Sdf.ValueTypeNames.Float2Array, UsdGeom.Tokens.faceVarying)
    primvar.Set(Vt.Vec2fArray.FromNumpy(np.asarray(garment.pattern_uv, dtype=np.float32)))
    primvar.SetIndices(Vt.IntArray.FromNumpy(np.asarray(garment.uv_faces, dtype=np.int32).reshape(-1)))
    sizes, panels, indices = [], [], []
    for p, loops in enumerate(panel_outlines(garment.uv_faces, garment.panel_of_face, len(garment.panels))):
        for loop in loops:
            sizes.append(len(loop))
            panels.append(p)
            indices.append(loop)

    def ints(name: str, values) -> None:
        array = np.asarray(values, dtype=np.int32).reshape(-1)
        set_tailor_attribute(prim, name, Sdf.ValueTypeNames.IntArray, Vt.IntArray.FromNumpy(array))

    ints("patternOutlineSizes", sizes)
    ints("patternOutlinePanels", panels)
    ints("patternOutlineIndices", np.concatenate(indices) if indices else [])
    seams = garment_seams(garment)
    ints("seamIndices", np.concatenate([seams.a, seams.b], axis=1))


def read_pattern(prim: Usd.Prim) -> np.ndarray | None:
    """The pattern_uv authored on ``prim``; ``None`` where it has none."""
    primvar = UsdGeom.PrimvarsAPI(prim).GetPrimvar(PATTERN_PRIMVAR)
    return np.asarray(primvar.Get(), dtype=np.float64) if primvar and primvar.HasValue() else None


__all__ = ["PATTERN_PRIMVAR", "author_pattern", "read_pattern"]
