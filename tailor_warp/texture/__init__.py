"""The texture stage: garment textures in sewing-pattern UV space (Tailor, section 3.4).

- :mod:`~tailor_warp.texture.render`: multi-view renders of a garment on its body (depth, normal,
  UV, face, mask, position) with the Warp ray caster, orthographic or perspective
  (:class:`tailor_warp.camera.Camera`), the paper's six equator views by default.
- :mod:`~tailor_warp.texture.bake`: views -> UV texture with ``cos^k`` weights and the paper's
  front/back reweighting, and the inverse re-projection.
"""

from tailor_warp.texture.bake import TexelMap, bake, reproject, sample_texture, texel_map, view_weights
from tailor_warp.texture.render import SurfaceMesh, ViewRender, equator_cameras, garment_surface, render_views

__all__ = [
    "SurfaceMesh",
    "TexelMap",
    "ViewRender",
    "bake",
    "equator_cameras",
    "garment_surface",
    "render_views",
    "reproject",
    "sample_texture",
    "texel_map",
    "view_weights",
]
