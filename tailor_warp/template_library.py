"""The template library: the built-in manifest and users' own library folders.

A library is a folder with a ``manifest.json``::

    {"version": 1, "templates": [{"name", "category", "description", "symmetric", ...}]}

Built-in entries name a pattern ``family`` (see :mod:`tailor_warp.garments.designs`) and the
``design`` parameter defaults. Entries of a user library made by ``tailor templates import`` have
``"family": "imported"``, a ``mesh`` file (``.npz`` arrays in meters, in the frame of the body
given by ``body``, a BodySpec as JSON) beside the manifest.

This module is the one reader of manifests, with one rule for what an entry leaves out and for
names given twice: ``symmetric`` defaults to true (as ``GarmentSpec.symmetric_geometry`` does),
``description`` to empty, ``fabric`` to cotton, ``family`` to imported; a user library's template
replaces a built-in of the same name (so a user can refine one without touching code), while one
name twice in a manifest, or in two user libraries, is an error: which one was meant is unknown.
"""

from __future__ import annotations

import importlib.resources
import json
import logging
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tailor_warp.atomic import ensure_writable_dir, write_json_atomic
from tailor_warp.errors import InputFileError, InvalidParameterError, unknown_name_error
from tailor_warp.spec import GARMENT_CATEGORIES

log = logging.getLogger(__name__)

TEMPLATE_MANIFEST = "manifest.json"
TEMPLATE_MANIFEST_VERSION = 1


@dataclass
class TemplateInfo:
    """One library entry; ``folder`` is the library it came from (files are relative to it)."""

    name: str
    category: str
    description: str
    symmetric: bool
    family: str
    folder: Path
    design: dict[str, Any] = field(default_factory=dict)
    fabric: str = "cotton"
    mesh: str | None = None
    body: dict[str, Any] | None = None

    def cut_words(self, fit: dict[str, Any]) -> dict[str, Any]:
        """The words of a garment spec's ``fit`` that are this template's design parameters: the
        pattern is cut to them (a "midi" skirt is drawn midi), and the fit only corrects the rest."""
        return {k: v for k, v in fit.items() if k in self.design}

    def to_dict(self) -> dict[str, Any]:
        out = {"name": self.name, "category": self.category, "description": self.description,
               "symmetric": self.symmetric, "family": self.family, "fabric": self.fabric, "design": self.design}
        if self.mesh is not None:
            out["mesh"] = self.mesh
            out["body"] = self.body
        return out


def builtin_dir() -> Path:
    """``templates/`` (installed as the package ``tailor_warp.templates``)."""
    return Path(str(importlib.resources.files("tailor_warp.templates")))


def read_manifest(folder: Path | str) -> list[TemplateInfo]:
    """The entries of the library ``folder``; a clear error for a missing or malformed manifest."""
    folder = Path(folder)
    path = folder / TEMPLATE_MANIFEST
    if not path.is_file():
        raise InputFileError(f"template library {str(folder)!r} has no {TEMPLATE_MANIFEST}: expected a folder made by 'tailor templates import'")
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise InputFileError(f"template manifest {str(path)!r} cannot be read as JSON: {exc}") from None
    if not isinstance(data, dict) or data.get("version") != TEMPLATE_MANIFEST_VERSION or not isinstance(data.get("templates"), list):
        raise InputFileError(f"template manifest {str(path)!r} is malformed: expected {{\"version\": 1, \"templates\": [...]}}")
    out = []
    for entry in data["templates"]:
        try:
            info = TemplateInfo(
                name=str(entry["name"]), category=str(entry["category"]), description=str(entry.get("description", "")),
                symmetric=bool(entry.get("symmetric", True)), family=str(entry.get("family", "imported")), folder=folder,
                design=dict(entry.get("design", {})), fabric=str(entry.get("fabric", "cotton")),
                mesh=entry.get("mesh"), body=entry.get("body"),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise InputFileError(f"template manifest {str(path)!r} has a malformed entry {entry!r}: {exc}") from None
        if not info.name:
            raise InputFileError(f"template manifest {str(path)!r} has an entry without a name: expected a non-empty string")
        if info.category not in GARMENT_CATEGORIES:
            raise InputFileError(f"template {info.name!r} in {str(path)!r} has category {info.category!r}: expected one of {GARMENT_CATEGORIES}")
        if any(o.name == info.name for o in out):
            raise InputFileError(f"template manifest {str(path)!r} names {info.name!r} twice: expected unique names")
        out.append(info)
    return out


def list_templates(library_dirs: tuple[Path | str, ...] | list[Path | str] = ()) -> list[TemplateInfo]:
    """Built-in templates, then each user library's; a user template replaces a built-in of its
    name, and two user libraries naming the same template is an error."""
    builtin = builtin_dir()
    by_name = {info.name: info for info in read_manifest(builtin)}
    for folder in map(Path, library_dirs):
        for info in read_manifest(folder):
            earlier = by_name.get(info.name)
            if earlier is not None and earlier.folder != builtin:
                raise InvalidParameterError(f"template {info.name!r} is defined by both {str(earlier.folder)!r} and "
                                            f"{str(folder)!r}: expected unique names across user libraries")
            if earlier is not None:
                log.info("template %r from %s replaces the built-in one", info.name, folder)
            by_name[info.name] = info
    return list(by_name.values())


def find_template(name: str, library_dirs=()) -> TemplateInfo:
    """The library entry called ``name``."""
    templates = {t.name: t for t in list_templates(library_dirs)}
    if name not in templates:
        raise unknown_name_error("garment template", name, templates)
    return templates[name]


def add_to_library(folder: Path | str, info: TemplateInfo) -> Path:
    """Add (or replace) ``info`` in the library ``folder``'s manifest, creating it; returns the manifest."""
    if not info.name:
        raise InvalidParameterError("template name is empty: expected a name such as 'my_jacket'")
    folder = ensure_writable_dir(Path(folder))
    entries = read_manifest(folder) if (folder / TEMPLATE_MANIFEST).is_file() else []
    if any(e.name == info.name for e in entries):
        log.warning("replacing template %r in %s", info.name, folder)
    entries = [e for e in entries if e.name != info.name] + [info]
    return write_json_atomic(folder / TEMPLATE_MANIFEST, {"version": TEMPLATE_MANIFEST_VERSION, "templates": [e.to_dict() for e in entries]})
