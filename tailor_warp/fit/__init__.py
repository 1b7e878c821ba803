"""Fit stage: body-aligned garment geometry by NJF optimization (Tailor section 3.3).

Public API:

- ``fit_garment(garment, body, garment_spec, guidance="measure", settings=None, progress=False)
  -> (Garment, FitReport)``: Adam over the garment's per-face Jacobians (``tailor_warp.fit.fit``).
- ``fit_garments(items, body, settings=None, progress=False)``: several ``(garment, garment_spec,
  guidance)`` on one body; on CUDA they iterate together (one CUDA graph for all of them).
- ``FitSettings``: loss weights and optimizer settings, the paper's defaults.
- ``FitReport``: penetration, blocking, symmetry, targets, triangle quality, time; ``to_dict()``.
- ``resolve_targets``: the spec's fit words and numbers as measurement targets on one body.
- ``blocking_cylinders(body, category)``: where L_blk's cylinders close.
- ``ISMGuidance`` (``tailor_warp.fit.ism``, needs the ``diffusion`` extra): Interval Score
  Matching on a local SD3 model, rendered by ``tailor_warp.fit.render``.
"""

from tailor_warp.fit.cylinders import blocking_cylinders
from tailor_warp.fit.fit import fit_garment, fit_garments, normalization
from tailor_warp.fit.report import FitReport, TargetResult
from tailor_warp.fit.settings import FitSettings
from tailor_warp.fit.targets import Target, resolve_targets

__all__ = [
    "FitReport",
    "FitSettings",
    "Target",
    "TargetResult",
    "blocking_cylinders",
    "fit_garment",
    "fit_garments",
    "normalization",
    "resolve_targets",
]
