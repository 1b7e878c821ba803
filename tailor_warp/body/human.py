"""Human inputs (age in years, height in cm) mapped onto Anny's phenotypes.

Age: Anny ships a calibration of its ``age`` phenotype against morphological age in years
(``anny/data/shape_calibration``, fitted to WHO height-for-age data): piecewise linear through
0 y -> 0, 1 y -> 0.05, 4 y -> 0.215, 11 y -> 0.415, 16 y -> 0.67, 18 y -> 0.77, 64 y -> 0.83,
110 y -> 1. Anny's own anchors are baby 0, child 1/3, young adult 2/3, old 1, so Anny's neutral
``age=0.5`` is a child of about 13: that is why an unspecified body here is a 30-year-old.

Unset ``height``, ``weight``, ``muscle`` and ``proportions`` take the mean of Anny's calibrated
distribution for the body's age, blended between the boys' and girls' fits by ``gender``
(gender 0 is male, 1 female); other unset phenotypes keep Anny's neutral 0.5.

Height: with everything else fixed, Anny's rest vertices are linear in the ``height`` phenotype,
so the crown-to-sole height of the real mesh is found by root finding (Brent) on that phenotype
until it matches ``height_cm`` to well under a millimetre. A height outside what Anny produces
for that age and gender is an error that states the achievable range.
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

from tailor_warp.body.model import rest_up_coordinates
from tailor_warp.errors import InvalidParameterError, unknown_name_error
from tailor_warp.spec import PHENOTYPES, BodySpec

DEFAULT_AGE_YEARS = 30.0
# Phenotypes whose unset value comes from Anny's age-conditional calibration.
CALIBRATED = ("height", "weight", "muscle", "proportions")


@functools.cache
def _calibration() -> dict[str, dict[str, np.ndarray]]:
    """Anny's shape calibration tables, by sex: {'boys'|'girls': {key: anchors}}."""
    import anny
    import torch

    root = Path(anny.__file__).parent / "data" / "shape_calibration"
    tables = {}
    for sex in ("boys", "girls"):
        state = torch.load(root / f"{sex}.pth", weights_only=True, map_location="cpu")
        tables[sex] = {
            f"{group}:{key}": value.numpy()
            for group, values in state.items()
            for key, value in values.items()
        }
    return tables


def anny_age(age_years: float) -> float:
    """Anny's ``age`` phenotype for a morphological age in years (Anny's own calibration)."""
    table = _calibration()["boys"]  # the age mapping is the same for boys and girls
    return float(np.interp(age_years, table["morphological_age_mapping:morphological_age_anchors"],
                           table["morphological_age_mapping:anny_age_anchors"]))


def age_years(anny_age_value: float) -> float:
    """Morphological age in years for Anny's ``age`` phenotype (inverse of :func:`anny_age`)."""
    table = _calibration()["boys"]
    return float(np.interp(anny_age_value, table["morphological_age_mapping:anny_age_anchors"],
                           table["morphological_age_mapping:morphological_age_anchors"]))


def calibrated_mean(phenotype: str, age: float, gender: float) -> float:
    """Mean of Anny's calibrated Beta distribution of ``phenotype`` at Anny ``age``, by ``gender``."""
    means = []
    for sex in ("boys", "girls"):
        table = _calibration()[sex]
        key = f"conditional_{phenotype}_distribution"
        ages = table[f"{key}:age_anchors"]
        alpha = np.interp(age, ages, table[f"{key}:alpha_anchors"])
        beta = np.interp(age, ages, table[f"{key}:beta_anchors"])
        means.append(alpha / (alpha + beta))
    return float((1.0 - gender) * means[0] + gender * means[1])


def resolve_phenotypes(spec: BodySpec, local_change_labels: list[str]) -> dict[str, float]:
    """Every Anny phenotype for ``spec``: explicit values, then human inputs, then calibrated means."""
    for name in spec.local_changes:
        if name not in local_change_labels:
            raise unknown_name_error("local change", name, local_change_labels)
    given = dict(spec.phenotypes)
    if spec.age_years is not None:
        given["age"] = anny_age(spec.age_years)
    phenotypes = {name: 0.5 for name in PHENOTYPES}
    phenotypes["age"] = given.get("age", anny_age(DEFAULT_AGE_YEARS))
    phenotypes["gender"] = given.get("gender", 0.5)
    for name in CALIBRATED:
        phenotypes[name] = calibrated_mean(name, phenotypes["age"], phenotypes["gender"])
    phenotypes.update(given)
    if spec.height_cm is not None:
        phenotypes["height"] = height_phenotype(spec.height_cm / 100.0, phenotypes, spec.local_changes)
    return phenotypes


def height_phenotype(height_m: float, phenotypes: dict[str, float], local_changes: dict[str, float]) -> float:
    """The ``height`` phenotype whose rest mesh is ``height_m`` tall, all else as in ``phenotypes``.

    Every vertex moves linearly with the phenotype (Anny interpolates two height targets), so two
    evaluations of the model give the mesh for any value; Brent's method then finds the value on
    the real crown-to-sole extent (the crown or sole vertex may change along the way).
    """
    from scipy.optimize import brentq

    shortest = rest_up_coordinates({**phenotypes, "height": 0.0}, local_changes)
    growth = rest_up_coordinates({**phenotypes, "height": 1.0}, local_changes) - shortest

    def excess(h: float) -> float:
        up = shortest + h * growth
        return float(up.max() - up.min()) - height_m

    low, high = excess(0.0), excess(1.0)
    if not low <= 0.0 <= high:
        age = age_years(phenotypes["age"])
        raise InvalidParameterError(
            f"body height_cm={height_m * 100.0:g} cannot be reached for age {age:.0f} years and gender "
            f"{phenotypes['gender']:g}: expected a height in [{(height_m + low) * 100.0:.1f}, "
            f"{(height_m + high) * 100.0:.1f}] cm"
        )
    if low == 0.0 or high == 0.0:
        return 0.0 if low == 0.0 else 1.0
    return float(brentq(excess, 0.0, 1.0, xtol=1e-9))
