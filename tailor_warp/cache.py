"""A content-keyed cache of stage outputs: a stage reruns only when something it depends on changed.

An entry is a folder ``<cache_dir>/<stage>/<key>/`` holding whatever the stage wrote, plus
``_key.json`` recording what the key was made of. The key is the sha256 of the canonical JSON of
the stage's inputs (the spec fields it reads, the keys of the stages it reads from, the files it
reads, the digest of its code) and the package versions, so editing one garment's spec changes
that garment's key and nothing upstream of it. The keys of ``generate()``'s stages are built by
:func:`body_key`, :func:`garment_key`, :func:`fit_key`, :func:`settle_key` and
:func:`simcheck_key`, next to the rule for what each covers.

Errors here are programming errors (a key input with no stable text, a stage name that is not a
folder name, a module that does not exist): they raise plain exceptions, never ``TailorError``,
because no user input reaches them unchecked.

Entries appear atomically: a stage computes into a temporary folder beside the entry, which is
renamed into place only when it finished. A crash mid-compute leaves no entry; two processes
computing the same key race harmlessly (the first rename wins, the other's copy is discarded).
"""

from __future__ import annotations

import ast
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
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from tailor_warp.atomic import ensure_writable_dir, write_text_atomic
from tailor_warp.spec import BodySpec, GarmentSpec

log = logging.getLogger(__name__)

# Distributions whose version changes what a stage computes.
VERSIONED_PACKAGES = ("tailor-warp", "warp-lang", "newton", "anny", "torch", "numpy", "scipy", "usd-core", "libigl")

KEY_FILE = "_key.json"
_STAGE_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
_DOTTED = re.compile(r"[A-Za-z_]\w*(?:\.[A-Za-z_]\w*)+")


def canonical_json(value: Any) -> str:
    """``value`` as JSON with sorted keys and no spaces: equal inputs give equal text.

    Dataclasses become dicts, tuples and sets lists, paths strings, numpy scalars numbers, and
    numpy arrays a digest of their dtype, shape and bytes (so a key never holds a whole mesh).
    """
    try:
        return json.dumps(value, sort_keys=True, separators=(",", ":"), ensure_ascii=False, allow_nan=False, default=_jsonable)
    except ValueError as exc:  # NaN or infinity
        raise ValueError(f"cache key inputs cannot hold NaN or infinity ({exc}): expected finite numbers") from None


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
    """sha256 over the files of ``modules`` and of every module of their package that they import.

    Put it in a stage's key inputs so that editing the stage's code, or the code it calls, without
    a version bump still invalidates what that code computed. See :func:`source_files`.
    """
    return files_digest(source_files(*modules))


def source_files(*modules: str) -> list[Path]:
    """The files whose content a stage's code digest covers, sorted.

    ``modules`` and every module of their top-level packages that they import, directly or
    through others, anywhere in the file (inside functions too: stages import heavy modules
    lazily) or name in a string (lazy exports, ``importlib.import_module``, package resources),
    with the ``__init__.py`` of each package on the way. A package also brings its data
    files (prompt texts, the template manifest), those below it that are in no subpackage.
    Nothing is imported but the top-level packages, to find them.
    """
    roots = {name.split(".")[0] for name in modules}
    todo, seen, files = list(modules), set(), set()
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        located = _locate(name)
        if located is None:
            if name in modules:
                raise ModuleNotFoundError(f"source_digest: module {name!r} is not importable")
            continue  # an attribute, as in "from tailor_warp.fit import FitSettings"
        path, is_package = located
        files.add(path)
        parts = name.split(".")
        if is_package:
            files |= set(_data_files(path.parent))
        todo += [".".join(parts[:k]) for k in range(1, len(parts))]
        todo += [n for n in _imports(path, parts if is_package else parts[:-1]) if n.split(".")[0] in roots]
    return sorted(files)


def files_digest(paths: Iterable[Path | str]) -> str:
    """sha256 over the names and bytes of ``paths``, folders meaning every file below them.

    Caches and hidden entries (``__pycache__``, ``.git``, ``*.pyc``) are left out: they are not
    content. A path that does not exist raises ``FileNotFoundError``.
    """
    digest = hashlib.sha256()
    for path in map(Path, paths):
        if not path.exists():
            raise FileNotFoundError(f"files_digest: {str(path)!r} does not exist")
        for file in _content_files(path):
            digest.update(f"{file.relative_to(path.parent)}\0{file.stat().st_size}\0".encode())
            digest.update(file.read_bytes())
    return digest.hexdigest()


# --- the keys of generate()'s stages -------------------------------------------------------------


def body_key(body: BodySpec) -> dict[str, Any]:
    """The body stage reads every body field but the prompt text, and the body package's code."""
    return {"body": {k: v for k, v in dataclasses.asdict(body).items() if k != "prompt"},
            "code": source_digest("tailor_warp.body")}


def garment_key(garment: GarmentSpec, design: Mapping[str, Any], libraries: Sequence[Path | str], body: Mapping[str, Any],
                device: str) -> dict[str, Any]:
    """A garment is built from its template (built-in templates and user libraries, by content,
    in their shadowing order), its design parameters and material, on the body, on ``device``.
    Colours, pattern and texture words are not read: changing them reuses the garment."""
    return {"template": garment.template, "design": dict(design), "material": garment.material,
            "libraries": [files_digest([library]) for library in libraries], "body": dict(body), "device": device,
            "code": source_digest("tailor_warp.garments", "tailor_warp.templates")}


def fit_key(garment: GarmentSpec, garment_key: Mapping[str, Any], guidance: str, model_dir: str | None,
            settings: Any) -> dict[str, Any]:
    """The fit reads the built garment, the spec's fit targets and symmetry, its settings (device,
    seed, sizes) and the fit code with its kernels; with ISM guidance also the garment's geometry
    text and the model."""
    read: dict[str, Any] = {"fit": garment.fit, "symmetric_geometry": garment.symmetric_geometry}
    code = ["tailor_warp.fit"]
    if guidance == "ism":
        read["text"] = garment.geometry_description or garment.description
        code.append("tailor_warp.fit.ism")
    return {"garment": dict(garment_key), "spec": read, "guidance": guidance, "model": model_dir, "settings": settings,
            "code": source_digest(*code)}


def settle_key(garments: Sequence[GarmentSpec], fit_keys: Sequence[Mapping[str, Any]], device: str) -> dict[str, Any]:
    """Settling hangs the fitted garments, layered, in their materials under gravity on ``device``,
    with the settle, layering and simulation code and their kernels."""
    return {"fits": [dict(k) for k in fit_keys], "materials": [g.material for g in garments], "device": device,
            "code": source_digest("tailor_warp.sim.settle", "tailor_warp.layering")}


def simcheck_key(fabrics: Sequence[str], fit_keys: Sequence[Mapping[str, Any]], frames: int | None, device: str,
                 settled: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Simcheck drapes the fitted garments, layered (and settled: ``settled`` is the settle key,
    None without that stage), in ``fabrics`` (each garment's as the texture stage settled it from
    the spec's material and fabric words) for ``frames`` frames on ``device``, with the layering
    and simulation code and their kernels."""
    return {"fits": [dict(k) for k in fit_keys], "settled": None if settled is None else dict(settled),
            "fabrics": list(fabrics), "frames": frames, "device": device,
            "code": source_digest("tailor_warp.sim", "tailor_warp.layering")}


def _recorded(stage_name: str, key_inputs: Mapping[str, Any], versions: Mapping[str, str] | None) -> dict[str, Any]:
    """What an entry's key is the digest of (and what its ``_key.json`` records)."""
    return {"stage": stage_name, "inputs": key_inputs, "versions": dict(versions or package_versions())}


def is_cached(cache_dir: Path | str, stage_name: str, key_inputs: Mapping[str, Any],
              versions: Mapping[str, str] | None = None) -> bool:
    """Whether :func:`cached_stage` would serve ``stage_name``'s entry for ``key_inputs`` without computing it."""
    return (Path(cache_dir) / stage_name / stage_key(_recorded(stage_name, key_inputs, versions))).is_dir()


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
        raise ValueError(
            f"cache stage name {stage_name!r} is invalid: expected letters, digits, '_', '-' or '.', not starting with a symbol"
        )
    recorded = _recorded(stage_name, key_inputs, versions)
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
    raise TypeError(
        f"cache key inputs hold a {type(value).__name__}, which has no stable text form: "
        "expected JSON values, dataclasses, paths or numpy arrays"
    )


def _locate(name: str) -> tuple[Path, bool] | None:
    """The file of module ``name`` and whether it is a package, or None where there is none.

    The top-level package's subpackages are found by ``find_spec`` (which honours an installed
    package-dir mapping and imports only the top-level package); deeper names in the folders.
    """
    parts = name.split(".")
    top = importlib.util.find_spec(parts[0])
    if top is None or top.origin is None:
        return None
    if len(parts) == 1:
        return Path(top.origin), top.submodule_search_locations is not None
    if top.submodule_search_locations is None:
        return None
    spec = importlib.util.find_spec(".".join(parts[:2]))
    if spec is None or spec.origin is None:
        return None
    path, is_package = Path(spec.origin), spec.submodule_search_locations is not None
    for part in parts[2:]:
        if not is_package:
            return None
        if (path.parent / part / "__init__.py").is_file():
            path = path.parent / part / "__init__.py"
        elif (path.parent / f"{part}.py").is_file():
            path, is_package = path.parent / f"{part}.py", False
        else:
            return None
    return path, is_package


def _imports(path: Path, package: list[str]) -> tuple[str, ...]:
    """The absolute names ``path`` (in ``package``) imports; ``from a import b`` gives ``a`` and ``a.b``."""
    stat = path.stat()
    return _parsed_imports(str(path), stat.st_mtime_ns, stat.st_size, tuple(package))


@functools.lru_cache(maxsize=4096)
def _parsed_imports(path: str, mtime_ns: int, size: int, package: tuple[str, ...]) -> tuple[str, ...]:
    """:func:`_imports` of one version of a file (its modification time and size are the key)."""
    names = []
    for node in ast.walk(ast.parse(Path(path).read_bytes(), filename=path)):
        if isinstance(node, ast.Import):
            names += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:  # relative: one level is the package itself
                base = ".".join([*package[:len(package) - node.level + 1], *([base] if base else [])])
            names += [base, *(f"{base}.{alias.name}" for alias in node.names)]
        elif isinstance(node, ast.Constant) and isinstance(node.value, str) and _DOTTED.fullmatch(node.value):
            names.append(node.value)  # lazy exports and resources name modules as text
    return tuple(names)


def _data_files(folder: Path) -> list[Path]:
    """The files below ``folder`` that are not Python and not in a subpackage."""
    return [p for p in _content_files(folder) if p.suffix != ".py"
            and not any((parent / "__init__.py").is_file() for parent in p.parents if folder in parent.parents)]


def _content_files(path: Path) -> list[Path]:
    if path.is_file():
        return [path]
    return sorted(p for p in path.rglob("*") if p.is_file() and p.suffix != ".pyc"
                  and not any(part.startswith(".") or part == "__pycache__" for part in p.relative_to(path).parts))
