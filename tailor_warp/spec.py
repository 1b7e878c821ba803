"""What an avatar is made of, as plain dataclasses with a versioned JSON form.

``AvatarSpec`` is what parsing produces and every later stage reads: a body, hair, and either one
full-body garment or a top and a bottom (Tailor §3.2). Values are validated when a spec is built
from JSON (``from_dict``), so a stage can trust what it is handed.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

from tailor_warp.errors import InvalidParameterError, check_range, unknown_name_error

SCHEMA_VERSION = 1

# Anny's phenotype inputs, each in [0, 1]. Anny's own conventions: gender 0 is male and 1 is
# female; age places baby at 0, child at 1/3, young adult at 2/3 and old at 1.
PHENOTYPES: tuple[str, ...] = (
    "gender", "age", "muscle", "weight", "height", "proportions",
    "cupsize", "firmness", "african", "asian", "caucasian",
)

GARMENT_CATEGORIES: tuple[str, ...] = ("upper", "lower", "full")


@dataclass
class BodySpec:
    """A body: Anny phenotypes in [0, 1], local changes in [-1, 1], and optional human inputs.

    ``age_years`` and ``height_cm``, when given, override the ``age`` and ``height`` phenotypes
    (the body stage maps them; see ``tailor_warp.body``). Unset phenotypes keep Anny's average.
    """

    phenotypes: dict[str, float] = field(default_factory=dict)
    local_changes: dict[str, float] = field(default_factory=dict)
    age_years: float | None = None
    height_cm: float | None = None
    prompt: str = ""

    def __post_init__(self) -> None:
        for name, value in self.phenotypes.items():
            if name not in PHENOTYPES:
                raise unknown_name_error("body parameter", name, PHENOTYPES)
            self.phenotypes[name] = check_range("body parameter", name, value, 0.0, 1.0)
        for name, value in self.local_changes.items():
            self.local_changes[name] = check_range("local change", name, value, -1.0, 1.0)
        if self.age_years is not None:
            self.age_years = check_range("body", "age_years", self.age_years, 1.0, 100.0)
        if self.height_cm is not None:
            self.height_cm = check_range("body", "height_cm", self.height_cm, 50.0, 230.0)


@dataclass
class HairSpec:
    """Hair as words: style and length names, an sRGB colour, facial hair."""

    style: str = "short"
    length: str = "short"
    color_rgb: tuple[float, float, float] = (0.23, 0.16, 0.10)
    facial_hair: str = "none"
    prompt: str = ""

    def __post_init__(self) -> None:
        self.color_rgb = _rgb("hair color_rgb", self.color_rgb)


@dataclass
class GarmentSpec:
    """One garment: which template, what shape, what it looks like.

    ``fit`` holds the words or numbers the fit stage resolves against the body, keyed by target
    (``length``, ``sleeve``, ``ease``, ``flare``, ``neckline``), for example
    ``{"length": "knee", "sleeve": "three-quarter", "ease": "loose"}`` or
    ``{"length": "+5cm"}``.
    """

    category: str
    template: str
    description: str = ""
    geometry_description: str = ""
    texture_description: str = ""
    colors_rgb: list[tuple[float, float, float]] = field(default_factory=list)
    pattern: str = "solid"
    material: str = "cotton"
    fit: dict[str, str | float] = field(default_factory=dict)
    symmetric_geometry: bool = True
    symmetric_texture: bool = True

    def __post_init__(self) -> None:
        if self.category not in GARMENT_CATEGORIES:
            raise unknown_name_error("garment category", self.category, GARMENT_CATEGORIES)
        if not self.template:
            raise InvalidParameterError("garment template is empty: expected a template name such as 'tshirt'")
        self.colors_rgb = [_rgb("garment colors_rgb", c) for c in self.colors_rgb]


@dataclass
class AvatarSpec:
    """A whole avatar: the prompt it came from, body, hair, garments and the seed."""

    prompt: str = ""
    body: BodySpec = field(default_factory=BodySpec)
    hair: HairSpec = field(default_factory=HairSpec)
    garments: list[GarmentSpec] = field(default_factory=list)
    seed: int = 0
    version: int = SCHEMA_VERSION

    def __post_init__(self) -> None:
        categories = [g.category for g in self.garments]
        if "full" in categories and len(categories) > 1:
            raise InvalidParameterError(
                f"garments {categories} mix a full-body garment with others: expected one full-body "
                "garment, or at most one upper and one lower garment"
            )
        for c in ("upper", "lower"):
            if categories.count(c) > 1:
                raise InvalidParameterError(f"garments {categories} have more than one {c!r} garment: expected at most one")

    def to_dict(self) -> dict[str, Any]:
        """The JSON-ready form of this spec."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> AvatarSpec:
        """A validated spec from its JSON form; unknown keys and bad values raise ``TailorError``."""
        if not isinstance(data, dict):
            raise InvalidParameterError(f"avatar spec must be a JSON object, got {type(data).__name__}")
        version = data.get("version", SCHEMA_VERSION)
        if version != SCHEMA_VERSION:
            raise InvalidParameterError(f"avatar spec version {version!r} is not supported: expected {SCHEMA_VERSION}")
        fields = _known_fields(cls, data, "avatar spec")
        if "body" in fields:
            fields["body"] = BodySpec(**_known_fields(BodySpec, fields["body"], "body"))
        if "hair" in fields:
            fields["hair"] = HairSpec(**_known_fields(HairSpec, fields["hair"], "hair"))
        if "garments" in fields:
            fields["garments"] = [GarmentSpec(**_known_fields(GarmentSpec, g, "garment")) for g in fields["garments"]]
        return cls(**fields)


def _known_fields(cls: type, data: Any, kind: str) -> dict[str, Any]:
    if not isinstance(data, dict):
        raise InvalidParameterError(f"{kind} must be a JSON object, got {type(data).__name__}")
    names = {f.name for f in dataclasses.fields(cls)}
    for key in data:
        if key not in names:
            raise unknown_name_error(f"{kind} field", key, names)
    return dict(data)


def _rgb(kind: str, value: Any) -> tuple[float, float, float]:
    try:
        r, g, b = (float(v) for v in value)
    except (TypeError, ValueError):
        raise InvalidParameterError(f"{kind} {value!r} is not a colour: expected three numbers in [0, 1]") from None
    for v in (r, g, b):
        if math.isnan(v) or not 0.0 <= v <= 1.0:
            raise InvalidParameterError(f"{kind} {value!r} is out of range: expected three numbers in [0, 1]")
    return (r, g, b)
