"""A content-keyed cache of stage outputs: a stage reruns only when something it depends on changed.

An entry is a folder ``<cache_dir>/<stage>/<key>/`` holding whatever the stage wrote, plus
``_key.json`` recording what the key was made of. The key is the sha256 of the canonical JSON of
the stage's inputs (its part of the spec, the keys of the stages it reads from) and the package
versions, so editing one garment's spec changes that garment's key and nothing upstream of it.

Entries appear atomically: a stage computes into a temporary folder beside the entry, which is
renamed into place only when it finished. A crash mid-compute leaves no entry; two processes
computing the same key race harmlessly (the first rename wins, the other's copy is discarded).
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import importlib.metadata
import importlib.util
import json
import logging
import os
import re
import shutil
import socket
import uuid
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from tailor_warp.atomic import ensure_writable_dir, write_text_atomic
from tailor_warp.errors import InvalidParameterError

log = logging.getLogger(__name__)

# Distributions whose version changes what a stage computes.
VERSIONED_PACKAGES = ("tailor-warp", "warp-lang", "newton", "anny", "torch", "numpy", "scipy", "usd-core", "libigl")

KEY_FILE = "_key.json"
_STAGE_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")


def canonical_json(value: Any) -> str:
    """``value`` as JSON with sorted keys and no spaces: equal inputs give equal text.

    Dataclasses become dicts, tuples and sets lists, paths strings, numpy scalars numbers, and
    numpy arrays a digest of their dtype, shape and bytes (so a key never holds a whole mesh).
    """
    try:
        return json.dumps(value, sort_keys=True, separators=(",", ":"), ensure_ascii=False, allow_nan=False, default=_jsonable)
    except ValueError as exc:  # NaN or infinity
        raise InvalidParameterError(f"cache key inputs cannot hold NaN or infinity ({exc}): expected finite numbers") from None


def stage_key(key_inputs: Mapping[str, Any]) -> str:
    """The sha256 hex digest of ``canonical_json(key_inputs)``."""
    return hashlib.sha256(canonical_json(key_inputs).encode("utf-8")).hexdigest()


@functools.cache
def package_versions() -> dict[str, str]:
    """The installed version of each of :data:`VERSIONED_PACKAGES` ("absent" where not installed)."""
    versions = {}
    for name in VERSIONED_PACKAGES:
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = "absent"
    return versions


def source_digest(*modules: str) -> str:
    """sha256 over the Python sources of ``modules`` (packages include every file below them).

    Put it in a stage's key inputs so that editing the stage's code, without a version bump,
    still invalidates what that code computed. Nothing is imported to find the files.
    """
    digest = hashlib.sha256()
    for name in modules:
        spec = importlib.util.find_spec(name)
        if spec is None or spec.origin is None:
            raise InvalidParameterError(f"source_digest: module {name!r} is not importable: expected a module or package name")
        if spec.submodule_search_locations:
            files = sorted(p for root in spec.submodule_search_locations for p in Path(root).rglob("*.py"))
        else:
            files = [Path(spec.origin)]
        for path in files:
            digest.update(f"{name}:{path.name}\0".encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()


def cached_stage(
    cache_dir: Path | str,
    stage_name: str,
    key_inputs: Mapping[str, Any],
    compute: Callable[[Path], None],
    force: bool = False,
    versions: Mapping[str, str] | None = None,
) -> tuple[Path, bool]:
    """The folder holding ``stage_name``'s outputs for ``key_inputs``, and whether it was a cache hit.

    On a miss (or with ``force``) ``compute(folder)`` writes the outputs into an empty temporary
    folder, which then becomes the entry. An exception from ``compute`` propagates and leaves no
    entry. ``versions`` defaults to :func:`package_versions` and is part of the key. A forced
    recompute replaces the entry only once it has finished, so the old one serves until then.
    """
    if not _STAGE_NAME.match(stage_name):
        raise InvalidParameterError(
            f"cache stage name {stage_name!r} is invalid: expected letters, digits, '_', '-' or '.', not starting with a symbol"
        )
    recorded = {"stage": stage_name, "inputs": key_inputs, "versions": dict(versions or package_versions())}
    key = stage_key(recorded)
    stage_dir = ensure_writable_dir(Path(cache_dir) / stage_name)
    entry = stage_dir / key
    if entry.is_dir() and not force:
        log.debug("%s: cache hit %s", stage_name, key[:12])
        return entry, True

    _remove_abandoned(stage_dir)
    scratch = stage_dir / f".tmp-{socket.gethostname()}-{os.getpid()}-{key[:16]}-{uuid.uuid4().hex[:8]}"
    scratch.mkdir()
    try:
        compute(scratch)
        write_text_atomic(scratch / KEY_FILE, json.dumps(json.loads(canonical_json(recorded)), indent=2) + "\n")
        _move_into_place(scratch, entry, replace=force)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)  # gone already when it became the entry
    log.debug("%s: computed %s", stage_name, key[:12])
    return entry, False


def _move_into_place(scratch: Path, entry: Path, replace: bool) -> None:
    """Rename ``scratch`` onto ``entry``; an existing entry stays unless ``replace``.

    A rename onto a folder that exists fails, so when another process got there first its
    (equally valid) entry is kept and ours is dropped.
    """
    old = None
    if replace and entry.exists():
        old = entry.with_name(f".old-{entry.name}-{uuid.uuid4().hex[:8]}")
        try:
            entry.rename(old)
        except FileNotFoundError:  # another forced writer moved it first
            old = None
    try:
        scratch.rename(entry)
    except OSError:
        if not entry.is_dir():
            raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def _remove_abandoned(stage_dir: Path) -> None:
    """Delete temporary folders left by processes of this host that died mid-compute."""
    host = socket.gethostname()
    for path in stage_dir.glob(f".tmp-{host}-*"):
        pid = path.name[len(f".tmp-{host}-") :].split("-", 1)[0]
        if pid.isdigit() and not _process_alive(int(pid)):
            shutil.rmtree(path, ignore_errors=True)


def _process_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # alive, owned by someone else
        return True
    return True


def _jsonable(value: Any) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return dataclasses.asdict(value)
    if isinstance(value, np.ndarray):
        data = np.ascontiguousarray(value)
        return {"ndarray": hashlib.sha256(data.tobytes()).hexdigest(), "dtype": data.dtype.str, "shape": list(data.shape)}
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (set, frozenset)):
        return sorted(value, key=canonical_json)
    if isinstance(value, Path):
        return str(value)
    raise InvalidParameterError(
        f"cache key inputs hold a {type(value).__name__}, which has no stable text form: "
        "expected JSON values, dataclasses, paths or numpy arrays"
    )
