"""The hair layer (``hair.usdc``, payloaded into the avatar at ``/Avatar/Hair``) and reading its grooms back.

Layout, under the same ``/Avatar`` SkelRoot as the body:

- ``/Avatar/Hair`` (Scope) with the spec as ``tailor:`` attributes (style, length, facial hair,
  colour, density, seed), so what the prompt asked for is readable from the file.
- ``/Avatar/Hair/<groom>``: one ``UsdGeom.BasisCurves`` per groom (``Scalp``, ``ScalpGuides``,
  ``Eyebrows``, ``FacialHair``): cubic catmull-Rom, ``pinned`` so each curve starts at its root on
  the skin and ends at its tip, each strand with as few control points as keep its curve within
  ``tailor:simplifyTolerance`` metres of the grown one (``tailor_warp.usd.curves``; the grown
  count is ``tailor:pointsPerStrand``, so ``curveVertexCounts`` varies); vertex ``widths``
  tapering root to tip (tubes: no normals); ``extent``; ``primvars:displayColor`` (constant: a
  groom has one colour) and ``primvars:melanin`` / ``primvars:melanin_redness`` per curve
  (uniform), the inputs hair shaders take; ``purpose`` render for strands and guide for guides. Each groom is rigidly bound to the head joint (UsdSkel.BindingAPI: constant joint index
  and weight 1, identity ``geomBindTransform``; ``skel:skeleton`` is inherited from ``/Avatar``),
  so posing the skeleton carries the hair with the head.

Everything lies under ``/Avatar/Hair``, which the avatar brings in as a payload (a groom is
hundreds of thousands of points, read only when loaded); the layer sublayers the body layer, so
opened alone it composes its skeleton and validates.
"""

from __future__ import annotations

import functools
import json
from pathlib import Path

import numpy as np
from pxr import Gf, Sdf, Usd, UsdGeom, UsdSkel, Vt

from tailor_warp.errors import InputFileError
from tailor_warp.spec import HairSpec
from tailor_warp.types import Body, Groom, Hair
from tailor_warp.usd.curves import resampled, simplified, tolerance_for
from tailor_warp.usd.garment import BODY_STEM
from tailor_warp.usd.skinned import skinned_layer_stage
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

HAIR_PATH = f"{AVATAR_PATH}/Hair"
HAIR_STEM = "hair"


def hair_stage(hair: Hair, body: Body, device: str | None = None) -> Usd.Stage:
    """The hair layer as an in-memory stage (strands simplified on ``device``)."""
    stage = skinned_layer_stage()
    scope = UsdGeom.Scope.Define(stage, HAIR_PATH).GetPrim()
    _author_spec(scope, hair)
    for groom in hair.grooms:
        _define_curves(stage, groom, body.skeleton.joint_names.index(groom.joint), device)
    return stage


def _author_spec(prim: Usd.Prim, hair: Hair) -> None:
    attr = functools.partial(set_tailor_attribute, prim)
    attr("style", Sdf.ValueTypeNames.Token, hair.spec.style)
    attr("grownStyle", Sdf.ValueTypeNames.Token, hair.style)
    attr("length", Sdf.ValueTypeNames.Token, hair.spec.length)
    attr("facialHair", Sdf.ValueTypeNames.Token, hair.spec.facial_hair)
    attr("colorRgb", Sdf.ValueTypeNames.Color3f, Gf.Vec3f(*hair.spec.color_rgb))
    attr("density", Sdf.ValueTypeNames.Token, hair.density)
    attr("seed", Sdf.ValueTypeNames.Int, int(hair.seed))
    attr("hairSpec", Sdf.ValueTypeNames.String, json.dumps(
        {"style": hair.spec.style, "length": hair.spec.length, "color_rgb": list(hair.spec.color_rgb),
         "facial_hair": hair.spec.facial_hair, "prompt": hair.spec.prompt}, sort_keys=True))


def _define_curves(stage: Usd.Stage, groom: Groom, joint_index: int, device: str | None) -> UsdGeom.BasisCurves:
    curves = UsdGeom.BasisCurves.Define(stage, f"{HAIR_PATH}/{groom.name}")
    count = groom.points.shape[1]
    tolerance = tolerance_for(groom.region)
    counts, points, widths = simplified(groom.points, groom.widths, tolerance, device)
    points = np.ascontiguousarray(points, dtype=np.float32)
    widths = np.ascontiguousarray(widths, dtype=np.float32)
    curves.CreateTypeAttr(UsdGeom.Tokens.cubic)
    curves.CreateBasisAttr(UsdGeom.Tokens.catmullRom)
    curves.CreateWrapAttr(UsdGeom.Tokens.pinned)
    curves.CreateCurveVertexCountsAttr(Vt.IntArray.FromNumpy(np.ascontiguousarray(counts, dtype=np.int32)))
    curves.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(points))
    curves.CreateWidthsAttr(Vt.FloatArray.FromNumpy(widths))
    curves.SetWidthsInterpolation(UsdGeom.Tokens.vertex)
    extent = UsdGeom.BasisCurves.ComputeExtent(Vt.Vec3fArray.FromNumpy(points), Vt.FloatArray.FromNumpy(widths))
    curves.CreateExtentAttr(extent)
    curves.CreatePurposeAttr(UsdGeom.Tokens.guide if groom.purpose == "guide" else UsdGeom.Tokens.render)
    primvars = UsdGeom.PrimvarsAPI(curves)
    curves.CreateDisplayColorPrimvar(UsdGeom.Tokens.constant).Set(Vt.Vec3fArray([Gf.Vec3f(*groom.color_rgb)]))
    primvars.CreatePrimvar("melanin", Sdf.ValueTypeNames.FloatArray, UsdGeom.Tokens.uniform).Set(
        Vt.FloatArray.FromNumpy(np.ascontiguousarray(groom.melanin, dtype=np.float32)))
    primvars.CreatePrimvar("melanin_redness", Sdf.ValueTypeNames.FloatArray, UsdGeom.Tokens.uniform).Set(
        Vt.FloatArray.FromNumpy(np.ascontiguousarray(groom.melanin_redness, dtype=np.float32)))
    binding = UsdSkel.BindingAPI.Apply(curves.GetPrim())
    binding.SetRigidJointInfluence(joint_index, 1.0)
    binding.CreateGeomBindTransformAttr(Gf.Matrix4d(1.0))
    prim = curves.GetPrim()
    prim.CreateAttribute("tailor:lengths", Sdf.ValueTypeNames.FloatArray, custom=True).Set(
        Vt.FloatArray.FromNumpy(np.ascontiguousarray(groom.lengths, dtype=np.float32)))
    prim.CreateAttribute("tailor:rootFaces", Sdf.ValueTypeNames.IntArray, custom=True).Set(
        Vt.IntArray.FromNumpy(np.ascontiguousarray(groom.root_faces, dtype=np.int32)))
    prim.CreateAttribute("tailor:region", Sdf.ValueTypeNames.Token, custom=True).Set(groom.region)
    prim.CreateAttribute("tailor:pointsPerStrand", Sdf.ValueTypeNames.Int, custom=True).Set(int(count))
    prim.CreateAttribute("tailor:simplifyTolerance", Sdf.ValueTypeNames.Float, custom=True).Set(float(tolerance))
    prim.CreateAttribute("tailor:joint", Sdf.ValueTypeNames.Token, custom=True).Set(groom.joint)
    return curves


def write_hair_layer(avatar_usda: Path | str, hair: Hair, body: Body, device: str | None = None) -> Path:
    """Write ``hair.usdc`` (``.usda`` for a text avatar) beside ``avatar_usda`` and bring it in as a payload; returns its path.

    The strands are simplified on ``device`` (CUDA where there is one by default).

    Writing again replaces the layer (another hairstyle) without touching the others.
    """
    avatar = Path(avatar_usda)
    if not avatar.is_file():
        raise InputFileError(f"avatar {str(avatar)!r} does not exist: expected an avatar.usda written by 'tailor body'")
    name = layer_file(avatar, HAIR_STEM)
    layer = export_with_sublayers(hair_stage(hair, body, device), avatar.parent / name,
                                  [f"./{n}" for n in sublayer_named(avatar, BODY_STEM)])
    add_payload(avatar, HAIR_PATH, f"./{name}")
    update_extents_hint(avatar)
    return layer


def read_hair(avatar_usda: Path | str) -> Hair | None:
    """The grooms stored in an avatar (``avatar.usda`` or its hair layer); None when it has no hair."""
    stage = open_stage(avatar_usda)
    scope = stage.GetPrimAtPath(HAIR_PATH)
    if not scope:
        return None

    def get(prim: Usd.Prim, name: str):
        return tailor_attribute(prim, name, avatar_usda, "regroom it with 'tailor hair'")

    spec = HairSpec(**json.loads(get(scope, "hairSpec")))
    grooms = []
    for prim in scope.GetChildren():
        if not prim.IsA(UsdGeom.BasisCurves):
            continue
        curves = UsdGeom.BasisCurves(prim)
        counts = np.asarray(curves.GetCurveVertexCountsAttr().Get(), dtype=np.int64)
        flat = np.asarray(curves.GetPointsAttr().Get(), dtype=np.float32)
        stored = np.asarray(curves.GetWidthsAttr().Get(), dtype=np.float32)
        grown = prim.GetAttribute("tailor:pointsPerStrand")
        if grown and grown.HasAuthoredValue():  # simplified: each strand back at its grown count, evenly spaced
            count = int(grown.Get())
            points = resampled(flat, counts, count).astype(np.float32)
            widths = np.linspace(stored[0], stored[counts[0] - 1], count).astype(np.float32) if len(counts) else np.zeros(count, np.float32)
        elif len(set(counts.tolist())) > 1:
            raise InputFileError(f"USD file {str(avatar_usda)!r}: {prim.GetPath()} mixes curve lengths without "
                                 "tailor:pointsPerStrand; regroom it with 'tailor hair'")
        else:
            points = flat.reshape(len(counts), int(counts[0]) if len(counts) else 0, 3)
            widths = stored[: points.shape[1]]
        primvars = UsdGeom.PrimvarsAPI(curves)
        color = np.asarray(curves.GetDisplayColorPrimvar().Get(), dtype=np.float64)
        grooms.append(Groom(
            name=prim.GetName(),
            points=points,
            lengths=np.asarray(get(prim, "lengths"), dtype=np.float32),
            root_faces=np.asarray(get(prim, "rootFaces"), dtype=np.int64),
            widths=widths,
            color_rgb=tuple(float(c) for c in color[0]),
            melanin=np.asarray(primvars.GetPrimvar("melanin").Get(), dtype=np.float32),
            melanin_redness=np.asarray(primvars.GetPrimvar("melanin_redness").Get(), dtype=np.float32),
            purpose=str(curves.GetPurposeAttr().Get()),
            joint=str(get(prim, "joint")),
            region=str(get(prim, "region")),
        ))
    return Hair(spec, str(get(scope, "grownStyle")), str(get(scope, "density")), int(get(scope, "seed")), "", grooms)
