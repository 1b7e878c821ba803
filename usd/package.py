"""One ``.usdz`` of an avatar: the root, every layer it names (payloads and variant references
included) and every texture, packaged by USD's own ``UsdUtils.CreateNewUsdzPackage``.

The package keeps the avatar's composition (payloads, the ``drape`` variants) rather than
flattening it: USD resolves the layers inside the archive, so the usdz opens, loads lazily and
switches variants as the folder does. It is written beside its target and renamed into place,
and it counts as written only when USD's validators (``UsdzPackageValidator`` among them) report
no error on it.
"""

from __future__ import annotations

from pathlib import Path

from pxr import Sdf, UsdUtils

from tailor_warp.atomic import atomic_path
from tailor_warp.errors import CheckFailedError, OutputPathError
from tailor_warp.usd.stage import open_stage, validation_errors


def write_usdz(avatar_usda: Path | str, out: Path | str) -> Path:
    """Package the avatar at ``avatar_usda`` into ``out`` (a ``.usdz`` path); returns ``out``.

    Raises ``CheckFailedError`` naming every validation error when the package fails USD's
    validation (the previous file at ``out``, if any, stays).
    """
    out = Path(out)
    if out.suffix != ".usdz":
        raise OutputPathError(f"output {str(out)!r} is not a .usdz file: expected a path such as out/avatar.usdz")
    open_stage(avatar_usda)  # a clear error for a missing or broken avatar, before packaging
    with atomic_path(out) as tmp:
        if not UsdUtils.CreateNewUsdzPackage(Sdf.AssetPath(str(Path(avatar_usda).resolve())), str(tmp)):
            raise OSError(f"USD could not package {str(avatar_usda)!r} into {str(out)!r}")
        errors = validation_errors(tmp)
        if errors:
            raise CheckFailedError(f"the package of {str(avatar_usda)!r} fails USD validation: {'; '.join(errors)}")
    return out


__all__ = ["write_usdz"]
