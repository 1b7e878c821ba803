"""What every design word means on a body: the one table read by the pattern grading and the fit.

The words are :data:`tailor_warp.spec.FIT_WORDS`, spelled with '-' (``above-knee``); '_' and
spaces are read as '-' so a manifest may write ``above_knee``. A pattern is graded to the word's
value (:mod:`tailor_warp.garments.designs`) and the fit's target is the same value
(:mod:`tailor_warp.fit.targets`), so the fit only corrects what the grading and the relaxation
left over.

- ``length``: a hem height above the floor between two of the body's heights (a midi hem 40 % of
  the way from knee to ankle), so a taller body gets a lower hem in meters; ``floor`` clears the
  floor by :data:`FLOOR_CLEARANCE`.
- ``sleeve``: where the cuff sits along the arm, as arc length from the top of the shoulder (the
  ``shoulder_*`` landmark) over the elbow to the wrist, in fractions of the upper arm and forearm.
- ``ease``: the mean distance (m) of the fitted band from the skin. A pattern adds 2 pi times it to
  each girth: offsetting a convex section by d lengthens its perimeter by 2 pi d (Steiner's formula).
- ``flare``: the hem's girth over the girth it would have unflared (the hips' for tops and skirts,
  the leg's at the hem for trousers).
- ``neckline``: how far the neckline's lowest point at the centre front sits below the neck base (m;
  negative: above it, a collar).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from tailor_warp.errors import unknown_name_error

# hem heights as (height a, height b, fraction): height = a + fraction * (b - a), heights named
# as the body stage measures them (above the floor)
LENGTHS: dict[str, tuple[str, str, float]] = {
    "cropped": ("waist_height", "bust_height", 0.35),
    "waist": ("waist_height", "waist_height", 0.0),
    "hip": ("hip_height", "hip_height", 0.0),
    "thigh": ("crotch_height", "knee_height", 0.35),
    "mini": ("knee_height", "crotch_height", 0.55),
    "above-knee": ("knee_height", "crotch_height", 0.2),
    "knee": ("knee_height", "knee_height", 0.0),
    "below-knee": ("knee_height", "ankle_height", 0.2),
    "midi": ("knee_height", "ankle_height", 0.4),
    "calf": ("knee_height", "ankle_height", 0.6),
    "ankle": ("ankle_height", "knee_height", 0.05),
    "floor": ("ankle_height", "ankle_height", 0.0),  # FLOOR_CLEARANCE instead
}
FLOOR_CLEARANCE = 0.02  # m: a floor-length hem clears the floor (it must not touch the ground)

# sleeve ends as (fraction of the upper arm, fraction of the forearm) from the top of the shoulder;
# "sleeveless" has none (a sleeve is topology: the fit cannot remove one)
SLEEVES: dict[str, tuple[float, float] | None] = {
    "sleeveless": None,
    "cap": (0.5, 0.0),
    "short": (0.78, 0.0),
    "elbow": (1.0, 0.0),
    "three-quarter": (1.0, 0.55),
    "long": (1.0, 0.95),  # just short of the wrist, where the blocking cylinder closes
}

EASE: dict[str, float] = {"skin-tight": 0.004, "fitted": 0.012, "regular": 0.025, "loose": 0.045, "oversized": 0.07}

FLARE: dict[str, float] = {"straight": 1.0, "a-line": 1.5, "flared": 2.0, "full": 2.8}

NECKLINE: dict[str, float] = {
    "turtleneck": -0.05, "crew": 0.02, "boat": 0.03, "halter": 0.05, "off-shoulder": 0.08,
    "scoop": 0.10, "v-neck": 0.13,
}

# every word of spec.FIT_WORDS, each with its one meaning (tests/test_garments.py holds them equal)
TABLES: dict[str, Mapping] = {"length": LENGTHS, "sleeve": SLEEVES, "ease": EASE, "flare": FLARE, "neckline": NECKLINE}
NAMES = {"length": "garment length", "sleeve": "sleeve length", "ease": "ease word", "flare": "flare word", "neckline": "neckline"}


def canonical(kind: str, word: str) -> str:
    """``word`` of ``kind`` spelled as in ``FIT_WORDS`` ('_' and ' ' read as '-'); unknown words raise."""
    spelled = str(word).strip().lower().replace("_", "-").replace(" ", "-")
    if spelled not in TABLES[kind]:
        raise unknown_name_error(NAMES[kind], str(word), TABLES[kind])
    return spelled


def is_word(kind: str, value: object) -> bool:
    """Whether ``value`` is a word of ``kind`` (in any accepted spelling)."""
    return isinstance(value, str) and str(value).strip().lower().replace("_", "-").replace(" ", "-") in TABLES[kind]


def hem_height(heights: Mapping[str, float], word: str) -> float:
    """The hem height above the floor (m) that ``word`` means, from the body's ``heights``
    (``waist_height``, ``knee_height``... above the floor)."""
    word = canonical("length", word)
    if word == "floor":
        return FLOOR_CLEARANCE
    a, b, fraction = LENGTHS[word]
    return heights[a] + fraction * (heights[b] - heights[a])


def sleeve_end(upper: float, fore: float, word: str) -> float | None:
    """The cuff's arc length (m) from the top of the shoulder that ``word`` means on an arm of
    ``upper`` and ``fore`` lengths (None: sleeveless)."""
    fractions = SLEEVES[canonical("sleeve", word)]
    return None if fractions is None else fractions[0] * upper + fractions[1] * fore


def ease_distance(word: str) -> float:
    """The mean distance from the skin (m) that ``word`` means."""
    return EASE[canonical("ease", word)]


def girth_ease(distance: float) -> float:
    """What a pattern adds to a girth to stand ``distance`` off a convex section (Steiner)."""
    return 2.0 * math.pi * distance


def flare(word: str) -> float:
    """The hem girth over the unflared girth that ``word`` means."""
    return FLARE[canonical("flare", word)]


def neckline_depth(word: str) -> float:
    """The centre-front neckline's depth below the neck base (m) that ``word`` means."""
    return NECKLINE[canonical("neckline", word)]
