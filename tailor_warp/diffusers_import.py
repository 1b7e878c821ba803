"""``diffusers``, imported so that transformers finds Hugging Face's ``kernels`` package.

transformers imports a package named ``kernels`` when one is installed; run from a checkout of
this repository (``python -m pytest``, ``python -c``), the checkout's own ``kernels/`` folder
shadows it and the import fails. Importing the installed one first, without the checkout on the
path, puts it in ``sys.modules`` where every later import finds it. The fit's ISM guidance and the
diffusers texture backend both load diffusers through here.
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

from tailor_warp.errors import InvalidParameterError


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
