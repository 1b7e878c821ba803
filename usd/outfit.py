"""The ``outfit`` variant set: several outfits for one body in one avatar.

An avatar starts with one outfit: its garments are payload prims under ``/Avatar/Garments`` in
the root layer, their layers under ``garments/`` and their drape in ``drape.usdc``. Another outfit
for the same body keeps the same layout one folder down, in ``outfits/<name>/`` (``garments/``,
``drape.usdc``), and the root's ``/Avatar/Garments`` gets the variant set ``outfit``: one variant
per outfit, holding that outfit's payload prims. The first outfit becomes the variant named by the
root's ``tailor:outfit`` (``default`` unless it was generated under another name) and stays
selected, so a shot that referenced the avatar before still sees the same garments; a shot picks
another with ``variants = {string outfit = "<name>"}`` on its reference. The body, the skeleton
and the hair are shared by every outfit.
"""

from __future__ import annotations

import contextlib
import os
import re
from collections.abc import Iterator
from pathlib import Path

from pxr import Sdf, Usd, UsdUtils

from tailor_warp.errors import InputFileError, InvalidParameterError
from tailor_warp.usd.garment import GARMENTS_PATH
from tailor_warp.usd.stage import edited_layer, export_layer, opened_layer

OUTFIT_VARIANT_SET = "outfit"
OUTFIT_KEY = "tailor:outfit"  # the root's customLayerData: the name of the avatar's first outfit
DEFAULT_OUTFIT = "default"
OUTFITS_DIR = "outfits"
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")  # a USD identifier: a variant name and a folder name on every system


def check_outfit_name(name: str) -> str:
    if not _NAME.fullmatch(name or ""):
        raise InvalidParameterError(f"outfit name {name!r} is invalid: expected letters, digits and underscores, "
                                    "not starting with a digit (for example 'winter' or 'look_2')")
    return name


def first_outfit(avatar_usda: Path | str) -> str:
    """The name of the avatar's first outfit (the one whose files are ``garments/`` and ``drape.usdc``)."""
    return _first_outfit_of(opened_layer(avatar_usda))


def _first_outfit_of(root: Sdf.Layer) -> str:
    return str(root.customLayerData.get(OUTFIT_KEY, DEFAULT_OUTFIT))


def name_first_outfit(avatar_usda: Path | str, name: str) -> None:
    """Record ``name`` as the avatar's first outfit in its root layer."""
    check_outfit_name(name)
    with edited_layer(avatar_usda) as layer:
        layer.customLayerData = {**layer.customLayerData, OUTFIT_KEY: name}


def check_new_outfit(avatar_usda: Path | str, name: str) -> str:
    """``name`` if it can be added to the avatar as another outfit (any but its first)."""
    check_outfit_name(name)
    if name == first_outfit(avatar_usda):
        raise InvalidParameterError(f"outfit {name!r} is the avatar's first outfit: regenerate it with 'tailor generate' "
                                    "without --outfit, or give the new outfit another name")
    return name


def outfit_names(avatar_usda: Path | str) -> list[str]:
    """The avatar's outfits, the first one first."""
    layer = opened_layer(avatar_usda)  # held: a spec lives only as long as its layer
    spec = layer.GetPrimAtPath(GARMENTS_PATH)
    variants = spec.variantSets.get(OUTFIT_VARIANT_SET) if spec is not None else None
    first = first_outfit(avatar_usda)
    if variants is None:
        return [first]
    return [first, *sorted(v.name for v in variants.variantList if v.name != first)]


def outfit_folder(name: str) -> str:
    """Where another outfit ``name``'s files live, relative to the root."""
    return f"{OUTFITS_DIR}/{check_outfit_name(name)}"


def outfit_dir(avatar_usda: Path | str, name: str) -> Path:
    """The folder of outfit ``name``'s files (garments/, previews/, report.json): beside the root for the first outfit."""
    root = Path(avatar_usda).parent
    return root if name == first_outfit(avatar_usda) else root / outfit_folder(name)


def add_outfit_variant(avatar_usda: Path | str, name: str, payloads: dict[str, str]) -> None:
    """Make ``payloads`` (garment prim name -> its layer, relative to the root) the variant ``name`` of ``outfit``.

    The first time, the garments the root holds move into the variant of the first outfit, which
    stays selected; a variant ``name`` that exists is replaced whole.
    """
    check_new_outfit(avatar_usda, name)
    first = first_outfit(avatar_usda)
    with edited_layer(avatar_usda) as layer:
        garments = layer.GetPrimAtPath(GARMENTS_PATH)
        if garments is None:
            raise InputFileError(f"avatar {str(avatar_usda)!r} has no {GARMENTS_PATH} scope: expected a root written by 'tailor body'")
        variants = garments.variantSets.get(OUTFIT_VARIANT_SET)
        if variants is None:
            variants = Sdf.VariantSetSpec(garments, OUTFIT_VARIANT_SET)
            garments.variantSetNameList.prependedItems = [OUTFIT_VARIANT_SET]
            first_variant = Sdf.VariantSpec(variants, first)  # held: its prim spec lives as long as it
            _move_children(layer, garments, first_variant.primSpec)
            garments.variantSelections[OUTFIT_VARIANT_SET] = first
        old = variants.variants.get(name)
        if old is not None:
            variants.RemoveVariant(old)
        variant = Sdf.VariantSpec(variants, name)
        for prim_name, layer_path in payloads.items():
            child = Sdf.PrimSpec(variant.primSpec, prim_name, Sdf.SpecifierDef)
            child.payloadList.ClearEditsAndMakeExplicit()
            child.payloadList.explicitItems = [Sdf.Payload(layer_path, Sdf.Path(f"{GARMENTS_PATH}/{prim_name}"))]


def garment_payloads(avatar_usda: Path | str) -> dict[str, str]:
    """Each garment prim name of a one-outfit root -> the layer its payload reads (relative to the root)."""
    layer = opened_layer(avatar_usda)  # held: a spec lives only as long as its layer
    spec = layer.GetPrimAtPath(GARMENTS_PATH)
    return {child.name: item.assetPath for child in (spec.nameChildren if spec is not None else [])
            for item in child.payloadList.GetAddedOrExplicitItems()[:1]}


def widen_time_range(avatar_usda: Path | str, drape_layer: Path | str) -> None:
    """Widen the root's time range to hold the drape of ``drape_layer`` (a stage takes it from its root only)."""
    drape = opened_layer(drape_layer)
    with edited_layer(avatar_usda) as layer:
        if layer.HasStartTimeCode():
            layer.startTimeCode = min(layer.startTimeCode, drape.startTimeCode)
            layer.endTimeCode = max(layer.endTimeCode, drape.endTimeCode)
        else:
            layer.startTimeCode, layer.endTimeCode = drape.startTimeCode, drape.endTimeCode
        layer.timeCodesPerSecond = layer.framesPerSecond = drape.timeCodesPerSecond


@contextlib.contextmanager
def root_kept_on_failure(avatar_usda: Path | str) -> Iterator[None]:
    """Run the block; if it raises, write the root layer back as it was before it (atomically)."""
    before = Sdf.Layer.CreateAnonymous(".usda")
    before.TransferContent(opened_layer(avatar_usda))
    try:
        yield
    except BaseException:
        export_layer(before, avatar_usda)
        raise


def _move_children(layer: Sdf.Layer, source: Sdf.PrimSpec, target: Sdf.PrimSpec) -> None:
    for child in list(source.nameChildren):
        if not Sdf.CopySpec(layer, child.path, layer, target.path.AppendChild(child.name)):
            raise RuntimeError(f"USD could not copy {child.path} into the outfit variant")
        del source.nameChildren[child.name]


def select_outfit(stage: Usd.Stage, name: str) -> None:
    """Select outfit ``name`` in the stage's session layer (no file changes); an unknown name is bad input.

    An avatar with one outfit has no variant set: its first outfit's name is the one accepted.
    """
    prim = stage.GetPrimAtPath(GARMENTS_PATH)
    variants = prim.GetVariantSet(OUTFIT_VARIANT_SET) if prim and prim.HasVariantSets() else None
    names = variants.GetVariantNames() if variants else [_first_outfit_of(stage.GetRootLayer())]
    if name not in names:
        raise InvalidParameterError(f"outfit {name!r} is not in this avatar: expected one of {', '.join(names)}")
    if variants:
        with Usd.EditContext(stage, stage.GetSessionLayer()):
            variants.SetVariantSelection(name)


def repoint_moved_layer(layer_path: Path, old_root: Path, new_root: Path, shared_root: Path) -> None:
    """Rewrite the asset paths of a layer moved from ``old_root / rel`` to ``new_root / rel``.

    A path to a file that moved too (it exists under ``new_root``: the outfit's textures, its
    drape) keeps its relative form; a path to anything else of ``old_root`` (the body layer the
    garment layers sublayer) points at the same file under ``shared_root``, the avatar's own.
    """
    old_dir = old_root / layer_path.relative_to(new_root).parent

    def repoint(asset: str) -> str:
        if not asset or not asset.startswith("."):
            return asset
        rel = Path(os.path.normpath(old_dir / asset)).relative_to(old_root)
        target = new_root / rel if (new_root / rel).exists() else shared_root / rel
        moved = os.path.relpath(target, layer_path.parent)
        return moved if moved.startswith("..") else f"./{moved}"

    with edited_layer(layer_path) as layer:
        UsdUtils.ModifyAssetPaths(layer, repoint)


__all__ = [
    "DEFAULT_OUTFIT",
    "OUTFITS_DIR",
    "OUTFIT_KEY",
    "OUTFIT_VARIANT_SET",
    "add_outfit_variant",
    "check_new_outfit",
    "check_outfit_name",
    "first_outfit",
    "garment_payloads",
    "name_first_outfit",
    "outfit_dir",
    "outfit_folder",
    "outfit_names",
    "repoint_moved_layer",
    "root_kept_on_failure",
    "select_outfit",
    "widen_time_range",
]
