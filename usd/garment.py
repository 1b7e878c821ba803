"""Garment layers (``garments/<id>.usda``) and reading ``Garment``s back from an avatar.

Layout of one layer, under the same ``/Avatar`` SkelRoot as the body:

- ``/Avatar/Garments/<id>``: the Mesh (points, triangles, vertex normals, face-varying ``st``
  laid out as the flat pattern), skinned to ``/Avatar/Skeleton`` (SkelBindingAPI: joint indices
  and weights, identity ``geomBindTransform``), bound to ``/Avatar/Looks/Garment_<id>``.
- Simulation and pipeline data USD has no schema for, as ``tailor:`` attributes on the Mesh:
  ``tailor:fabric`` (token) and optional ``tailor:density`` (kg/m²), ``tailor:stretchStiffness``,
  ``tailor:bendStiffness``; the fabric preset's numbers in SI units as ``tailor:physics:*`` and
  ``UsdPhysics.MassAPI`` density (:mod:`tailor_warp.usd.physics`); the template, category, design
  (JSON), panel names and the panel of
  every face, the labelled boundary loops and the mirror map, so :func:`read_garments` rebuilds
  every ``Garment`` from the files alone.

The layer names the skeleton it binds to but does not define it; on its own it still validates
(the relationship target lies in the body layer, which the avatar composes).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
from pxr import Gf, Kind, Sdf, Usd, UsdGeom, UsdSkel, Vt

from tailor_warp.atomic import ensure_writable_dir
from tailor_warp.errors import InputFileError, InvalidParameterError
from tailor_warp.types import Garment
from tailor_warp.usd.body import SKELETON_PATH, vertex_normals
from tailor_warp.usd.materials import bind_material, define_preview_material, existing_maps, write_albedo_png
from tailor_warp.usd.pattern import author_pattern, read_pattern
from tailor_warp.usd.physics import author_fabric
from tailor_warp.usd.stage import AVATAR_PATH, add_sublayer, new_layer_stage, open_stage, save_stage, tailor_attribute

GARMENTS_PATH = f"{AVATAR_PATH}/Garments"
GARMENT_DIR = "garments"
DEFAULT_COLOR = (0.62, 0.64, 0.68)
FABRIC_ROUGHNESS = 0.8


def garment_id(name: str) -> str:
    """A USD-safe prim and file name for a garment called ``name``."""
    ident = re.sub(r"[^A-Za-z0-9_]", "_", name)
    if not ident or ident[0].isdigit():
        ident = f"g_{ident}"
    return ident


def garment_stage(garment: Garment, albedo_rel_path: str, fabric: dict[str, float] | None = None,
                  maps: dict[str, str] | None = None) -> Usd.Stage:
    """The garment layer as an in-memory stage; ``maps`` wires more textures (see ``usd.materials.existing_maps``)."""
    ident = garment_id(garment.name)
    stage = new_layer_stage()
    root = UsdSkel.Root.Define(stage, AVATAR_PATH)
    Usd.ModelAPI(root).SetKind(Kind.Tokens.component)
    UsdGeom.Scope.Define(stage, GARMENTS_PATH)

    mesh = UsdGeom.Mesh.Define(stage, f"{GARMENTS_PATH}/{ident}")
    points = np.asarray(garment.vertices, dtype=np.float32)
    faces = np.asarray(garment.faces, dtype=np.int32)
    mesh.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(points))
    mesh.CreateFaceVertexCountsAttr(Vt.IntArray.FromNumpy(np.full(len(faces), 3, dtype=np.int32)))
    mesh.CreateFaceVertexIndicesAttr(Vt.IntArray.FromNumpy(faces.reshape(-1)))
    mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
    mesh.CreateDoubleSidedAttr(True)  # cloth is seen from both sides
    normals = vertex_normals(np.asarray(garment.vertices, dtype=np.float64), faces).astype(np.float32)
    mesh.CreateNormalsAttr(Vt.Vec3fArray.FromNumpy(normals))
    mesh.SetNormalsInterpolation(UsdGeom.Tokens.vertex)
    mesh.CreateExtentAttr(Vt.Vec3fArray([Gf.Vec3f(*points.min(axis=0).tolist()), Gf.Vec3f(*points.max(axis=0).tolist())]))
    st = UsdGeom.PrimvarsAPI(mesh).CreatePrimvar("st", Sdf.ValueTypeNames.TexCoord2fArray, UsdGeom.Tokens.faceVarying)
    st.Set(Vt.Vec2fArray.FromNumpy(np.asarray(garment.uv, dtype=np.float32)))
    st.SetIndices(Vt.IntArray.FromNumpy(np.asarray(garment.uv_faces, dtype=np.int32).reshape(-1)))

    binding = UsdSkel.BindingAPI.Apply(mesh.GetPrim())
    binding.CreateSkeletonRel().SetTargets([Sdf.Path(SKELETON_PATH)])
    influences = garment.skin_joints.shape[1]
    binding.CreateJointIndicesPrimvar(False, influences).Set(Vt.IntArray.FromNumpy(garment.skin_joints.reshape(-1).astype(np.int32)))
    binding.CreateJointWeightsPrimvar(False, influences).Set(Vt.FloatArray.FromNumpy(garment.skin_weights.reshape(-1).astype(np.float32)))
    binding.CreateGeomBindTransformAttr(Gf.Matrix4d(1.0))

    material = define_preview_material(stage, f"{AVATAR_PATH}/Looks/Garment_{ident}", albedo_rel_path, roughness=FABRIC_ROUGHNESS,
                                       **(maps or {}))
    bind_material(mesh.GetPrim(), material)
    _author_garment_data(mesh.GetPrim(), garment, fabric or {})
    author_fabric(mesh.GetPrim(), garment.fabric)  # the preset's SI numbers and UsdPhysics density (usd.physics)
    author_pattern(mesh.GetPrim(), garment)
    return stage


FABRIC_ATTRIBUTES = {"density": "density", "stretch_stiffness": "stretchStiffness", "bend_stiffness": "bendStiffness"}


def _author_garment_data(prim: Usd.Prim, garment: Garment, fabric: dict[str, float]) -> None:
    def attr(name: str, type_name, value) -> None:
        prim.CreateAttribute(f"tailor:{name}", type_name, custom=True).Set(value)

    attr("name", Sdf.ValueTypeNames.String, garment.name)
    attr("template", Sdf.ValueTypeNames.String, garment.template)
    attr("category", Sdf.ValueTypeNames.Token, garment.category)
    attr("fabric", Sdf.ValueTypeNames.Token, garment.fabric)
    for key, value in fabric.items():
        if key not in FABRIC_ATTRIBUTES:
            raise InvalidParameterError(f"fabric parameter {key!r} is unknown: expected {', '.join(FABRIC_ATTRIBUTES)}")
        attr(FABRIC_ATTRIBUTES[key], Sdf.ValueTypeNames.Double, float(value))
    attr("design", Sdf.ValueTypeNames.String, json.dumps(garment.design, sort_keys=True))
    attr("panels", Sdf.ValueTypeNames.StringArray, list(garment.panels))
    attr("panelOfFace", Sdf.ValueTypeNames.IntArray, Vt.IntArray.FromNumpy(garment.panel_of_face.astype(np.int32)))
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
                        fabric: dict[str, float] | None = None) -> Path:
    """Write ``garments/<id>.usda`` (and a plain albedo texture) beside ``avatar_usda`` and add it
    to the avatar's sublayers; returns the layer's path.

    ``fabric`` may give ``density`` (kg/m²), ``stretch_stiffness`` and ``bend_stiffness`` for
    simulation. Writing the same garment name again replaces its layer.
    """
    avatar = Path(avatar_usda)
    if not avatar.is_file():
        raise InputFileError(f"avatar {str(avatar)!r} does not exist: expected an avatar.usda written by 'tailor body'")
    ident = garment_id(garment.name)
    folder = ensure_writable_dir(avatar.parent / GARMENT_DIR)
    texture_rel = f"textures/{ident}_albedo.png"
    ensure_writable_dir(folder / "textures")
    texture = folder / texture_rel
    if not texture.exists():  # the texture stage may already have painted one: keep it
        write_albedo_png(texture, np.broadcast_to(np.asarray(color, dtype=np.float32), (4, 4, 3)))
    maps = existing_maps(folder / "textures", ident)  # normal and roughness maps the texture stage wrote
    layer = save_stage(garment_stage(garment, f"./{texture_rel}", fabric, maps), folder / f"{ident}.usda")
    add_sublayer(avatar, f"./{GARMENT_DIR}/{ident}.usda")
    return layer


def read_garments(avatar_usda: Path | str) -> list[Garment]:
    """Every garment of the avatar (``avatar.usda`` or one garment layer), in prim order."""
    stage = open_stage(avatar_usda)
    scope = stage.GetPrimAtPath(GARMENTS_PATH)
    if not scope:
        return []
    return [_read_garment(prim, avatar_usda) for prim in scope.GetChildren() if prim.IsA(UsdGeom.Mesh)]


def _read_garment(prim: Usd.Prim, source) -> Garment:
    def get(name: str):
        return tailor_attribute(prim, name, source, "rebuild it with 'tailor templates build'")

    mesh = UsdGeom.Mesh(prim)
    counts = np.asarray(mesh.GetFaceVertexCountsAttr().Get())
    if (counts != 3).any():
        raise InputFileError(f"USD file {str(source)!r}: {prim.GetPath()} is not a triangle mesh")
    st = UsdGeom.PrimvarsAPI(mesh).GetPrimvar("st")
    binding = UsdSkel.BindingAPI(prim)
    joints_pv, weights_pv = binding.GetJointIndicesPrimvar(), binding.GetJointWeightsPrimvar()
    k = joints_pv.GetElementSize()
    sizes = np.asarray(get("boundarySizes"), dtype=np.int64)
    flat = np.asarray(get("boundaryVertices"), dtype=np.int32)
    boundaries: dict[str, list[np.ndarray]] = {}
    for label, chunk in zip(get("boundaryLabels"), np.split(flat, np.cumsum(sizes)[:-1]) if len(sizes) else []):
        boundaries.setdefault(label, []).append(chunk)
    pattern_uv, fitted_vertices = read_pattern(prim)
    return Garment(
        name=str(get("name")),
        template=str(get("template")),
        category=str(get("category")),
        vertices=np.asarray(mesh.GetPointsAttr().Get(), dtype=np.float64),
        faces=np.asarray(mesh.GetFaceVertexIndicesAttr().Get(), dtype=np.int32).reshape(-1, 3),
        uv=np.asarray(st.Get(), dtype=np.float32),
        uv_faces=np.asarray(st.GetIndices(), dtype=np.int32).reshape(-1, 3),
        panels=list(get("panels")),
        panel_of_face=np.asarray(get("panelOfFace"), dtype=np.int32),
        boundaries=boundaries,
        mirror=np.asarray(get("mirror"), dtype=np.int32),
        skin_joints=np.asarray(joints_pv.Get(), dtype=np.int32).reshape(-1, k),
        skin_weights=np.asarray(weights_pv.Get(), dtype=np.float32).reshape(-1, k),
        fabric=str(get("fabric")),
        design=json.loads(get("design")),
        pattern_uv=pattern_uv,
        fitted_vertices=fitted_vertices,
    )
