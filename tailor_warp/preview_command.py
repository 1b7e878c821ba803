"""``tailor preview AVATAR [--time T] [-o DIR]``: the front/side/back sheet of any avatar folder.

Everything drawn is read from the avatar's USD: the body, each garment's points (at time code
``T`` of its ``animation`` drape variant when given, so a drape can be looked at frame by frame;
else the default ``settled`` variant, the delivered garment), the albedo texture each mesh's bound UsdPreviewSurface reads for its
``diffuseColor``, and the hair's render grooms when the avatar has a hair layer. Writes
``preview_front.png``, ``preview_side.png``, ``preview_back.png`` and ``preview_sheet.png``
(:func:`tailor_warp.preview.render_previews`) into ``DIR`` (default: the avatar's ``previews/``).
``--outfit NAME`` draws one outfit of an avatar with several (``tailor_warp.usd.outfit``), into
that outfit's ``previews/`` by default.
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
from pathlib import Path

import numpy as np

from tailor_warp.errors import InvalidParameterError, check_range

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("avatar", help="an avatar folder or its avatar.usda")
    parser.add_argument("--time", type=float, default=None,
                        help="time code to draw the garments at, within the avatar's start..end (default: the delivered garments)")
    parser.add_argument("--outfit", metavar="NAME", help="draw outfit NAME of an avatar with several (default: the selected one)")
    parser.add_argument("-o", "--out", default=None,
                        help="output folder (default: the avatar's previews/, or its outfits/NAME/previews/ with --outfit)")
    parser.add_argument("--width", type=int, default=512, help="width of each view in pixels")
    parser.add_argument("--height", type=int, default=768, help="height of each view in pixels")
    parser.add_argument("--device", default=None, help="cpu, cuda or cuda:N")


def stored_meshes(stage, body, garments, prims=None) -> list:
    """The preview meshes of ``body`` and ``garments`` drawn with the albedo maps their materials on
    ``stage`` bind (the body's skin map included); ``prims`` are the garments' prims (found by name
    under ``/Avatar/Garments`` when not given)."""
    from tailor_warp.preview import SKIN, PreviewMesh, avatar_meshes
    from tailor_warp.usd.body import BODY_PATH
    from tailor_warp.usd.garment import GARMENTS_PATH, garment_id

    if prims is None:
        prims = [stage.GetPrimAtPath(f"{GARMENTS_PATH}/{garment_id(g.name)}") for g in garments]
    meshes = avatar_meshes(body, garments, garment_textures=[albedo_texture(p) for p in prims])
    meshes[0] = PreviewMesh(body.vertices, body.faces, SKIN, uv=body.uv, uv_faces=body.uv_faces,
                            texture=albedo_texture(stage.GetPrimAtPath(BODY_PATH)))
    return meshes


def albedo_texture(prim) -> np.ndarray | None:
    """The (H, W, 3) uint8 image feeding the ``diffuseColor`` of ``prim``'s bound material; None when none does."""
    import OpenImageIO as oiio
    from pxr import UsdShade

    material, _ = UsdShade.MaterialBindingAPI(prim).ComputeBoundMaterial()
    surface = material.ComputeSurfaceSource()[0] if material else None
    color = surface.GetInput("diffuseColor") if surface else None
    for source in (color.GetConnectedSources()[0] if color else []):
        file_input = UsdShade.Shader(source.source.GetPrim()).GetInput("file")
        asset = file_input.Get() if file_input else None
        if asset is not None and asset.resolvedPath:
            image = oiio.ImageBuf(asset.resolvedPath)
            if not image.has_error:
                return np.asarray(image.get_pixels(oiio.UINT8))[:, :, :3]
    return None


def run(args: argparse.Namespace) -> int:
    from pxr import Usd, UsdGeom

    from tailor_warp.hair.preview import preview_strands
    from tailor_warp.preview import render_previews
    from tailor_warp.usd.avatar import avatar_file
    from tailor_warp.usd.body import read_body
    from tailor_warp.usd.drape import select_drape
    from tailor_warp.usd.garment import ANIMATION, GARMENTS_PATH, garment_id, garments_on_stage
    from tailor_warp.usd.hair import read_hair
    from tailor_warp.usd.outfit import outfit_dir, select_outfit
    from tailor_warp.usd.stage import open_stage

    for name in ("width", "height"):
        check_range("preview", f"--{name}", getattr(args, name), 16, 8192)
    avatar = avatar_file(args.avatar)
    stage = open_stage(avatar)
    if args.outfit is not None:
        select_outfit(stage, args.outfit)
    body, garments, hair = read_body(avatar), garments_on_stage(stage, avatar), read_hair(avatar)
    prims = [stage.GetPrimAtPath(f"{GARMENTS_PATH}/{garment_id(g.name)}") for g in garments]
    if args.time is not None:
        start, end = stage.GetStartTimeCode(), stage.GetEndTimeCode()
        if not start <= args.time <= end:  # also rejects NaN
            raise InvalidParameterError(f"--time {args.time:g} is outside avatar {str(avatar)!r}'s time codes: "
                                        f"expected a time in [{start:g}, {end:g}] (the drape's frames)")
        time = Usd.TimeCode(args.time)
        select_drape(stage, ANIMATION)  # the drape's frames are the garments' optional animation variant
        prims = [stage.GetPrimAtPath(p.GetPath()) for p in prims]
        garments = [dataclasses.replace(g, vertices=np.asarray(UsdGeom.Mesh(p).GetPointsAttr().Get(time), dtype=np.float64))
                    for g, p in zip(garments, prims)]
    meshes = stored_meshes(stage, body, garments, prims)
    folder = outfit_dir(avatar, args.outfit) if args.outfit is not None else avatar.parent
    out = Path(args.out) if args.out else folder / "previews"
    paths = render_previews(meshes, out, width=args.width, height=args.height, device=args.device,
                            strands=preview_strands(hair) if hair is not None else None)
    log.info("preview: %d garment(s)%s%s -> %s", len(garments), ", hair" if hair is not None else "",
             f" at time {args.time:g}" if args.time is not None else "", paths[-1])
    return 0
