"""The root layer ``avatar.usda``, and writing a whole avatar for a body.

``avatar.usda`` (text, for a person to read) carries the stage metadata, defines ``/Avatar`` (a
SkelRoot of kind component, the default prim) with its ``assetInfo`` (name, version, prompt, the
spec's hash) and ``extentsHint``, sublayers the body, and brings each garment and the hair in as
payloads (``tailor_warp.usd.stage.add_payload``): opened with ``Usd.Stage.LoadNone`` the avatar
reads the body and its proxy only.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path

import numpy as np
from pxr import Kind, Usd, UsdGeom, UsdSkel

from tailor_warp import __version__
from tailor_warp.atomic import ensure_writable_dir
from tailor_warp.errors import OutputPathError
from tailor_warp.types import Body
from tailor_warp.usd.body import write_body_layer
from tailor_warp.usd.garment import BODY_STEM, GARMENTS_PATH
from tailor_warp.usd.materials import albedo_file, write_albedo
from tailor_warp.usd.stage import (
    AVATAR_PATH,
    LAYER_FORMAT_KEY,
    check_layer_format,
    edited_layer,
    export_with_sublayers,
    new_layer_stage,
    update_extents_hint,
)

AVATAR_FILE = "avatar.usda"
BODY_ALBEDO = f"textures/{albedo_file('body')}"


def avatar_file(out: Path | str) -> Path:
    """The ``avatar.usda`` path for ``out``: a folder, or a file path ending in ``.usda``."""
    out = Path(out)
    if out.suffix == "":
        return out / AVATAR_FILE
    if out.suffix != ".usda":
        raise OutputPathError(f"output {str(out)!r} is not a .usda file: expected a folder or a path such as out/avatar.usda")
    return out


def write_avatar_root(path: Path | str, sublayers: list[str], layer_format: str = "usdc") -> Path:
    """Write the root layer at ``path`` (atomically) with ``sublayers`` (relative paths, strongest first)."""
    stage = new_layer_stage()
    root = UsdSkel.Root.Define(stage, AVATAR_PATH)
    Usd.ModelAPI(root).SetKind(Kind.Tokens.component)
    UsdGeom.ModelAPI.Apply(root.GetPrim())  # extentsHint lives in this schema
    UsdGeom.Scope.Define(stage, GARMENTS_PATH)  # the garments' payload prims sit under a typed scope even unloaded
    return export_with_sublayers(stage, path, [f"./{sub}" for sub in sublayers],
                                 customLayerData={LAYER_FORMAT_KEY: check_layer_format(layer_format)})


def author_asset_info(avatar_usda: Path | str, name: str, prompt: str, spec: dict) -> None:
    """``assetInfo`` on ``/Avatar``: ``name``, ``version`` (tailor-warp's), ``prompt`` and ``specHash``,
    the SHA-256 of the spec as sorted JSON, which tells two avatars made from one spec."""
    digest = hashlib.sha256(json.dumps(spec, sort_keys=True, default=str).encode()).hexdigest()
    with edited_layer(avatar_usda) as layer:
        layer.GetPrimAtPath(AVATAR_PATH).assetInfo = {
            "name": name, "version": __version__, "prompt": prompt or "", "specHash": digest}


def write_avatar(out: Path | str, body: Body, skin_albedo: np.ndarray, layer_format: str = "usdc") -> Path:
    """Write ``avatar.usda`` + the body layer + the skin albedo texture for ``body``; returns avatar.usda.

    ``skin_albedo`` is the (H, W, 3) sRGB texture in the body's UVs (the body stage computes it).
    ``layer_format`` ``usdc`` (crate) or ``usda`` (text) is kept by every later layer. The files go
    beside each other (``out`` is a folder or the avatar.usda path). Each file is written
    atomically and the root last, so a failure never leaves a root pointing at a missing or
    half-written layer. A fresh root lists only the body layer.
    """
    avatar = avatar_file(out)
    folder = ensure_writable_dir(avatar.parent)
    ensure_writable_dir(folder / Path(BODY_ALBEDO).parent)
    write_albedo(folder / BODY_ALBEDO, skin_albedo)
    body_file = f"{BODY_STEM}.{check_layer_format(layer_format)}"
    write_body_layer(folder / body_file, body, f"./{BODY_ALBEDO}")
    write_avatar_root(avatar, [body_file], layer_format)
    author_asset_info(avatar, folder.name, "", {"body": dataclasses.asdict(body.spec)})
    update_extents_hint(avatar)
    return avatar
