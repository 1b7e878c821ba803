"""UsdPreviewSurface materials with albedo, normal and roughness textures, and the texture files.

The wiring is the canonical one of USD's simpleShading tutorial: the material's
``frame:stPrimvarName`` feeds a ``UsdPrimvarReader_float2``, whose result feeds the ``st`` of a
``UsdUVTexture``, whose ``rgb`` feeds the surface's ``diffuseColor``. Albedo textures are sRGB.
A normal map is raw data encoded as ``0.5 + n / 2`` (tangent space, +Z out of the surface), so
its ``UsdUVTexture`` reads it with ``scale = (2, 2, 2, 1)`` and ``bias = (-1, -1, -1, 0)`` into the
surface's ``normal``; a roughness map is raw and its ``r`` feeds ``roughness``. Albedo files are
JPEG (quality :data:`ALBEDO_QUALITY`): colour survives lossy compression unseen, and a 4K procedural
fabric is 4 MB instead of 16 MB as PNG; the data maps are PNG (8-bit) or OpenEXR (half float),
lossless, since a normal or roughness error is a shading error. All are written with OpenImageIO
(atomically); :func:`make_tx` converts a map to a tiled, mip-mapped ``.tx`` with OpenImageIO's
``maketx`` where that tool is installed.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
from pxr import Sdf, Usd, UsdShade

from tailor_warp.atomic import atomic_path
from tailor_warp.errors import InvalidParameterError, OutputPathError
from tailor_warp.images import write_image

MAP_NAMES = ("albedo", "normal", "roughness")
TEXTURE_FORMATS = ("png", "exr")  # of the data maps (normal, roughness)
ALBEDO_QUALITY = 90


def albedo_file(stem: str) -> str:
    """The albedo texture's file name for ``stem`` (a garment id, or ``body``)."""
    return f"{stem}_albedo.jpg"


def write_albedo(path: Path | str, rgb_image: np.ndarray) -> Path:
    """Write an (H, W, 3) sRGB image with values in [0, 1] as an 8-bit JPEG at ``path``, atomically."""
    import OpenImageIO as oiio

    image = np.asarray(rgb_image, dtype=np.float32)
    if image.ndim != 3 or image.shape[2] != 3 or not np.isfinite(image).all():
        raise InvalidParameterError(f"albedo image has shape {image.shape}: expected finite (H, W, 3) RGB values")
    pixels = np.round(np.clip(image, 0.0, 1.0) * 255.0).astype(np.uint8)
    return write_image(Path(path), pixels, oiio.UINT8, "sRGB", OutputPathError, compression=f"jpeg:{ALBEDO_QUALITY}")


def write_map(path: Path | str, image: np.ndarray, color_space: str) -> Path:
    """Write an (H, W) or (H, W, C) map with values in [0, 1] at ``path`` (.png: 8-bit, .exr: half), atomically.

    ``color_space`` is ``"sRGB"`` (albedo) or ``"Raw"`` (normal, roughness: data, not colour).
    """
    import OpenImageIO as oiio

    path = Path(path)
    pixels = np.asarray(image, dtype=np.float32)
    if pixels.ndim == 2:
        pixels = pixels[:, :, None]
    if pixels.ndim != 3 or pixels.shape[2] not in (1, 3) or not np.isfinite(pixels).all():
        raise InvalidParameterError(f"map {path.name!r} has shape {pixels.shape}: expected finite (H, W), (H, W, 1) or (H, W, 3)")
    suffix = path.suffix.lower().lstrip(".")
    if suffix not in TEXTURE_FORMATS:
        raise InvalidParameterError(f"texture file {str(path)!r}: format {suffix!r} is not written: expected {TEXTURE_FORMATS}")
    pixels = np.clip(pixels, 0.0, 1.0)
    kind = oiio.UINT8 if suffix == "png" else oiio.HALF
    data = np.round(pixels * 255.0).astype(np.uint8) if suffix == "png" else pixels
    tag = color_space if suffix == "png" or color_space == "Raw" else "lin_srgb"
    return write_image(path, data, kind, tag, OutputPathError)


def make_tx(path: Path | str) -> Path | None:
    """``path`` converted beside itself to a tiled, mip-mapped ``.tx`` with ``maketx``; ``None`` where maketx is absent."""
    tool = shutil.which("maketx")
    if tool is None:
        return None
    path = Path(path)
    target = path.with_suffix(".tx")
    with atomic_path(target) as tmp:
        result = subprocess.run([tool, str(path), "-o", str(tmp)], check=False, capture_output=True, text=True)
        if result.returncode != 0:
            raise OutputPathError(f"maketx could not convert {str(path)!r}: {result.stderr.strip() or result.stdout.strip()}")
    return target


def existing_maps(textures_dir: Path | str, stem: str, rel_prefix: str = "./textures/") -> dict[str, str]:
    """The normal and roughness maps ``<stem>_<map>.{tx,exr,png}`` present in ``textures_dir``, as
    :func:`define_preview_material` keywords holding layer-relative paths (``.tx`` preferred)."""
    found = {}
    for name in ("normal", "roughness"):
        for suffix in ("tx", *reversed(TEXTURE_FORMATS)):
            if (Path(textures_dir) / f"{stem}_{name}.{suffix}").is_file():
                found[f"{name}_rel_path"] = f"{rel_prefix}{stem}_{name}.{suffix}"
                break
    return found


def define_preview_material(
    stage: Usd.Stage,
    path: str,
    albedo_rel_path: str,
    roughness: float = 0.5,
    metallic: float = 0.0,
    specular_color: tuple[float, float, float] | None = None,
    st_primvar: str = "st",
    normal_rel_path: str | None = None,
    roughness_rel_path: str | None = None,
) -> UsdShade.Material:
    """A UsdPreviewSurface material at ``path`` whose diffuse colour is the texture ``albedo_rel_path``.

    ``albedo_rel_path`` is relative to the layer being authored (for example
    ``./textures/body_albedo.jpg``); meshes read it through their ``st_primvar`` texture coordinates.
    ``normal_rel_path`` and ``roughness_rel_path`` wire those maps too (``roughness_rel_path``
    replaces the constant ``roughness``).
    """
    material = UsdShade.Material.Define(stage, path)
    # usd-core 26 declares UsdPrimvarReader's varname as a string (older releases: token).
    st_name = material.CreateInput("frame:stPrimvarName", Sdf.ValueTypeNames.String)
    st_name.Set(st_primvar)

    reader = UsdShade.Shader.Define(stage, f"{path}/StReader")
    reader.CreateIdAttr("UsdPrimvarReader_float2")
    reader.CreateInput("varname", Sdf.ValueTypeNames.String).ConnectToSource(st_name)
    reader.CreateOutput("result", Sdf.ValueTypeNames.Float2)

    albedo = _texture(stage, f"{path}/Albedo", albedo_rel_path, reader, "sRGB")
    albedo.CreateOutput("rgb", Sdf.ValueTypeNames.Float3)

    surface = UsdShade.Shader.Define(stage, f"{path}/Surface")
    surface.CreateIdAttr("UsdPreviewSurface")
    surface.CreateInput("diffuseColor", Sdf.ValueTypeNames.Color3f).ConnectToSource(albedo.ConnectableAPI(), "rgb")
    if roughness_rel_path is None:
        surface.CreateInput("roughness", Sdf.ValueTypeNames.Float).Set(float(roughness))
    else:
        rough = _texture(stage, f"{path}/Roughness", roughness_rel_path, reader, "raw")
        rough.CreateOutput("r", Sdf.ValueTypeNames.Float)
        surface.CreateInput("roughness", Sdf.ValueTypeNames.Float).ConnectToSource(rough.ConnectableAPI(), "r")
    if normal_rel_path is not None:
        normal = _texture(stage, f"{path}/Normal", normal_rel_path, reader, "raw")
        normal.CreateInput("scale", Sdf.ValueTypeNames.Float4).Set((2.0, 2.0, 2.0, 1.0))
        normal.CreateInput("bias", Sdf.ValueTypeNames.Float4).Set((-1.0, -1.0, -1.0, 0.0))
        normal.CreateOutput("rgb", Sdf.ValueTypeNames.Float3)
        surface.CreateInput("normal", Sdf.ValueTypeNames.Normal3f).ConnectToSource(normal.ConnectableAPI(), "rgb")
    surface.CreateInput("metallic", Sdf.ValueTypeNames.Float).Set(float(metallic))
    if specular_color is not None:
        surface.CreateInput("useSpecularWorkflow", Sdf.ValueTypeNames.Int).Set(1)
        surface.CreateInput("specularColor", Sdf.ValueTypeNames.Color3f).Set(tuple(float(c) for c in specular_color))
    material.CreateSurfaceOutput().ConnectToSource(surface.ConnectableAPI(), "surface")
    return material


def _texture(stage: Usd.Stage, path: str, file_rel_path: str, reader: UsdShade.Shader, color_space: str) -> UsdShade.Shader:
    """A UsdUVTexture reading ``file_rel_path`` at the reader's st, repeating, in ``color_space``."""
    texture = UsdShade.Shader.Define(stage, path)
    texture.CreateIdAttr("UsdUVTexture")
    texture.CreateInput("file", Sdf.ValueTypeNames.Asset).Set(Sdf.AssetPath(file_rel_path))
    texture.CreateInput("st", Sdf.ValueTypeNames.Float2).ConnectToSource(reader.ConnectableAPI(), "result")
    texture.CreateInput("sourceColorSpace", Sdf.ValueTypeNames.Token).Set(color_space)
    texture.CreateInput("wrapS", Sdf.ValueTypeNames.Token).Set("repeat")
    texture.CreateInput("wrapT", Sdf.ValueTypeNames.Token).Set("repeat")
    return texture


def bind_material(prim: Usd.Prim, material: UsdShade.Material) -> None:
    """Bind ``material`` to ``prim`` with the MaterialBindingAPI applied (validators require it)."""
    UsdShade.MaterialBindingAPI.Apply(prim).Bind(material)
