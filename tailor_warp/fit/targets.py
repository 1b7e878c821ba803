"""Fit targets: the spec's words and numbers resolved against this body's landmarks, in meters.

``GarmentSpec.fit`` holds words (``length``, ``sleeve``, ``ease``, ``flare``, ``neckline``; the
vocabulary is ``tailor_warp.spec.FIT_WORDS``) and numbers in centimetres (``length_delta_cm``,
``sleeve_delta_cm``, ``ease_delta_cm``, ``hem_above_floor_cm``). Each becomes one :class:`Target`:

- ``hem_height``: the height of the hem above the floor.
- ``sleeve_end``: how far the cuffs sit along the arm, as arc length from the top of the shoulder
  over the elbow to the wrist.
- ``ease``: the mean distance from the body of the garment's fitted band (:func:`ease_band`).
- ``flare``: the hem circumference over the incoming garment's.
- ``neckline_depth``: how far the neck opening sits below the neck base at the centre front.

What a word means is :mod:`tailor_warp.words`, the table the pattern grading reads too,
so a graded garment comes in on its targets and the fit corrects only the residual. Deltas are relative to the garment as it comes in (the retargeted template), measured by
:mod:`tailor_warp.fit.measure`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from tailor_warp import words
from tailor_warp.types import Body


@dataclass(frozen=True)
class Target:
    """One measurement target: ``kind`` (see the module docstring), its value (meters, or a ratio
    for ``flare``), and the spec entry it came from."""

    kind: str
    value: float
    source: str


def sleeve_end(body: Body, word: str) -> float | None:
    """The sleeve end (arc length from the top of the shoulder, meters) that ``word`` means on ``body``."""
    return words.sleeve_end(*arm_segments(body), word)


def arm_segments(body: Body) -> tuple[float, float]:
    """Mean (upper arm, forearm) lengths of the two arms: shoulder-elbow and elbow-wrist."""
    lm = body.landmarks
    upper = np.mean([np.linalg.norm(lm[f"elbow_{s}"] - lm[f"shoulder_{s}"]) for s in ("left", "right")])
    fore = np.mean([np.linalg.norm(lm[f"wrist_{s}"] - lm[f"elbow_{s}"]) for s in ("left", "right")])
    return float(upper), float(fore)


def ease_band(body: Body, category: str) -> tuple[float, float, float]:
    """``(low, high, half_width)`` of the band whose distance from the body is the ease: its
    heights (bust to waist on a top, waist to hips on a bottom, bust to hips on a dress) and the
    |x| bound that leaves out the arms."""
    m = body.measurements
    floor = float(body.vertices[:, 1].min())
    low, high = {"upper": ("waist_height", "bust_height"), "lower": ("hip_height", "waist_height"),
                 "full": ("hip_height", "bust_height")}[category]
    return floor + m[low], floor + m[high], 0.4 * m["shoulder_width"]


def resolve_targets(fit: dict[str, str | float], body: Body, current: dict[str, float],
                    graded: Mapping[str, object] | None = None, as_modelled: bool = False) -> list[Target]:
    """The targets ``fit`` asks for on ``body``; ``current`` holds the garment's measurements as it
    comes in (the keys of :meth:`tailor_warp.fit.measure.GarmentMeasures.measure`), which deltas add
    to and which say whether the garment has a hem, sleeves or a neck opening at all. ``graded`` is
    the design the garment was graded with (``Garment.design``): a flare word asks for its flare
    over the one the pattern was already cut with, so a circle skirt asked "full" is not flared twice.

    Entries the garment cannot honour without changing its topology (``sleeve: sleeveless`` on a
    sleeved template, a sleeve length on a sleeveless one) are left out. ``as_modelled`` (a garment
    graded by no design: an imported one) keeps the hem and cuffs where they come in unless a word
    moves them: with no target the fit's regularisers shorten it (a T-pose shirt's hem rose 29 cm on
    the muscular male, a pattern skirt's 9 cm), and no check would notice.
    """
    if as_modelled:
        fit = {"length_delta_cm": 0.0, "sleeve_delta_cm": 0.0, **fit}  # a word given overrides (it comes later)
    targets: list[Target] = []

    def add(kind: str, value: float, source: str) -> None:
        if kind in current:
            targets.append(Target(kind, float(value), source))

    for key, value in fit.items():
        source = f"{key}={value}"
        if key == "length":
            add("hem_height", words.hem_height(body.measurements, str(value)), source)
        elif key == "hem_above_floor_cm":
            add("hem_height", float(value) / 100.0, source)
        elif key == "length_delta_cm" and "hem_height" in current:
            add("hem_height", current["hem_height"] - float(value) / 100.0, source)  # longer hangs lower
        elif key == "sleeve" and sleeve_end(body, str(value)) is not None:
            add("sleeve_end", sleeve_end(body, str(value)), source)
        elif key == "sleeve_delta_cm" and "sleeve_end" in current:
            add("sleeve_end", current["sleeve_end"] + float(value) / 100.0, source)
        elif key == "ease":
            add("ease", words.ease_distance(str(value)), source)
        elif key == "ease_delta_cm" and "ease" in current:
            add("ease", max(current["ease"] + float(value) / 100.0, 0.0), source)
        elif key == "flare":
            cut = float((graded or {}).get("flare", 1.0))
            add("flare", words.flare(str(value)) / cut, source)
        elif key == "neckline":
            add("neckline_depth", words.neckline_depth(str(value)), source)
    # a later entry of the same kind overrides an earlier one ("knee" then "+5 cm" is not a sum)
    return list({t.kind: t for t in targets}.values())
