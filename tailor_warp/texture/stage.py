"""The texture stage: a garment's maps from its spec, the files, the fabric simcheck drapes.

:func:`texture_size` picks the texture's side from the layout's scale so a garment gets
:data:`MIN_TEXELS_PER_CM` texels per centimetre (a t-shirt: 2048); :func:`texture_garment` draws a
:class:`~tailor_warp.texture.procedural.FabricDesign` onto it; :func:`texture_garments` does every
garment of an avatar with either backend and states the figures; :func:`write_textures` writes
the maps under ``garments/textures/``. The stage settles each garment's fabric (the design's
material), which simcheck then drapes.
"""

from __future__ import annotations

import dataclasses
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tailor_warp.errors import InvalidParameterError
from tailor_warp.texture.bake import TexelMap, texel_map
from tailor_warp.texture.pattern_space import PatternSpace, pattern_space
from tailor_warp.texture.procedural import Fabric, FabricDesign, generate
from tailor_warp.texture.render import SurfaceMesh, garment_surface
from tailor_warp.types import Garment

MIN_TEXELS_PER_CM = 10.0
# A side this close to the density is taken: the next power of two would quadruple the bytes for
# the last few percent of density (the demo's jeans get 9.93 texels/cm at 2048, 4096 would be 16 MB
# of maps for 0.7 % more)
DENSITY_SLACK = 0.05
MAX_SIZE = 8192
RIB_EDGES = ("hem", "cuff", "waist")  # boundary labels (before any _left/_right) a knit finishes with rib
RIB_BAND_M = 0.035


@dataclass
class GarmentTexture:
    """A garment's maps and where they came from."""

    fabric: Fabric
    design: FabricDesign
    space: PatternSpace
    texels: TexelMap
    surface: SurfaceMesh

    @property
    def size(self) -> int:
        return self.space.size

    @property
    def texels_per_cm(self) -> float:
        return 0.01 / self.space.texel_size


def texture_size(surface: SurfaceMesh, texels_per_cm: float = MIN_TEXELS_PER_CM) -> int:
    """The smallest power-of-two side giving at least ``texels_per_cm`` on the garment, less
    :data:`DENSITY_SLACK`."""
    if not texels_per_cm > 0.0:
        raise InvalidParameterError(f"texels_per_cm={texels_per_cm!r} is invalid: expected a positive density")
    needed = surface.meters_per_uv * 100.0 * texels_per_cm * (1.0 - DENSITY_SLACK)
    size = 1 << max(int(np.ceil(np.log2(max(needed, 1.0)))), 6)
    if size > MAX_SIZE:
        raise InvalidParameterError(f"a density of {texels_per_cm} texels/cm needs a {size}^2 texture: "
                                    f"expected at most {MAX_SIZE}^2 (lower the density)")
    return size


def garment_texels(garment: Garment, size: int | None = None, device: str | None = None) -> tuple[SurfaceMesh, TexelMap]:
    """The garment's textured surface and its texel map (``size``: texture side, default by density):
    the texture's device work, a raster on ``device``; what follows it is numpy."""
    surface = garment_surface(garment.vertices, garment.faces, garment.uv, garment.uv_faces)
    return surface, texel_map(surface, texture_size(surface) if size is None else int(size), device)


def texture_garment(garment: Garment, design: FabricDesign, size: int | None = None, device: str | None = None) -> GarmentTexture:
    """The procedural maps of ``garment`` in its pattern UVs (``size``: texture side, default by density)."""
    return painted_texture(garment, design, *garment_texels(garment, size, device))


def painted_texture(garment: Garment, design: FabricDesign, surface: SurfaceMesh, texels: TexelMap) -> GarmentTexture:
    """The procedural maps of ``design`` on ``garment``'s texel map: numpy only, no Warp array touched, so any
    number of threads may paint at once on any device."""
    space = pattern_space(surface, texels, garment.pattern_uv)
    fabric = generate(space.q, design, space.texel_size)
    if design.material == "knit" and design.kind != "ribbing":
        fabric = _ribbed_edges(fabric, garment, design, space, texels)
    return GarmentTexture(fabric, design, space, texels, surface)


def _ribbed_edges(fabric: Fabric, garment: Garment, design: FabricDesign, space: PatternSpace, texels: TexelMap) -> Fabric:
    """A knit's hems, cuffs and waistbands drawn as rib bands :data:`RIB_BAND_M` deep (3D distance to the edge)."""
    from scipy import ndimage
    from scipy.spatial import cKDTree

    loops = [loop for label, group in garment.boundaries.items() if label.split("_")[0] in RIB_EDGES for loop in group]
    if not loops:
        return fabric
    edge = np.asarray(garment.vertices, dtype=np.float64)[np.concatenate(loops)]
    distance = np.full(space.size * space.size, np.inf)
    distance[texels.texels] = cKDTree(edge).query(texels.position.astype(np.float64))[0]
    distance = distance.reshape(space.size, space.size)
    if not space.inside.all():  # gutters take their chart neighbour's distance
        nearest = ndimage.distance_transform_edt(~space.inside, return_distances=False, return_indices=True)
        distance = distance[nearest[0], nearest[1]]
    band = distance < RIB_BAND_M
    if not band.any():
        return fabric
    rib = generate(space.q, dataclasses.replace(design, kind="ribbing"), space.texel_size)
    return Fabric(np.where(band[..., None], rib.albedo, fabric.albedo), np.where(band[..., None], rib.normal, fabric.normal),
                  np.where(band, rib.roughness, fabric.roughness))


BACKENDS: tuple[str, ...] = ("procedural", "diffusers")
DATA_MAP_COLOR_SPACES = {"normal": "Raw", "roughness": "Raw"}  # the albedo is sRGB colour, written on its own


@dataclass
class TexturedGarment:
    """What the texture stage hands on for one garment: its 8-bit maps (as written), the fabric
    preset simcheck drapes it with, and the figures the report states."""

    name: str
    fabric: str
    albedo: np.ndarray  # (S, S, 3) uint8 sRGB
    normal: np.ndarray  # (S, S, 3) uint8, 0.5 + n / 2
    roughness: np.ndarray  # (S, S) uint8
    figures: dict

    def maps(self) -> dict[str, np.ndarray]:
        """The maps as float arrays in [0, 1], by name."""
        return {name: getattr(self, name).astype(np.float32) / 255.0 for name in ("albedo", *DATA_MAP_COLOR_SPACES)}


def spec_designs(specs: list, seed: int = 0) -> list[FabricDesign]:
    """The design each garment of ``specs`` asks for, the ``index``-th drawn with ``seed + index``."""
    from tailor_warp.texture.design import design_for

    return [design_for(spec, seed + index) for index, spec in enumerate(specs)]


def texture_fabrics(specs: list, seed: int = 0) -> list[str]:
    """The fabric :func:`texture_garments` settles for each garment of ``specs`` when no ``designs``
    override them (their designs' materials), known before any map is drawn, so simcheck can
    drape it while the maps are painted."""
    return [design.material for design in spec_designs(specs, seed)]


def texture_garments(specs: list, garments: list[Garment], seed: int = 0, backend: str = "procedural",
                     model_dir: str | None = None, body=None, designs: list[FabricDesign] | None = None,
                     device: str | None = None, size: int | None = None, diffusion=None,
                     threads: int | None = None) -> list[TexturedGarment]:
    """Texture every garment as its spec asks (``designs`` override the specs' own), in order.

    The procedural backend rasterises every garment's texels on this thread (the device work, kept
    on one thread: :mod:`tailor_warp.devices` says why), then paints the maps in ``threads`` threads
    at once (default: one per garment, up to the CPU count): whole-array numpy, which releases the GIL.

    ``size`` is the texture side (default: at least :data:`MIN_TEXELS_PER_CM` on each garment).

    ``procedural`` draws the design; ``diffusers`` paints the albedo with the diffusion backend from
    the spec's texture description (``model_dir``: a local SDXL + depth ControlNet folder), fills what
    no view saw (:mod:`~tailor_warp.texture.refine`), refines it by SDEdit (the paper's UV
    refinement; ``refine_strength`` 0 turns it off) and keeps the design's relief and roughness.
    ``diffusion`` is the backend's :class:`~tailor_warp.texture.diffusion.DiffusionSettings`
    (default: the paper's); its texture size is each garment's.
    """
    import time

    from tailor_warp.texture.metrics import mirror_error, seam_discontinuity

    if backend not in BACKENDS:
        raise InvalidParameterError(f"texture backend {backend!r} is unknown: expected one of {', '.join(BACKENDS)}")
    if backend == "diffusers" and not model_dir:
        raise InvalidParameterError("texture backend 'diffusers' needs --texture-model DIR: expected a local SDXL + "
                                    "depth ControlNet folder")
    pipeline = _diffusion_pipeline(model_dir, device) if backend == "diffusers" else None
    designs = designs or spec_designs(specs, seed)

    def rastered(garment: Garment) -> tuple[float, SurfaceMesh, TexelMap]:
        started = time.perf_counter()
        surface, texels = garment_texels(garment, size, device)
        return time.perf_counter() - started, surface, texels

    rasters = [rastered(garment) for garment in garments]

    def textured(index: int) -> TexturedGarment:
        spec, garment, design = specs[index], garments[index], designs[index]
        started = time.perf_counter()
        raster_seconds, surface, texels = rasters[index]
        texture = painted_texture(garment, design, surface, texels)
        albedo, coverage, views = texture.fabric.albedo, 1.0, 0
        if pipeline is not None:
            occluders = [(body.vertices, body.faces)] if body is not None else []
            occluders += [(g.vertices, g.faces) for g in garments if g is not garment]
            albedo, coverage, views = _diffusion_albedo(pipeline, garment, spec, texture, seed + index, occluders, diffusion)
        else:
            coverage = float(np.isfinite(albedo[texture.space.inside]).all(axis=1).mean())
        figures = {
            "backend": backend, "pattern": design.kind, "material": design.material, "texels": texture.size,
            "texels_per_cm": round(texture.texels_per_cm, 2), "views": views, "coverage": round(coverage, 5),
            "seam_discontinuity": round(seam_discontinuity(albedo, texture.surface), 4),
            "mirror_error": round(mirror_error(albedo, texture.surface, garment.mirror), 4) if design.symmetric else None,
            "seconds": round(raster_seconds + time.perf_counter() - started, 3),
        }
        return TexturedGarment(garment.name, design.material, _bytes(albedo), _bytes(texture.fabric.normal),
                               _bytes(texture.fabric.roughness), figures)

    threads = min(len(garments), os.cpu_count() or 1) if threads is None else threads
    if pipeline is not None or threads < 2:  # the diffusion model paints one garment at a time
        return [textured(index) for index in range(len(garments))]
    with ThreadPoolExecutor(threads) as pool:
        return list(pool.map(textured, range(len(garments))))


def write_textures(textures_dir: Path | str, stem: str, maps: dict[str, np.ndarray], file_format: str = "png",
                   tx: bool = False) -> list[Path]:
    """Write ``<stem>_albedo.jpg`` and ``<stem>_normal|roughness.<format>`` (``.tx`` beside them with ``tx``).

    The albedo is always the JPEG the garment layer names (``usd.materials.albedo_file``);
    ``file_format`` (png, exr) applies to the data maps, where EXR keeps them in half floats.
    """
    from tailor_warp.usd.materials import TEXTURE_FORMATS, albedo_file, make_tx, write_albedo, write_map

    if file_format not in TEXTURE_FORMATS:
        raise InvalidParameterError(f"texture format {file_format!r} is unknown: expected one of {', '.join(TEXTURE_FORMATS)}")
    textures_dir = Path(textures_dir)
    paths = [write_albedo(textures_dir / albedo_file(stem), maps["albedo"])]
    for name, color_space in DATA_MAP_COLOR_SPACES.items():
        path = write_map(textures_dir / f"{stem}_{name}.{file_format}", maps[name], color_space)
        paths.append(path)
        converted = make_tx(path) if tx else None
        if converted is not None:
            paths.append(converted)
    return paths


def _bytes(image: np.ndarray) -> np.ndarray:
    return np.round(np.clip(image, 0.0, 1.0) * 255.0).astype(np.uint8)


def _diffusion_pipeline(model_dir: str, device: str | None):
    from tailor_warp.devices import resolve_device
    from tailor_warp.texture.diffusion import load_texture_pipeline

    device = resolve_device(device)
    return load_texture_pipeline(model_dir, device="cuda" if device.startswith("cuda") else "cpu")


def _diffusion_albedo(pipeline, garment: Garment, spec, texture: GarmentTexture, seed: int, occluders: list, settings):
    """The diffusion backend's albedo at the texture's size, unseen texels filled, then refined by
    SDEdit where ``settings.refine_strength`` > 0: (albedo, coverage, views).

    The SDEdit pass redoes each texel by one minus its first-pass weight over the largest (the
    paper's texture mask): what the views saw head-on stays, what they saw obliquely is redone.
    """
    from tailor_warp.texture.diffusion import DiffusionSettings, diffusion_texture, sdedit_refine
    from tailor_warp.texture.refine import refine

    prompt = spec.texture_description or spec.description or f"{spec.pattern} {spec.material} {spec.template}"
    settings = dataclasses.replace(settings or DiffusionSettings(), texture_size=texture.size)
    mesh = (garment.vertices, garment.faces, garment.uv, garment.uv_faces)
    result = diffusion_texture(pipeline, *mesh, prompt, settings, symmetric=spec.symmetric_texture, seed=seed,
                               occluders=occluders)
    refined = refine(result.albedo, result.weight, texture.surface, texture.texels)
    albedo = refined.texture
    if settings.refine_strength > 0.0:
        edit = 1.0 - result.weight / max(float(result.weight.max()), 1e-12)
        albedo = sdedit_refine(pipeline, albedo, *mesh, prompt, settings, symmetric=spec.symmetric_texture, seed=seed,
                               occluders=occluders, edit_mask=edit).albedo
    return albedo, refined.coverage, len(result.renders)


def garment_albedos(textures_dir: Path | str, garments: list[Garment]) -> list[np.ndarray | None]:
    """Each garment's albedo texture read back from its file (None where there is none), for previews."""
    import OpenImageIO as oiio

    from tailor_warp.usd.garment import garment_id
    from tailor_warp.usd.materials import albedo_file

    out = []
    for garment in garments:
        path = Path(textures_dir) / albedo_file(garment_id(garment.name))
        image = oiio.ImageBuf(str(path)) if path.is_file() else None
        out.append(np.asarray(image.get_pixels(oiio.UINT8))[:, :, :3] if image is not None and not image.has_error else None)
    return out
