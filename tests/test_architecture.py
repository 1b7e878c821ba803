"""Stages meet only through their data (docs/ARCHITECTURE.md), checked on the source's imports.

From docs/ARCHITECTURE.md: the *stage packages* are the arrows of its diagram, each a package of
``tailor_warp`` (``parse``, ``body``, ``garments``, ``fit``, ``sim``, ``texture``, ``hair``); stages
meet in ``spec.py``, ``types.py`` and the shared modules beside them (``mesh.py``, ``sewing.py``,
``joints.py``, ``posing.py``...); ``pipeline.py`` and the *command modules* (``*_command.py`` at the
top level, or ``command.py`` in a stage) compose them; ``usd/`` only reads and writes layers from
data it is given. So:

- no module of ``tailor_warp.usd`` imports a stage package;
- no module of a stage package other than a command module imports another stage package.

Every import counts, the ones inside functions too (a lazy import is still a dependency). The
imports are read with ``ast`` from the files, not by importing them.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
STAGES = ("parse", "body", "garments", "fit", "sim", "texture", "hair")
# where each package's files live: kernels/ and usd/ sit at the checkout root (pyproject maps them)
PACKAGE_DIRS = {"tailor_warp": ROOT / "tailor_warp", "tailor_warp.kernels": ROOT / "kernels", "tailor_warp.usd": ROOT / "usd"}


def modules() -> dict[str, Path]:
    """Every module of the package, by dotted name."""
    found = {}
    for package, folder in PACKAGE_DIRS.items():
        for path in folder.rglob("*.py"):
            parts = list(path.relative_to(folder).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            found[".".join([package, *parts])] = path
    return found


def imported(name: str, path: Path) -> set[str]:
    """The dotted names of everything ``path`` (module ``name``) imports, relative imports resolved."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, base]) if base else ".".join(anchor)
            out.add(base)
            out.update(f"{base}.{alias.name}" for alias in node.names)
    return out


def stage_of(name: str) -> str | None:
    parts = name.split(".")
    return parts[1] if len(parts) > 1 and parts[0] == "tailor_warp" and parts[1] in STAGES else None


def is_command(name: str) -> bool:
    leaf = name.rpartition(".")[2]
    return leaf == "command" or leaf.endswith("_command")


def test_the_walk_sees_the_package(tmp_path: Path):
    found = modules()
    # the walk must see every stage and the folders mapped from the root, or it checks nothing
    assert {stage_of(m) for m in found} >= set(STAGES)
    assert "tailor_warp.usd.garment" in found and "tailor_warp.kernels.collision" in found
    assert "tailor_warp.garments" in imported("tailor_warp.pipeline", found["tailor_warp.pipeline"])
    # relative imports resolve against the importing module's package; lazy imports count
    probe = tmp_path / "probe.py"
    probe.write_text("from .bake import bake\nfrom .. import fit\ndef f():\n    import tailor_warp.hair.groom\n")
    assert imported("tailor_warp.texture.probe", probe) == {
        "tailor_warp.texture.bake", "tailor_warp.texture.bake.bake", "tailor_warp", "tailor_warp.fit", "tailor_warp.hair.groom",
    }


def test_usd_imports_no_stage():
    found = modules()
    bad = sorted({
        f"{name} imports tailor_warp.{stage_of(target)}"
        for name, path in found.items() if name.startswith("tailor_warp.usd")
        for target in imported(name, path) if stage_of(target)
    })
    assert not bad, "usd/ writes layers from data it is given; these reach into stages:\n" + "\n".join(bad)


def test_stages_meet_only_in_their_data():
    found = modules()
    bad = sorted({
        f"{name} imports tailor_warp.{stage_of(target)}"
        for name, path in found.items() if stage_of(name) and not is_command(name)
        for target in imported(name, path) if stage_of(target) not in (None, stage_of(name))
    })
    assert not bad, "a stage's own logic calls no other stage (pipeline.py and command modules compose them):\n" + "\n".join(bad)
