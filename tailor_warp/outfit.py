"""``generate_outfit()``: another outfit for the body of an existing avatar, added as a variant.

The prompt's garments are generated on the avatar's own body (read from its body layer; the
prompt's body words are ignored, with a warning) by :func:`tailor_warp.pipeline.generate` into a
scratch avatar beside the target. The outfit's files (garment layers, textures, drape, previews,
report.json) then move into ``outfits/<name>/`` of the avatar, their paths to the body repointed
at the avatar's own body layer, and the root layer gets the variant (``tailor_warp.usd.outfit``).
Nothing of the avatar changes until the outfit is complete: a failure leaves it as it was, and a
second run with the same name replaces that outfit whole.
"""

from __future__ import annotations

import dataclasses
import logging
import os
import shutil
import uuid
from pathlib import Path
from typing import Any

from tailor_warp.atomic import write_json_atomic
from tailor_warp.pipeline import GenerateSettings, generate
from tailor_warp.spec import AvatarSpec

log = logging.getLogger(__name__)

MOVED = ("garments", "previews")  # with the drape layer and report.json: what an outfit owns of an avatar folder


def generate_outfit(prompt: str | AvatarSpec, avatar_dir: Path | str, name: str, seed: int = 0,
                    settings: GenerateSettings | None = None, **overrides: Any) -> dict[str, Any]:
    """Add the prompt's garments to the avatar in ``avatar_dir`` as outfit ``name``; returns the outfit's summary.

    Where ``avatar_dir`` holds no ``avatar.usda`` yet, this is :func:`generate` with the first outfit called ``name``.
    """
    from tailor_warp.body import read_body
    from tailor_warp.usd.avatar import avatar_file
    from tailor_warp.usd.outfit import check_new_outfit, check_outfit_name, name_first_outfit
    from tailor_warp.usd.stage import layer_format

    check_outfit_name(name)
    avatar_dir = Path(avatar_dir)
    root = avatar_file(avatar_dir)
    settings = dataclasses.replace(settings or GenerateSettings(), **overrides)
    if not root.is_file():
        summary = generate(prompt, avatar_dir, seed, settings)
        name_first_outfit(root, name)
        return {**summary, "outfit": name}
    check_new_outfit(root, name)  # before the minutes of generating it
    body = read_body(root)
    spec = _dressing(prompt, body.spec, seed, settings)
    settings = dataclasses.replace(settings, layer_format=layer_format(root))
    scratch = avatar_dir.parent / f".{avatar_dir.name}.outfit-{os.getpid()}-{uuid.uuid4().hex[:8]}"
    try:
        summary = generate(spec, scratch / "avatar", seed, settings)
        summary = {**summary, "avatar": str(root), "outfit": name}
        _add_outfit(scratch / "avatar", avatar_dir, name, summary)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    return summary


def _dressing(prompt: str | AvatarSpec, body_spec, seed: int, settings: GenerateSettings) -> AvatarSpec:
    """The prompt's spec on the avatar's body."""
    if isinstance(prompt, AvatarSpec):
        spec = prompt
    else:
        from tailor_warp.parse import parse_prompt

        result = parse_prompt(prompt, settings.parse_backend, libraries=settings.libraries)
        spec = result.spec
        for warning in result.warnings:
            log.warning("parse: %s", warning)
    if spec.body != body_spec:
        log.warning("outfit: dressing the avatar's own body; the body the prompt describes is not used")
    return dataclasses.replace(spec, body=body_spec, seed=seed)


def _add_outfit(made: Path, avatar_dir: Path, name: str, summary: dict[str, Any]) -> None:
    """Move the outfit of the scratch avatar ``made`` into ``avatar_dir`` as ``name`` and add its variant.

    The outfit is staged beside its final folder (so relative paths are already the final ones),
    swapped in, and the root edited; if any step fails, the folder and the root are put back.
    """
    from tailor_warp.usd.avatar import AVATAR_FILE
    from tailor_warp.usd.drape import DRAPE_STEM
    from tailor_warp.usd.outfit import (
        add_outfit_variant,
        garment_payloads,
        outfit_folder,
        repoint_moved_layer,
        root_kept_on_failure,
        widen_time_range,
    )
    from tailor_warp.usd.stage import update_extents_hint, validation_errors

    root = avatar_dir / AVATAR_FILE
    target = avatar_dir / outfit_folder(name)
    staged = target.with_name(f".{name}.tmp-{uuid.uuid4().hex[:8]}")
    staged.mkdir(parents=True)
    drapes = [p.name for p in made.glob(f"{DRAPE_STEM}.usd?")]
    for item in [*MOVED, *drapes]:
        if (made / item).exists():
            shutil.move(made / item, staged / item)
    for layer in [*(staged / d for d in drapes), *(staged / "garments").glob("*.usd?")]:
        repoint_moved_layer(layer, made, staged, avatar_dir)
    write_json_atomic(staged / "report.json", summary)
    payloads = {prim: f"./{os.path.normpath(Path(outfit_folder(name)) / path)}"
                for prim, path in garment_payloads(made / AVATAR_FILE).items()}
    aside = target.with_name(f".{name}.old-{uuid.uuid4().hex[:8]}") if target.exists() else None
    if aside is not None:
        target.rename(aside)
    staged.rename(target)
    try:
        with root_kept_on_failure(root):
            add_outfit_variant(root, name, payloads)
            if drapes:
                widen_time_range(root, target / drapes[0])
            update_extents_hint(root)
            errors = validation_errors(_with_outfit(root, name))
            if errors:  # our own writers broke the contract: a bug, not bad input
                raise RuntimeError(f"outfit {name!r} of {str(root)!r} fails USD validation: {errors}")
    except BaseException:
        shutil.rmtree(target, ignore_errors=True)
        if aside is not None:
            aside.rename(target)
        raise
    if aside is not None:
        shutil.rmtree(aside, ignore_errors=True)


def _with_outfit(root: Path, name: str):
    """The avatar's stage with outfit ``name`` selected (in the session layer)."""
    from tailor_warp.usd.outfit import select_outfit
    from tailor_warp.usd.stage import open_stage

    stage = open_stage(root)
    select_outfit(stage, name)
    return stage
