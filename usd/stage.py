"""Stage metadata, the one atomic layer export, root-layer bookkeeping and validation shared by every layer.

Layers with bulk data are crate (``.usdc``: binary, read lazily, about a third of the text size);
the root ``avatar.usda`` stays text so a person can read what the avatar is made of. An avatar
written with ``--usda`` records ``"tailor:layerFormat": "usda"`` in the root layer's
``customLayerData``, and every later writer (fit, texture, hair, simcheck) keeps that format:
:func:`layer_file` names each layer from it.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

from pxr import Sdf, Tf, Usd, UsdGeom, UsdPhysics, UsdValidation

from tailor_warp.atomic import atomic_path
from tailor_warp.errors import InputFileError, InvalidParameterError

AVATAR_PATH = "/Avatar"
LAYER_FORMAT_KEY = "tailor:layerFormat"
LAYER_FORMATS = ("usdc", "usda")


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


def export_layer(layer: Sdf.Layer, path: Path | str) -> Path:
    """Write ``layer`` to ``path`` atomically (temporary name, then rename), or raise; the suffix picks the format."""
    path = Path(path)
    with atomic_path(path) as tmp:
        if not layer.Export(str(tmp)):
            raise OSError(f"USD could not write {str(path)!r}")
    opened = Sdf.Layer.Find(str(path))
    if opened is not None:  # a layer USD holds open from this path must not keep the old content
        opened.Reload(force=True)
    return path


def save_stage(stage: Usd.Stage, path: Path | str) -> Path:
    """Write the stage's root layer to ``path`` atomically."""
    return export_layer(stage.GetRootLayer(), path)


def export_with_sublayers(stage: Usd.Stage, path: Path | str, sublayers: list[str], **metadata) -> Path:
    """Write the stage's root layer to ``path`` atomically, listing ``sublayers`` (relative to ``path``).

    They are listed on a detached copy: on the live in-memory stage USD would try (and warn) to
    open them relative to nowhere. ``metadata`` sets more layer fields (``customLayerData=...``).
    """
    layer = Sdf.Layer.CreateAnonymous(Path(path).suffix)
    layer.TransferContent(stage.GetRootLayer())
    layer.subLayerPaths = list(sublayers)
    for name, value in metadata.items():
        setattr(layer, name, value)
    return export_layer(layer, path)


def open_stage(path: Path | str, load: Usd.Stage.InitialLoadSet = Usd.Stage.LoadAll) -> Usd.Stage:
    """Open an existing stage, with a clear error when it is missing or not USD."""
    path = Path(path)
    if not path.is_file():
        raise InputFileError(f"USD file {str(path)!r} does not exist: expected an avatar.usda written by 'tailor body'")
    try:
        stage = Usd.Stage.Open(str(path), load)
    except Tf.ErrorException as exc:  # a multi-line message: keep its last line
        first = str(exc).strip().splitlines()[-1] if str(exc).strip() else type(exc).__name__
        raise InputFileError(f"USD file {str(path)!r} cannot be opened: {first}") from None
    if stage is None:
        raise InputFileError(f"USD file {str(path)!r} cannot be opened as a USD stage")
    return stage


def opened_layer(path: Path | str) -> Sdf.Layer:
    """The layer at ``path`` (the one USD holds open, else read now), or InputFileError."""
    layer = Sdf.Layer.FindOrOpen(str(path))
    if layer is None:
        raise InputFileError(f"USD file {str(path)!r} cannot be opened as a layer")
    return layer


@contextlib.contextmanager
def edited_layer(path: Path | str) -> Iterator[Sdf.Layer]:
    """The layer at ``path`` to edit; written back atomically when the block ends without error."""
    path = Path(path)
    layer = opened_layer(path)
    yield layer
    export_layer(layer, path)


def layer_format(avatar_usda: Path | str) -> str:
    """``usdc`` or ``usda``: the format the avatar's layers are written in (crate unless written with ``--usda``)."""
    layer = opened_layer(avatar_usda)
    return str(layer.customLayerData.get(LAYER_FORMAT_KEY, "usdc"))


def check_layer_format(fmt: str) -> str:
    if fmt not in LAYER_FORMATS:
        raise InvalidParameterError(f"layer format {fmt!r} is unknown: expected one of {', '.join(LAYER_FORMATS)}")
    return fmt


def layer_file(avatar_usda: Path | str, stem: str) -> str:
    """``<stem>.usdc`` (or ``.usda`` for a text avatar): a layer's file name beside the root."""
    return f"{stem}.{layer_format(avatar_usda)}"


def sublayer_named(root_path: Path | str, stem: str) -> list[str]:
    """The root's sublayer called ``stem`` (in either format) as a one-item list of its file name, or ``[]``."""
    layer = opened_layer(root_path)
    return [Path(p).name for p in list(layer.subLayerPaths) if Path(p).stem == stem][:1]


def _same_layer(a: str, b: str) -> bool:
    """Whether two layer paths name one layer written in either format (``garments/x.usda`` and ``garments/x.usdc``)."""
    return Path(a).with_suffix("") == Path(b).with_suffix("")


def add_sublayer(root_path: Path | str, layer_path: str, strongest: bool = False) -> None:
    """Add ``layer_path`` (relative to the root layer) to the root layer's ``subLayerPaths`` once.

    ``strongest`` puts it first. The same layer listed in the other format is replaced.
    """
    with edited_layer(root_path) as layer:
        paths = [p for p in layer.subLayerPaths if not _same_layer(p, layer_path)]
        paths.insert(0 if strongest else len(paths), layer_path)
        layer.subLayerPaths = paths


def add_payload(root_path: Path | str, prim_path: str, layer_path: str) -> None:
    """Bring ``prim_path`` of the layer ``layer_path`` (relative to the root) into the root as a payload.

    The root gets a typeless ``def`` at ``prim_path`` whose one payload is that prim of that layer:
    the prim's whole content stays in its own file and is read only when the prim is loaded
    (``Usd.Stage.Open(root, Usd.Stage.LoadNone)`` opens the avatar without reading it). Where the
    parent selects a variant (an avatar with several outfits), the ``def`` goes into that variant,
    so a garment written later joins the selected outfit instead of every one. An older root
    listing the layer as a sublayer loses that entry.
    """
    with edited_layer(root_path) as layer:
        layer.subLayerPaths = [p for p in layer.subLayerPaths if not _same_layer(p, layer_path)]
        spec = _spec_to_author(layer, prim_path)
        spec.specifier = Sdf.SpecifierDef
        spec.payloadList.ClearEditsAndMakeExplicit()
        spec.payloadList.explicitItems = [Sdf.Payload(layer_path, Sdf.Path(prim_path))]


def selected_spec(layer: Sdf.Layer, prim_path: str) -> Sdf.PrimSpec | None:
    """The spec of ``prim_path`` in ``layer``, through the variants the layer selects on the way.

    A prim inside a variant (a garment of one outfit, ``usd.outfit``) has its spec at a variant
    path such as ``/Avatar/Garments{outfit=winter}hoodie``; the selected variant is the one the
    composed stage shows.
    """
    spec = layer.pseudoRoot
    for name in prim_path.strip("/").split("/"):
        child = spec.nameChildren.get(name)
        if child is None:
            variant = _selected_variant(spec)
            child = variant.nameChildren.get(name) if variant is not None else None
        if child is None:
            return None
        spec = child
    return spec


def _selected_variant(spec: Sdf.PrimSpec) -> Sdf.PrimSpec | None:
    """The prim spec of the variant ``spec`` selects (the first selection that names one it holds), or None."""
    for set_name, selection in spec.variantSelections.items():
        variant_set = spec.variantSets.get(set_name)
        variant = variant_set.variants.get(selection) if variant_set is not None else None
        if variant is not None:
            return variant.primSpec
    return None


def _spec_to_author(layer: Sdf.Layer, prim_path: str) -> Sdf.PrimSpec:
    """The spec to author ``prim_path`` on: inside the variant its parent selects in ``layer``, if any; created where missing."""
    path = Sdf.Path(prim_path)
    parent = selected_spec(layer, str(path.GetParentPath()))
    if parent is None:
        return Sdf.CreatePrimInLayer(layer, prim_path)
    parent = _selected_variant(parent) or parent
    return parent.nameChildren.get(path.name) or Sdf.PrimSpec(parent, path.name, Sdf.SpecifierDef)


def payload_layer(root_path: Path | str, prim_path: str) -> Path | None:
    """The file the root's payload at ``prim_path`` reads (in the selected variants), or None when the root has none there."""
    layer = Sdf.Layer.FindOrOpen(str(root_path))
    spec = selected_spec(layer, prim_path) if layer is not None else None
    if spec is None:
        return None
    items = [p for p in spec.payloadList.GetAddedOrExplicitItems() if p.assetPath]
    return Path(root_path).parent / items[0].assetPath if items else None


def listed_layers(root_path: Path | str) -> list[Path]:
    """Every layer file the root names: its sublayers, then each prim's payloads (the garments of
    every outfit, the hair).

    Readers find layers through this (or through the composed stage), never by a hard-coded file name.
    """
    root_path = Path(root_path)
    layer = opened_layer(root_path)
    found = [root_path.parent / p for p in layer.subLayerPaths]

    def visit(spec: Sdf.PrimSpec) -> None:
        found.extend(root_path.parent / p.assetPath for p in spec.payloadList.GetAddedOrExplicitItems() if p.assetPath)
        for variant_set in spec.variantSets.values():
            for variant in variant_set.variants.values():
                visit(variant.primSpec)
        for child in spec.nameChildren:
            visit(child)

    for spec in layer.rootPrims:
        visit(spec)
    return [Path(os.path.normpath(p)) for p in found]


def set_tailor_attribute(prim: Usd.Prim, name: str, type_name: Sdf.ValueTypeName, value) -> None:
    """Author ``tailor:<name>`` on ``prim``: our own data, a custom attribute in the ``tailor`` namespace."""
    prim.CreateAttribute(f"tailor:{name}", type_name, custom=True).Set(value)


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


def update_extents_hint(root_path: Path | str) -> None:
    """Author ``extentsHint`` on ``/Avatar`` in the root layer: the composed avatar's bounds per purpose.

    USD computes it (``UsdGeom.ModelAPI.ComputeExtentsHint``, every payload loaded), so a viewer can
    frame or cull the avatar without loading its garments and hair.
    """
    stage = open_stage(root_path)
    prim = stage.GetPrimAtPath(AVATAR_PATH)
    cache = UsdGeom.BBoxCache(Usd.TimeCode.Default(), UsdGeom.Imageable.GetOrderedPurposeTokens(), useExtentsHint=False)
    hint = UsdGeom.ModelAPI(prim).ComputeExtentsHint(cache)
    with edited_layer(root_path) as layer:
        spec = layer.GetPrimAtPath(AVATAR_PATH)
        attribute = spec.attributes.get("extentsHint") or Sdf.AttributeSpec(spec, "extentsHint", Sdf.ValueTypeNames.Float3Array)
        attribute.default = hint
