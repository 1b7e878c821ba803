"""``diffusers``, imported so that transformers finds Hugging Face's ``kernels`` package.

transformers imports a package named ``kernels`` when one is installed; run from a checkout of
this repository (``python -m pytest``, ``python -c``), the checkout's own ``kernels/`` folder
shadows it and the import fails. Importing the installed one first, without the checkout on the
path, puts it in ``sys.modules`` where every later import finds it. The fit's ISM guidance and the
diffusers texture backend both load diffusers through here, and both know a local model folder
by the ``model_index.json`` that ``save_pretrained`` writes (:func:`model_index`).
"""

from __future__ import annotations

import importlib
import json
import sys
from pathlib import Path

from tailor_warp.errors import InputFileError, InvalidParameterError


def import_diffusers(feature: str):
    """The ``diffusers`` module; ``feature`` names what needs it in the error when it is not installed."""
    if "kernels" not in sys.modules:
        checkout = Path(__file__).resolve().parents[1]
        saved = list(sys.path)
        sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != checkout]
        try:
            importlib.import_module("kernels")
        except ImportError:
            pass  # not installed: transformers will not look for it either
        finally:
            sys.path[:] = saved
    try:
        return importlib.import_module("diffusers")
    except ImportError:
        raise InvalidParameterError(f"{feature} needs diffusers and transformers: pip install 'tailor-warp[diffusion]'") from None


def model_index(model_dir: Path, role: str, expected: str) -> dict:
    """The parsed ``model_index.json`` of the local diffusers folder ``model_dir``.

    That file is what marks a folder written by ``save_pretrained`` (we never download); without it
    the error names the folder's ``role`` and the ``expected`` kind of diffusers folder.
    """
    index_path = model_dir / "model_index.json"
    if not index_path.is_file():
        raise InputFileError(f"{role} {str(model_dir)!r} has no model_index.json: expected a local diffusers {expected}")
    return json.loads(index_path.read_text())
