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

Each garment keeps the fewest frames (:func:`kept_frames`, always the first and the last) from which
USD's linear interpolation between samples gives back every simulated frame within
:data:`DRAPE_TOLERANCE_M`; time codes stay simulation frames. A drape that barely moves (simcheck
re-draping a settled garment) needs two or three samples, a falling garment one every few frames,
so the layer stays a small part of the avatar folder without a fixed rate losing fast motion.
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
# a played-back frame may be this far from the simulated one [m]: a third of the cloth's 3 mm contact
# radius, and under a pixel of a 1080-line full-body view (1.9 m over 1080 px: 1.8 mm a pixel)
DRAPE_TOLERANCE_M = 0.001


def kept_frames(frames: np.ndarray, tolerance: float = DRAPE_TOLERANCE_M) -> np.ndarray:
    """Indices of the frames (T, V, 3) to keep so that linear interpolation between consecutive kept
    frames is within ``tolerance`` of every frame (largest vertex distance); greedy from the first
    frame, each span as long as it stays within, the last frame always kept."""
    count = len(frames)
    kept, start = [0], 0
    while start < count - 1:
        # every later frame's offset from the span's start, and its squared length, once per span
        offsets = frames[start + 1 :] - frames[start]
        lengths = np.einsum("kvc,kvc->kv", offsets, offsets)
        end = start + 1
        while end + 1 < count and _squared_span_error(offsets, lengths, end + 1 - start) <= tolerance * tolerance:
            end += 1
        kept.append(end)
        start = end
    return np.asarray(kept)


def _squared_span_error(offsets: np.ndarray, lengths: np.ndarray, span: int) -> float:
    """Largest squared vertex distance between the frames strictly inside a span of ``span`` frames and
    their linear interpolation, from the frames' ``offsets`` from the span's start and their squared
    ``lengths``: |a - w b|^2 = |a|^2 - 2 w a.b + w^2 |b|^2 needs one dot product per vertex and frame."""
    weights = (np.arange(1, span) / span)[:, None]
    dots = np.einsum("kvc,vc->kv", offsets[: span - 1], offsets[span - 1])
    return float((lengths[: span - 1] - 2.0 * weights * dots + weights * weights * lengths[span - 1]).max())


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
    for name, frames_of in positions.items():
        prim = stage.OverridePrim(garment_path(name))
        mesh = UsdGeom.Mesh(prim)
        points = mesh.CreatePointsAttr()
        bounds = mesh.CreateExtentAttr()
        frames_of = np.asarray(frames_of, dtype=np.float32)
        for t in kept_frames(frames_of.astype(np.float64)):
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
