"""The drape layer: simcheck's frames as time-sampled garment points, played by each garment's ``animation`` variant.

``drape.usdc`` holds only opinions *over* the garment prims (``/Avatar/Garments/<id>``):
``points`` and ``extent`` sampled at time codes 0 (the shape the drape started from) to T (the
last simulated frame), and ``primvars:simStrain``, each vertex's largest principal stretch - 1 at
the last frame, for a heat map. Each garment layer's ``drape`` variant set gets an ``animation``
variant referencing its prim here, so the drape is an optional, unselected part of the avatar: the
default ``settled`` variant delivers the settled garment, and a viewer that selects
``animation`` and plays the timeline shows the drape (no normals are authored there: a viewer
computes them per frame instead of drawing stale ones). The avatar's root layer gets the time
range and rate (``startTimeCode``, ``endTimeCode``, ``timeCodesPerSecond``), since a stage takes
them from its root layer only.

Samples are kept at :data:`SAMPLE_RATE` per second of the simulation (every frame at or below that
rate) and always at the last frame; time codes stay simulation frames, and USD interpolates the
points linearly between samples. A viewer scrubbing the drape needs no more, and the layer stays a
small part of the avatar folder.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from pxr import Sdf, Usd, UsdGeom, Vt

from tailor_warp.errors import InputFileError, InvalidParameterError
from tailor_warp.usd.garment import ANIMATION, DRAPE_VARIANT_SET, GARMENTS_PATH, garment_path
from tailor_warp.usd.skinned import extent
from tailor_warp.usd.stage import AVATAR_PATH, edited_layer, layer_file, new_layer_stage, payload_layer, save_stage

DRAPE_STEM = "drape"
STRAIN_PRIMVAR = "simStrain"
SAMPLE_RATE = 12.0  # drape samples per second of simulation


def sample_frames(count: int, fps: float) -> np.ndarray:
    """The frame indices kept of ``count`` frames at ``fps``: every ``fps / SAMPLE_RATE``-th, and the last."""
    step = max(1, int(round(fps / SAMPLE_RATE)))
    return np.unique(np.append(np.arange(0, count, step), count - 1))


def drape_stage(positions: dict[str, np.ndarray], vertex_strain: dict[str, np.ndarray], fps: float) -> Usd.Stage:
    """The drape layer as an in-memory stage: ``positions[name]`` is (T + 1, V, 3) per garment."""
    if not positions:
        raise InvalidParameterError("the drape layer needs at least one garment's frames")
    frames = {p.shape[0] for p in positions.values()}
    if len(frames) != 1:
        raise InvalidParameterError(f"every garment needs the same number of frames: got {sorted(frames)}")
    count = frames.pop()
    stage = new_layer_stage()
    stage.SetStartTimeCode(0)
    stage.SetEndTimeCode(count - 1)
    stage.SetTimeCodesPerSecond(fps)
    stage.SetFramesPerSecond(fps)
    stage.OverridePrim(AVATAR_PATH)
    stage.OverridePrim(GARMENTS_PATH)
    kept = sample_frames(count, fps)
    for name, frames_of in positions.items():
        prim = stage.OverridePrim(garment_path(name))
        mesh = UsdGeom.Mesh(prim)
        points = mesh.CreatePointsAttr()
        bounds = mesh.CreateExtentAttr()
        frames_of = np.asarray(frames_of, dtype=np.float32)
        for t in kept:
            points.Set(Vt.Vec3fArray.FromNumpy(frames_of[t]), Usd.TimeCode(float(t)))
            bounds.Set(extent(frames_of[t]), Usd.TimeCode(float(t)))
        if name in vertex_strain:
            strain = UsdGeom.PrimvarsAPI(prim).CreatePrimvar(STRAIN_PRIMVAR, Sdf.ValueTypeNames.FloatArray, UsdGeom.Tokens.vertex)
            strain.Set(Vt.FloatArray.FromNumpy(np.asarray(vertex_strain[name], dtype=np.float32)))
    return stage


def write_drape_layer(avatar_usda: Path | str, positions: dict[str, np.ndarray], vertex_strain: dict[str, np.ndarray], fps: float) -> Path:
    """Write ``drape.usdc`` beside ``avatar_usda``, add each garment's ``animation`` variant and set the avatar's time range.

    A drape layer an earlier version sublayered into the root is taken out of the sublayers.
    """
    avatar = Path(avatar_usda)
    if not avatar.is_file():
        raise InputFileError(f"avatar {str(avatar)!r} does not exist: expected an avatar.usda written by 'tailor body'")
    stage = drape_stage(positions, vertex_strain, fps)
    path = save_stage(stage, avatar.parent / layer_file(avatar, DRAPE_STEM))
    for name in positions:
        garment_layer = payload_layer(avatar, garment_path(name))
        if garment_layer is None:
            raise InputFileError(f"avatar {str(avatar)!r} has no garment {name!r} to drape: write it with 'tailor fit' first")
        _add_animation_variant(garment_layer, garment_path(name), os.path.relpath(path, garment_layer.parent), fps)
    with edited_layer(avatar) as layer:
        layer.subLayerPaths = [p for p in layer.subLayerPaths if Path(p).stem != DRAPE_STEM]
        layer.startTimeCode, layer.endTimeCode = stage.GetStartTimeCode(), stage.GetEndTimeCode()
        layer.timeCodesPerSecond = layer.framesPerSecond = fps
    return path


def _add_animation_variant(garment_layer: Path, prim_path: str, drape_rel: str, fps: float) -> None:
    """The ``animation`` variant of the garment's ``drape`` set: a reference to its prim in the drape layer."""
    with edited_layer(garment_layer) as layer:
        layer.timeCodesPerSecond = layer.framesPerSecond = fps  # the reference maps drape frames one to one
        spec = layer.GetPrimAtPath(prim_path)
        variant_set = spec.variantSets.get(DRAPE_VARIANT_SET)
        if variant_set is None:
            raise InputFileError(f"USD file {str(garment_layer)!r}: {prim_path} has no {DRAPE_VARIANT_SET!r} variant set; "
                                 "rewrite it with 'tailor fit'")
        variant = variant_set.variants.get(ANIMATION) or Sdf.VariantSpec(variant_set, ANIMATION)
        variant.primSpec.referenceList.ClearEditsAndMakeExplicit()
        variant.primSpec.referenceList.explicitItems = [Sdf.Reference(drape_rel, Sdf.Path(prim_path))]


def select_drape(stage: Usd.Stage, variant: str) -> None:
    """Select ``variant`` of every garment's ``drape`` set in the stage's session layer (no file changes)."""
    scope = stage.GetPrimAtPath(GARMENTS_PATH)
    with Usd.EditContext(stage, stage.GetSessionLayer()):
        for prim in scope.GetChildren() if scope else []:
            variants = prim.GetVariantSet(DRAPE_VARIANT_SET)
            if variant in variants.GetVariantNames():
                variants.SetVariantSelection(variant)
