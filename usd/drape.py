"""The drape layer: simcheck's frames as time-sampled garment points, strongest in avatar.usda.

``drape.usdc`` (binary crate: a 2 s drape of two garments is tens of MB as text) holds only opinions *over* the garment prims the garment layers define
(``/Avatar/Garments/<id>``): ``points`` and ``extent`` sampled at time codes 0 (the fitted shape)
to T (the last simulated frame), and ``primvars:simStrain``, each vertex's largest principal
stretch - 1 at the last frame, for a heat map. No default ``points`` value is authored, so
reading the avatar at the default time still gives the fitted garment, while any USD viewer that
plays the timeline shows the drape. The avatar's root layer gets the time range and rate
(``startTimeCode``, ``endTimeCode``, ``timeCodesPerSecond``), since a stage takes them from its
root layer only.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pxr import Gf, Sdf, Usd, UsdGeom, Vt

from tailor_warp.atomic import atomic_path
from tailor_warp.errors import InputFileError, InvalidParameterError
from tailor_warp.usd.garment import GARMENTS_PATH, garment_id
from tailor_warp.usd.stage import AVATAR_PATH, add_sublayer, new_layer_stage, save_stage

DRAPE_LAYER = "drape.usdc"
TEXT_DRAPE_LAYER = "drape.usda"  # what earlier versions wrote; replaced by the crate layer
STRAIN_PRIMVAR = "simStrain"


def drape_stage(positions: dict[str, np.ndarray], vertex_strain: dict[str, np.ndarray], fps: float) -> Usd.Stage:
    """The drape layer as an in-memory stage: ``positions[name]`` is (T + 1, V, 3) per garment."""
    if not positions:
        raise InvalidParameterError("the drape layer needs at least one garment's frames")
    frames = {p.shape[0] for p in positions.values()}
    if len(frames) != 1:
        raise InvalidParameterError(f"every garment needs the same number of frames: got {sorted(frames)}")
    last = frames.pop() - 1
    stage = new_layer_stage()
    stage.SetStartTimeCode(0)
    stage.SetEndTimeCode(last)
    stage.SetTimeCodesPerSecond(fps)
    stage.SetFramesPerSecond(fps)
    stage.OverridePrim(AVATAR_PATH)
    stage.OverridePrim(GARMENTS_PATH)
    for name, frames_of in positions.items():
        prim = stage.OverridePrim(f"{GARMENTS_PATH}/{garment_id(name)}")
        mesh = UsdGeom.Mesh(prim)
        points = mesh.CreatePointsAttr()
        extent = mesh.CreateExtentAttr()
        for t, p in enumerate(np.asarray(frames_of, dtype=np.float32)):
            points.Set(Vt.Vec3fArray.FromNumpy(p), Usd.TimeCode(t))
            extent.Set(Vt.Vec3fArray([Gf.Vec3f(*p.min(axis=0).tolist()), Gf.Vec3f(*p.max(axis=0).tolist())]), Usd.TimeCode(t))
        if name in vertex_strain:
            strain = UsdGeom.PrimvarsAPI(prim).CreatePrimvar(STRAIN_PRIMVAR, Sdf.ValueTypeNames.FloatArray, UsdGeom.Tokens.vertex)
            strain.Set(Vt.FloatArray.FromNumpy(np.asarray(vertex_strain[name], dtype=np.float32)))
    return stage


def write_drape_layer(avatar_usda: Path | str, positions: dict[str, np.ndarray], vertex_strain: dict[str, np.ndarray], fps: float) -> Path:
    """Write ``drape.usdc`` beside ``avatar_usda``, sublayer it strongest and set the avatar's time range.

    A text ``drape.usda`` an earlier version wrote is taken out of the sublayers and removed."""
    avatar = Path(avatar_usda)
    if not avatar.is_file():
        raise InputFileError(f"avatar {str(avatar)!r} does not exist: expected an avatar.usda written by 'tailor body'")
    stage = drape_stage(positions, vertex_strain, fps)
    path = save_stage(stage, avatar.parent / DRAPE_LAYER)
    add_sublayer(avatar, f"./{DRAPE_LAYER}", strongest=True)
    _set_time_range(avatar, stage.GetStartTimeCode(), stage.GetEndTimeCode(), fps)
    (avatar.parent / TEXT_DRAPE_LAYER).unlink(missing_ok=True)
    return path


def _set_time_range(root_path: Path, start: float, end: float, fps: float) -> None:
    layer = Sdf.Layer.FindOrOpen(str(root_path))
    if layer is None:
        raise InputFileError(f"USD file {str(root_path)!r} cannot be opened as a layer")
    layer.startTimeCode, layer.endTimeCode = start, end
    if f"./{TEXT_DRAPE_LAYER}" in layer.subLayerPaths:
        layer.subLayerPaths.remove(f"./{TEXT_DRAPE_LAYER}")
    layer.timeCodesPerSecond = layer.framesPerSecond = fps
    with atomic_path(root_path) as tmp:
        if not layer.Export(str(tmp)):
            raise OSError(f"USD could not write {str(root_path)!r}")
    layer.Reload()
