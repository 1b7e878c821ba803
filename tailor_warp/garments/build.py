"""From a template name and a body to a relaxed, skinned garment: the built-in pipeline.

pattern (graded by the body) -> panels meshed, wrapped and sewn -> relaxed onto the body ->
pattern UVs packed -> skin weights transferred. Imported templates skip the pattern: their stored
mesh is retargeted from the body it was imported on.
"""

from __future__ import annotations

import logging
import time

import numpy as np

from tailor_warp.errors import InvalidParameterError
from tailor_warp.garments import designs
from tailor_warp.garments.relax import body_collider, relax
from tailor_warp.garments.sizing import body_sizes
from tailor_warp.garments.skinning import transfer_skin_weights
from tailor_warp.garments.stitch import stitch
from tailor_warp.template_library import TemplateInfo, find_template
from tailor_warp.types import Body, Garment
from tailor_warp.uv_layout import pack_pieces

log = logging.getLogger(__name__)

EDGE_LENGTH = 0.01  # m, the target edge length of template meshes
SNUG_OPENINGS = ("neck", "waist")  # openings a band holds against the body


def build_garment(template: str, body: Body, design: dict | None = None, library_dirs=(), edge_length: float = EDGE_LENGTH,
                  name: str | None = None, device: str = "cpu", show_progress: bool = False) -> Garment:
    """The garment ``template`` built for ``body``: graded, meshed, relaxed, UV-mapped and skinned.

    ``design`` overrides the template's design parameters (see ``templates/manifest.json``);
    unknown names and out-of-range values raise ``InvalidParameterError``.
    """
    info = find_template(template, library_dirs)
    if not 0.003 <= edge_length <= 0.05:
        raise InvalidParameterError(f"edge length {edge_length!r} m is out of range: expected 0.003 to 0.05")
    if info.family == "imported":
        from tailor_warp.garments.importer import garment_from_library

        if design:
            raise InvalidParameterError(f"template {template!r} is an imported mesh: it has no design parameters to set")
        return garment_from_library(info, body, name=name, device=device)
    return _built(info, body, design, edge_length, name or info.name, device, show_progress)


def _built(info: TemplateInfo, body: Body, design: dict | None, h: float, name: str, device: str, show_progress: bool) -> Garment:
    started = time.perf_counter()
    if info.family not in designs.FAMILIES:
        raise InvalidParameterError(f"template {info.name!r} has pattern family {info.family!r}: expected one of {sorted(designs.FAMILIES)}")
    params = designs.checked_design(info.name, info.design, design)
    pattern = designs.FAMILIES[info.family](body_sizes(body), info.name, info.category, params)
    mesh = stitch(pattern, body_sizes(body), h)
    snug = [loop for label in SNUG_OPENINGS for loop in mesh.boundaries.get(label, [])]
    vertices = relax(mesh.vertices, mesh.edges, mesh.rest_lengths, mesh.mirror, mesh.faces, body_collider(body, device),
                     snug=np.concatenate(snug) if snug else None, show_progress=show_progress)
    joints, weights = transfer_skin_weights(vertices, mesh.faces, body)
    log.debug("built %s: %d vertices in %.1f s", info.name, len(vertices), time.perf_counter() - started)
    return Garment(
        name=name, template=info.name, category=info.category, vertices=vertices, faces=mesh.faces,
        uv=pack_pieces(mesh.pattern_uv, mesh.piece_of_uv), uv_faces=mesh.uv_faces, panels=mesh.panels,
        panel_of_face=mesh.panel_of_face, boundaries=mesh.boundaries, mirror=mesh.mirror,
        skin_joints=joints, skin_weights=weights, fabric=info.fabric, design=dict(params),
        pattern_uv=np.asarray(mesh.pattern_uv, dtype=np.float64),
    )
