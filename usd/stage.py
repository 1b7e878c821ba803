"""Stage metadata, atomic saving, sublayer bookkeeping and validation shared by every layer."""

from __future__ import annotations

from pathlib import Path

from pxr import Sdf, Usd, UsdGeom, UsdPhysics, UsdValidation

from tailor_warp.atomic import atomic_path
from tailor_warp.errors import InputFileError

AVATAR_PATH = "/Avatar"


def new_layer_stage() -> Usd.Stage:
    """An in-memory stage with our metadata: Y up, meters, kilograms, ``/Avatar`` as default prim.

    Each layer file carries the metadata itself so it validates and opens correctly on its own,
    not only when composed under ``avatar.usda``.
    """
    stage = Usd.Stage.CreateInMemory()
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    UsdPhysics.SetStageKilogramsPerUnit(stage, 1.0)  # the physics data (usd.physics) is in SI units
    stage.GetRootLayer().defaultPrim = AVATAR_PATH.lstrip("/")
    return stage


def save_stage(stage: Usd.Stage, path: Path | str) -> Path:
    """Write the stage's root layer to ``path`` atomically (temporary name, then rename)."""
    path = Path(path)
    with atomic_path(path) as tmp:
        if not stage.GetRootLayer().Export(str(tmp)):
            raise OSError(f"USD could not write {str(path)!r}")
    return path


def open_stage(path: Path | str) -> Usd.Stage:
    """Open an existing stage, with a clear error when it is missing or not USD."""
    path = Path(path)
    if not path.is_file():
        raise InputFileError(f"USD file {str(path)!r} does not exist: expected an avatar.usda written by 'tailor body'")
    try:
        stage = Usd.Stage.Open(str(path))
    except Exception as exc:  # pxr raises Tf.ErrorException with a multi-line message
        first = str(exc).strip().splitlines()[-1] if str(exc).strip() else type(exc).__name__
        raise InputFileError(f"USD file {str(path)!r} cannot be opened: {first}") from None
    if stage is None:
        raise InputFileError(f"USD file {str(path)!r} cannot be opened as a USD stage")
    return stage


def add_sublayer(root_path: Path | str, layer_path: str, strongest: bool = False) -> None:
    """Add ``layer_path`` (relative to the root layer) to the root layer's ``subLayerPaths`` once.

    ``strongest`` puts it first (for example the drape, which must override the rest pose).
    The root file is rewritten atomically.
    """
    root_path = Path(root_path)
    layer = Sdf.Layer.FindOrOpen(str(root_path))
    if layer is None:
        raise InputFileError(f"USD file {str(root_path)!r} cannot be opened as a layer")
    paths = [p for p in layer.subLayerPaths if p != layer_path]
    paths.insert(0 if strongest else len(paths), layer_path)
    if list(layer.subLayerPaths) == paths:
        return
    layer.subLayerPaths.clear()
    for p in paths:
        layer.subLayerPaths.append(p)
    with atomic_path(root_path) as tmp:
        if not layer.Export(str(tmp)):
            raise OSError(f"USD could not write {str(root_path)!r}")
    layer.Reload()


def tailor_attribute(prim: Usd.Prim, name: str, source: Path | str, remedy: str):
    """The value of ``prim``'s ``tailor:<name>`` attribute; an error naming ``remedy`` when absent."""
    attribute = prim.GetAttribute(f"tailor:{name}")
    if not attribute or not attribute.HasValue():
        raise InputFileError(f"USD file {str(source)!r}: {prim.GetPath()} lacks tailor:{name}; {remedy}")
    return attribute.Get()


def validation_errors(stage_or_path: Usd.Stage | Path | str) -> list[str]:
    """Every error USD's own validators report (all registered validators, as ``usdchecker``)."""
    stage = stage_or_path if isinstance(stage_or_path, Usd.Stage) else open_stage(stage_or_path)
    registry = UsdValidation.ValidationRegistry()
    context = UsdValidation.ValidationContext(registry.GetOrLoadAllValidators())
    return [
        f"{e.GetName()}: {e.GetMessage()}"
        for e in context.Validate(stage)
        if e.GetType() == UsdValidation.ValidationErrorType.Error
    ]
