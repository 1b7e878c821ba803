"""Garment layers (``garments/<id>.usdc``) and reading ``Garment``s back from an avatar.

Layout of one layer, under the same ``/Avatar`` SkelRoot as the body:

- ``/Avatar/Garments/<id>``: the Mesh (triangles, face-varying ``st`` laid out as the flat
  pattern), skinned (joint indices and weights, identity ``geomBindTransform``) to the skeleton
  that ``/Avatar`` binds (``skel:skeleton`` is inherited, see :mod:`tailor_warp.usd.skinned`), bound
  to its own material ``<id>/Looks/Fabric``, and one ``UsdGeom.Subset`` per sewing panel (family
  ``panel``, element type face, a partition: every face in exactly one panel).
- The variant set ``drape`` holds the shape (points, extent, vertex normals): ``settled`` (the
  default: the garment as it hangs after the settle, what is delivered), ``fitted`` (the fit's
  shape before the settle) and, once simcheck has draped it, ``animation`` (the drape's time
  samples, :mod:`tailor_warp.usd.drape`). No shape is authored outside the variants: a local
  opinion would win over every variant.
- Simulation and pipeline data USD has no schema for, as ``tailor:`` attributes on the Mesh:
  ``tailor:fabric`` (the preset's name, a token); when the writer is given the preset, its
  numbers in SI units as ``tailor:physics:*`` and ``UsdPhysics.MassAPI`` density
  (:mod:`tailor_warp.usd.physics`); the template, category, design
  (JSON), panel names (in the order of the panel subsets), the labelled boundary loops and the
  mirror map, so :func:`read_garments` rebuilds every ``Garment`` from the files alone.

Everything the garment's prim needs lies under it, so the avatar brings it in as a payload
(``avatar.usda`` reads it only when loaded), and the layer sublayers the body layer, so opened
alone it composes its skeleton and validates with no dangling target.
"""

from __future__ import annotations

import functools
import json
import re
from pathlib import Path

import numpy as np
from pxr import Sdf, Usd, UsdGeom, Vt

from tailor_warp.atomic import ensure_writable_dir
from tailor_warp.errors import InputFileError
from tailor_warp.types import Garment
from tailor_warp.usd.materials import albedo_file, bind_material, define_preview_material, existing_maps, write_albedo
from tailor_warp.usd.pattern import author_pattern, read_pattern
from tailor_warp.usd.physics import author_fabric, author_interfacing
from tailor_warp.usd.skinned import author_shape, define_skinned_mesh, read_skin, read_st, skinned_layer_stage
from tailor_warp.usd.stage import (
    AVATAR_PATH,
    add_payload,
    export_with_sublayers,
    layer_file,
    open_stage,
    set_tailor_attribute,
    sublayer_named,
    tailor_attribute,
    update_extents_hint,
)
from tailor_warp.waistband import INTERFACING_STRETCH, interfaced_faces

GARMENTS_PATH = f"{AVATAR_PATH}/Garments"
GARMENT_DIR = "garments"
DEFAULT_COLOR = (0.62, 0.64, 0.68)
FABRIC_ROUGHNESS = 0.8
DRAPE_VARIANT_SET = "drape"
SETTLED, ANIMATION, FITTED = "settled", "animation", "fitted"
PANEL_FAMILY = "panel"
BODY_STEM = "body"  # the body layer's file name without its suffix (usd.avatar writes it)


def garment_id(name: str) -> str:
    """A USD-safe prim and file name for a garment called ``name``."""
    ident = re.sub(r"[^A-Za-z0-9_]", "_", name)
    if not ident or ident[0].isdigit():
        ident = f"g_{ident}"
    return ident


def garment_path(name: str) -> str:
    """The prim path of the garment called ``name``."""
    return f"{GARMENTS_PATH}/{garment_id(name)}"


def material_path(name: str) -> str:
    """The prim path of the garment's material (under the garment, so its payload carries it)."""
    return f"{garment_path(name)}/Looks/Fabric"


def garment_stage(garment: Garment, albedo_rel_path: str, fabric=None, maps: dict[str, str] | None = None) -> Usd.Stage:
    """The garment layer as an in-memory stage; ``fabric`` is the preset (``tailor_warp.sim.fabrics.Fabric``)
    whose numbers go on the mesh, ``maps`` wires more textures (see ``usd.materials.existing_maps``)."""
    stage = skinned_layer_stage()
    UsdGeom.Scope.Define(stage, GARMENTS_PATH)

    faces = np.asarray(garment.faces, dtype=np.int32)
    mesh = define_skinned_mesh(stage, garment_path(garment.name), faces, garment.skin_joints, garment.skin_weights,
                               uv=garment.uv, uv_faces=garment.uv_faces)
    mesh.CreateDoubleSidedAttr(True)  # cloth is seen from both sides
    shapes = {SETTLED: garment.vertices, FITTED: garment.fitted_vertices}
    variants = mesh.GetPrim().GetVariantSets().AddVariantSet(DRAPE_VARIANT_SET)
    for name, vertices in shapes.items():
        if vertices is None:
            continue
        variants.AddVariant(name)
        variants.SetVariantSelection(name)
        with variants.GetVariantEditContext():
            author_shape(mesh, vertices, faces)
    variants.SetVariantSelection(SETTLED)
    _define_panels(mesh, garment)

    UsdGeom.Scope.Define(stage, material_path(garment.name).rsplit("/", 1)[0])
    material = define_preview_material(stage, material_path(garment.name), albedo_rel_path, roughness=FABRIC_ROUGHNESS,
                                       **(maps or {}))
    bind_material(mesh.GetPrim(), material)
    _author_garment_data(mesh.GetPrim(), garment)
    if fabric is not None:
        author_fabric(mesh.GetPrim(), fabric)  # the preset's SI numbers and UsdPhysics density (usd.physics)
        band = interfaced_faces(garment)
        if band is not None and band.any():
            author_interfacing(mesh, band, max(INTERFACING_STRETCH, fabric.stretch))
    author_pattern(mesh.GetPrim(), garment)
    return stage


def _define_panels(mesh: UsdGeom.Mesh, garment: Garment) -> None:
    """One face subset per panel, in the order of ``garment.panels`` (a partition of the faces)."""
    for p, panel in enumerate(garment.panels):
        indices = np.flatnonzero(garment.panel_of_face == p).astype(np.int32)
        UsdGeom.Subset.CreateGeomSubset(mesh, garment_id(panel), UsdGeom.Tokens.face, Vt.IntArray.FromNumpy(indices),
                                        PANEL_FAMILY, UsdGeom.Tokens.partition)


def _author_garment_data(prim: Usd.Prim, garment: Garment) -> None:
    attr = functools.partial(set_tailor_attribute, prim)
    attr("name", Sdf.ValueTypeNames.String, garment.name)
    attr("template", Sdf.ValueTypeNames.String, garment.template)
    attr("category", Sdf.ValueTypeNames.Token, garment.category)
    attr("fabric", Sdf.ValueTypeNames.Token, garment.fabric)
    attr("design", Sdf.ValueTypeNames.String, json.dumps(garment.design, sort_keys=True))
    attr("panels", Sdf.ValueTypeNames.StringArray, list(garment.panels))
    labels, sizes, loops = [], [], []
    for label, label_loops in garment.boundaries.items():
        for loop in label_loops:
            labels.append(label)
            sizes.append(len(loop))
            loops.append(np.asarray(loop, dtype=np.int32))
    attr("boundaryLabels", Sdf.ValueTypeNames.StringArray, labels)
    attr("boundarySizes", Sdf.ValueTypeNames.IntArray, sizes)
    attr("boundaryVertices", Sdf.ValueTypeNames.IntArray,
         Vt.IntArray.FromNumpy(np.concatenate(loops) if loops else np.zeros(0, dtype=np.int32)))
    attr("mirror", Sdf.ValueTypeNames.IntArray, Vt.IntArray.FromNumpy(garment.mirror.astype(np.int32)))


def write_garment_layer(avatar_usda: Path | str, garment: Garment, color: tuple[float, float, float] = DEFAULT_COLOR,
                        fabric=None) -> Path:
    """Write ``garments/<id>.usdc`` (``.usda`` for a text avatar) and a plain albedo texture beside
    ``avatar_usda``, and bring the garment into the avatar as a payload; returns the layer's path.

    ``fabric`` is the garment's fabric preset (``tailor_warp.sim.fabrics.fabric_named(garment.fabric)``),
    whose SI numbers a simulator reads from the layer; None writes none. Writing the same garment
    name again replaces its layer.
    """
    avatar = Path(avatar_usda)
    if not avatar.is_file():
        raise InputFileError(f"avatar {str(avatar)!r} does not exist: expected an avatar.usda written by 'tailor body'")
    ident = garment_id(garment.name)
    folder = ensure_writable_dir(avatar.parent / GARMENT_DIR)
    texture_rel = f"textures/{albedo_file(ident)}"
    ensure_writable_dir(folder / "textures")
    texture = folder / texture_rel
    if not texture.exists():  # the texture stage may already have painted one: keep it
        write_albedo(texture, np.broadcast_to(np.asarray(color, dtype=np.float32), (4, 4, 3)))
    maps = existing_maps(folder / "textures", ident)  # normal and roughness maps the texture stage wrote
    layer_name = layer_file(avatar, ident)
    layer = export_with_sublayers(garment_stage(garment, f"./{texture_rel}", fabric, maps), folder / layer_name,
                                  [f"../{name}" for name in sublayer_named(avatar, BODY_STEM)])
    add_payload(avatar, garment_path(garment.name), f"./{GARMENT_DIR}/{layer_name}")
    update_extents_hint(avatar)
    return layer


def read_garments(avatar_usda: Path | str) -> list[Garment]:
    """Every garment of the avatar (``avatar.usda`` or one garment layer), in prim order."""
    return garments_on_stage(open_stage(avatar_usda), avatar_usda)


def garments_on_stage(stage: Usd.Stage, source: Path | str) -> list[Garment]:
    """Every garment ``stage`` composes (with its variant selections: an outfit, say), in prim order;
    ``source`` names the file in errors."""
    scope = stage.GetPrimAtPath(GARMENTS_PATH)
    if not scope:
        return []
    return [_read_garment(stage, prim, source) for prim in scope.GetChildren() if prim.IsA(UsdGeom.Mesh)]


def shape_in_variant(stage: Usd.Stage, prim: Usd.Prim, variant: str) -> np.ndarray | None:
    """The (V, 3) points ``prim`` has in its ``drape`` variant ``variant`` (at the default time); None where it has no such variant.

    The selection is made in the stage's session layer and cleared after, so no file changes.
    """
    variants = prim.GetVariantSet(DRAPE_VARIANT_SET)
    if variant not in variants.GetVariantNames():
        return None
    path = prim.GetPath()
    with Usd.EditContext(stage, stage.GetSessionLayer()):
        variants.SetVariantSelection(variant)
        points = stage.GetPrimAtPath(path).GetAttribute("points").Get()
        variants.ClearVariantSelection()
    return None if points is None else np.asarray(points, dtype=np.float64)


def _read_garment(stage: Usd.Stage, prim: Usd.Prim, source) -> Garment:
    def get(name: str):
        return tailor_attribute(prim, name, source, "rebuild it with 'tailor templates build'")

    mesh = UsdGeom.Mesh(prim)
    counts = np.asarray(mesh.GetFaceVertexCountsAttr().Get())
    if (counts != 3).any():
        raise InputFileError(f"USD file {str(source)!r}: {prim.GetPath()} is not a triangle mesh")
    uv, uv_faces = read_st(mesh)
    skin_joints, skin_weights = read_skin(prim)
    panels = list(get("panels"))
    subsets = UsdGeom.Subset.GetGeomSubsets(mesh, UsdGeom.Tokens.face, PANEL_FAMILY)
    if len(subsets) != len(panels):
        raise InputFileError(f"USD file {str(source)!r}: {prim.GetPath()} has {len(subsets)} panel subsets for "
                             f"{len(panels)} panels; rebuild it with 'tailor templates build'")
    panel_of_face = np.full(len(counts), -1, dtype=np.int32)
    for p, subset in enumerate(subsets):
        panel_of_face[np.asarray(subset.GetIndicesAttr().Get(), dtype=np.int64)] = p
    vertices = shape_in_variant(stage, prim, SETTLED)
    if vertices is None:
        raise InputFileError(f"USD file {str(source)!r}: {prim.GetPath()} has no settled shape; rebuild it with 'tailor templates build'")
    sizes = np.asarray(get("boundarySizes"), dtype=np.int64)
    flat = np.asarray(get("boundaryVertices"), dtype=np.int32)
    boundaries: dict[str, list[np.ndarray]] = {}
    for label, chunk in zip(get("boundaryLabels"), np.split(flat, np.cumsum(sizes)[:-1]) if len(sizes) else []):
        boundaries.setdefault(label, []).append(chunk)
    pattern_uv = read_pattern(prim)
    return Garment(
        name=str(get("name")),
        template=str(get("template")),
        category=str(get("category")),
        vertices=vertices,
        faces=np.asarray(mesh.GetFaceVertexIndicesAttr().Get(), dtype=np.int32).reshape(-1, 3),
        uv=uv,
        uv_faces=uv_faces,
        panels=panels,
        panel_of_face=panel_of_face,
        boundaries=boundaries,
        mirror=np.asarray(get("mirror"), dtype=np.int32),
        skin_joints=skin_joints,
        skin_weights=skin_weights,
        fabric=str(get("fabric")),
        design=json.loads(get("design")),
        pattern_uv=pattern_uv,
        fitted_vertices=shape_in_variant(stage, prim, FITTED),
    )
