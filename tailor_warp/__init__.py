"""tailor-warp: text to CG-ready 3D avatars as layered USD.

The package is organised by stage (body, garments, fit, sim, parse); stages meet only in the
data types of :mod:`tailor_warp.spec` and the USD layers of :mod:`tailor_warp.usd`.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("tailor-warp")
except PackageNotFoundError:  # imported from a source tree that was never installed
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
