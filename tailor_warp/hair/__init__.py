"""Hair stage: strand grooms grown on the body's scalp and face, clear of body and garments.

- ``grow_hair(spec, body, garments, density, seed, device) -> Hair``: guides and children on the
  scalp, eyebrows and facial hair, as plain arrays (``Groom.points`` is strands x points x 3).
- ``STYLES``, ``CURLS``, ``LENGTHS_M``, ``FACIAL``, ``DENSITIES``: the one parameter table
  (``tailor_warp.hair.styles``, with where each number comes from).
- ``write_hair_layer(avatar_usda, hair, body)`` / ``read_hair(avatar_usda)``: the ``hair.usdc``
  sublayer (see ``tailor_warp.usd.hair``), imported on call so this package loads no USD. The layer
  stores each strand with as few control points as keep its curve within 0.5 mm
  (``tailor_warp.usd.curves``); reading resamples it to the grown count.
"""

from pathlib import Path

from tailor_warp.hair.groom import grow_hair
from tailor_warp.hair.styles import CURLS, DENSITIES, FACIAL, LENGTHS_M, STYLES, effective_style, nominal_length
from tailor_warp.types import Groom, Hair


def write_hair_layer(avatar_usda: str | Path, hair: Hair, body, device: str | None = None) -> Path:
    """Write ``hair.usdc`` beside ``avatar_usda`` and add it to the avatar's sublayers (strands simplified on ``device``)."""
    from tailor_warp.usd.hair import write_hair_layer as write

    return write(avatar_usda, hair, body, device)


__all__ = [
    "CURLS",
    "DENSITIES",
    "FACIAL",
    "LENGTHS_M",
    "STYLES",
    "Groom",
    "Hair",
    "effective_style",
    "grow_hair",
    "nominal_length",
    "write_hair_layer",
]
