"""The root layer ``avatar.usda``, and writing a whole avatar for a body.

``avatar.usda`` carries the stage metadata, defines ``/Avatar`` (a SkelRoot of kind component,
the default prim) and lists the other layers in ``subLayerPaths``; every layer authors under
``/Avatar``, so they compose. Later stages add their layers with
``tailor_warp.usd.stage.add_sublayer``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from pxr import Kind, Sdf, Usd, UsdSkel

from tailor_warp.atomic import atomic_path, ensure_writable_dir
from tailor_warp.errors import OutputPathError
from tailor_warp.types import Body
from tailor_warp.usd.body import write_body_layer
from tailor_warp.usd.materials import write_albedo_png
from tailor_warp.usd.stage import AVATAR_PATH, new_layer_stage

AVATAR_FILE = "avatar.usda"
BODY_FILE = "body.usda"
BODY_ALBEDO = "textures/body_albedo.png"


def avatar_file(out: Path | str) -> Path:
    """The ``avatar.usda`` path for ``out``: a folder, or a file path ending in ``.usda``."""
    out = Path(out)
    if out.suffix == "":
        return out / AVATAR_FILE
    if out.suffix != ".usda":
        raise OutputPathError(f"output {str(out)!r} is not a .usda file: expected a folder or a path such as out/avatar.usda")
    return out


def write_avatar_root(path: Path | str, sublayers: Sequence[str]) -> Path:
    """Write the root layer at ``path`` (atomically) with ``sublayers`` (relative paths, strongest first)."""
    stage = new_layer_stage()
    root = UsdSkel.Root.Define(stage, AVATAR_PATH)
    Usd.ModelAPI(root).SetKind(Kind.Tokens.component)
    # Listed on a detached copy: on the live in-memory stage USD would try (and warn) to load them.
    layer = Sdf.Layer.CreateAnonymous(".usda")
    layer.TransferContent(stage.GetRootLayer())
    layer.subLayerPaths = [f"./{sub}" for sub in sublayers]
    path = Path(path)
    with atomic_path(path) as tmp:
        if not layer.Export(str(tmp)):
            raise OSError(f"USD could not write {str(path)!r}")
    return path


def write_avatar(out: Path | str, body: Body) -> Path:
    """Write ``avatar.usda`` + ``body.usda`` + the skin albedo texture for ``body``; returns avatar.usda.

    The files go beside each other (``out`` is a folder or the avatar.usda path). Each file is
    written atomically and the root last, so a failure never leaves a root pointing at a missing
    or half-written layer. A fresh root lists only the body layer.
    """
    from tailor_warp.body.skin import skin_albedo

    avatar = avatar_file(out)
    folder = ensure_writable_dir(avatar.parent)
    ensure_writable_dir(folder / Path(BODY_ALBEDO).parent)
    write_albedo_png(folder / BODY_ALBEDO, skin_albedo(body))
    write_body_layer(folder / BODY_FILE, body, f"./{BODY_ALBEDO}")
    return write_avatar_root(avatar, [BODY_FILE])
