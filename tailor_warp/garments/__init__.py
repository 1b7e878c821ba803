"""Garment templates: parametric sewing patterns graded to the body, and users' own garments.

A template is a half pattern (see :mod:`tailor_warp.garments.pattern`) graded by the body's
measurements and design parameters (:mod:`~tailor_warp.garments.designs`), meshed into uniform
triangles (:mod:`~tailor_warp.garments.mesher`), wrapped around the body and sewn into one welded
mesh (:mod:`~tailor_warp.garments.placement`, :mod:`~tailor_warp.garments.stitch`), relaxed onto
the body (:mod:`~tailor_warp.garments.relax`), UV-mapped as the flat pattern
(:mod:`~tailor_warp.uv_layout`) and skinned to the body's skeleton
(:mod:`~tailor_warp.garments.skinning`).

Public API:

- ``list_templates(library_dirs=()) -> list[TemplateInfo]``: built-in and user templates.
- ``find_template(name, library_dirs=()) -> TemplateInfo``
- ``build_garment(template, body, design=None, library_dirs=(), edge_length=0.01, name=None,
  device="cpu") -> Garment``: pattern -> mesh -> placed and relaxed -> pattern UVs, skin weights.
- ``retarget_garment(garment, from_vertices, to_body) -> Garment``: onto another body of the same
  topology (skinning plus the body-shape difference), in about a second.
- ``import_garment(path, body, name, category=None, library_dir=None) -> Garment``: a user's OBJ,
  glTF/GLB or USD mesh repaired, UV-mapped, registered to ``body``, optionally added to a library.
- ``registered(vertices, faces, body, category)``: a foreign garment's openings put on the body's
  landmarks and its sleeves and legs turned onto its limbs (:mod:`~tailor_warp.garments.register`);
  ``sewing_pattern(vertices, faces, uv, uv_faces)``: its UVs as a metric sewing pattern, or None.
- ``body_sizes(body) -> Sizes``: what patterns are graded by.

The garment layer's writer and reader are :func:`tailor_warp.usd.garment.write_garment_layer` and
:func:`tailor_warp.usd.garment.read_garments`. Importing this package loads Warp (the
relaxation's kernels), scipy and libigl but not torch; ``tailor templates`` and ``tailor pattern``
(``tailor_warp/templates_command.py``, ``tailor_warp/pattern_command.py``) import it only in ``run``.
"""

from __future__ import annotations

from tailor_warp.garments.build import build_garment
from tailor_warp.garments.importer import import_garment
from tailor_warp.garments.register import registered, sewing_pattern
from tailor_warp.garments.retarget import retarget_garment
from tailor_warp.garments.sizing import Sizes, body_sizes
from tailor_warp.template_library import TemplateInfo, find_template, list_templates

__all__ = [
    "Sizes",
    "TemplateInfo",
    "body_sizes",
    "build_garment",
    "find_template",
    "import_garment",
    "list_templates",
    "registered",
    "retarget_garment",
    "sewing_pattern",
]
