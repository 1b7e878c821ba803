"""UsdPreviewSurface materials with an albedo texture, and the texture files themselves.

The wiring is the canonical one of USD's simpleShading tutorial: the material's
``frame:stPrimvarName`` feeds a ``UsdPrimvarReader_float2``, whose result feeds the ``st`` of a
``UsdUVTexture``, whose ``rgb`` feeds the surface's ``diffuseColor``. Albedo textures are sRGB;
files are 8-bit PNG written with OpenImageIO (atomically).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pxr import Sdf, Usd, UsdShade

from tailor_warp.errors import InvalidParameterError
from tailor_warp.images import write_png


def write_albedo_png(path: Path | str, rgb_image: np.ndarray) -> Path:
    """Write an (H, W, 3) sRGB image with values in [0, 1] as an 8-bit PNG at ``path``, atomically."""
    image = np.asarray(rgb_image, dtype=np.float32)
    if image.ndim != 3 or image.shape[2] != 3 or not np.isfinite(image).all():
        raise InvalidParameterError(f"albedo image has shape {image.shape}: expected finite (H, W, 3) RGB values")
    return write_png(path, np.round(np.clip(image, 0.0, 1.0) * 255.0).astype(np.uint8))


def define_preview_material(
    stage: Usd.Stage,
    path: str,
    albedo_rel_path: str,
    roughness: float = 0.5,
    metallic: float = 0.0,
    specular_color: tuple[float, float, float] | None = None,
    st_primvar: str = "st",
) -> UsdShade.Material:
    """A UsdPreviewSurface material at ``path`` whose diffuse colour is the texture ``albedo_rel_path``.

    ``albedo_rel_path`` is relative to the layer being authored (for example
    ``./textures/body_albedo.png``); meshes read it through their ``st_primvar`` texture coordinates.
    """
    material = UsdShade.Material.Define(stage, path)
    # usd-core 26 declares UsdPrimvarReader's varname as a string (older releases: token).
    st_name = material.CreateInput("frame:stPrimvarName", Sdf.ValueTypeNames.String)
    st_name.Set(st_primvar)

    reader = UsdShade.Shader.Define(stage, f"{path}/StReader")
    reader.CreateIdAttr("UsdPrimvarReader_float2")
    reader.CreateInput("varname", Sdf.ValueTypeNames.String).ConnectToSource(st_name)
    reader.CreateOutput("result", Sdf.ValueTypeNames.Float2)

    texture = UsdShade.Shader.Define(stage, f"{path}/Albedo")
    texture.CreateIdAttr("UsdUVTexture")
    texture.CreateInput("file", Sdf.ValueTypeNames.Asset).Set(Sdf.AssetPath(albedo_rel_path))
    texture.CreateInput("st", Sdf.ValueTypeNames.Float2).ConnectToSource(reader.ConnectableAPI(), "result")
    texture.CreateInput("sourceColorSpace", Sdf.ValueTypeNames.Token).Set("sRGB")
    texture.CreateInput("wrapS", Sdf.ValueTypeNames.Token).Set("repeat")
    texture.CreateInput("wrapT", Sdf.ValueTypeNames.Token).Set("repeat")
    texture.CreateOutput("rgb", Sdf.ValueTypeNames.Float3)

    surface = UsdShade.Shader.Define(stage, f"{path}/Surface")
    surface.CreateIdAttr("UsdPreviewSurface")
    surface.CreateInput("diffuseColor", Sdf.ValueTypeNames.Color3f).ConnectToSource(texture.ConnectableAPI(), "rgb")
    surface.CreateInput("roughness", Sdf.ValueTypeNames.Float).Set(float(roughness))
    surface.CreateInput("metallic", Sdf.ValueTypeNames.Float).Set(float(metallic))
    if specular_color is not None:
        surface.CreateInput("useSpecularWorkflow", Sdf.ValueTypeNames.Int).Set(1)
        surface.CreateInput("specularColor", Sdf.ValueTypeNames.Color3f).Set(tuple(float(c) for c in specular_color))
    material.CreateSurfaceOutput().ConnectToSource(surface.ConnectableAPI(), "surface")
    return material


def bind_material(prim: Usd.Prim, material: UsdShade.Material) -> None:
    """Bind ``material`` to ``prim`` with the MaterialBindingAPI applied (validators require it)."""
    UsdShade.MaterialBindingAPI.Apply(prim).Bind(material)
