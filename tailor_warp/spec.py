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

from tailor_warp.errors import InvalidParameterError, TailorError, check_range, unknown_name_error

SCHEMA_VERSION = 1

# Anny's phenotype inputs, each in [0, 1]. Anny's own conventions: gender 0 is male and 1 is
# female; age places baby at 0, child at 1/3, young adult at 2/3 and old at 1.
PHENOTYPES: tuple[str, ...] = (
    "gender", "age", "muscle", "weight", "height", "proportions",
    "cupsize", "firmness", "african", "asian", "caucasian",
)

UPPER, LOWER, FULL = "upper", "lower", "full"  # worn on the torso, the legs, or both
GARMENT_CATEGORIES: tuple[str, ...] = (UPPER, LOWER, FULL)

# The words later stages resolve. Patterns are what the procedural texturer draws; materials are
# simcheck's fabric presets.
PATTERNS: tuple[str, ...] = ("solid", "striped", "plaid", "polka-dot", "floral", "denim")
MATERIALS: tuple[str, ...] = ("cotton", "denim", "silk", "knit", "leather", "wool")
# What the procedural texturer can draw (``tailor texture --pattern``): a spec's pattern word maps
# onto one of these. It lives here, not in the texture stage, so the command's --help loads no Warp.
TEXTURE_KINDS: tuple[str, ...] = (
    "solid", "stripes", "pinstripe", "gingham", "plaid", "polka-dot", "denim", "jersey", "ribbing",
    "herringbone", "floral", "camouflage", "leather",
)

HAIR_STYLES: tuple[str, ...] = (
    "short", "straight", "wavy", "curly", "afro", "bob", "pixie", "buzz", "bald",
    "ponytail", "bun", "braids", "dreadlocks", "mohawk",
)
HAIR_LENGTHS: tuple[str, ...] = ("bald", "buzz", "short", "chin", "shoulder", "long", "very-long")
FACIAL_HAIR: tuple[str, ...] = ("none", "stubble", "moustache", "goatee", "beard", "full-beard")

# Fit targets a garment can name, as words (resolved against the body's landmarks by the fit
# stage) or as numbers in centimetres (changes relative to the template, or absolute heights).
FIT_WORDS: dict[str, tuple[str, ...]] = {
    "length": (
        "cropped", "waist", "hip", "thigh", "mini", "above-knee", "knee", "below-knee",
        "midi", "calf", "ankle", "floor",
    ),
    "sleeve": ("sleeveless", "cap", "short", "elbow", "three-quarter", "long"),
    "ease": ("skin-tight", "fitted", "regular", "loose", "oversized"),
    "flare": ("straight", "a-line", "flared", "full"),
    "neckline": ("crew", "v-neck", "scoop", "turtleneck", "boat", "off-shoulder", "halter"),
}
FIT_NUMBERS_CM: dict[str, tuple[float, float]] = {
    "length_delta_cm": (-100.0, 100.0),  # + is longer than the template
    "sleeve_delta_cm": (-80.0, 80.0),  # + is longer
    "ease_delta_cm": (-20.0, 40.0),  # + is looser (distance from the body)
    "hem_above_floor_cm": (0.0, 200.0),  # absolute hem height over the floor
}


@dataclass
class BodySpec:
    """A body: Anny phenotypes in [0, 1], local changes in [-1, 1], and optional human inputs.

    ``age_years`` and ``height_cm``, when given, override the ``age`` and ``height`` phenotypes
    (the body stage maps them; see ``tailor_warp.body.human``). Unset phenotypes take the body stage's
    defaults: a 30-year-old, with height, weight, muscle and proportions at the means Anny calibrates
    for that age and gender.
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
        _check_word("hair style", self.style, HAIR_STYLES)
        _check_word("hair length", self.length, HAIR_LENGTHS)
        _check_word("facial hair", self.facial_hair, FACIAL_HAIR)
        self.color_rgb = _rgb("hair color_rgb", self.color_rgb)


@dataclass
class GarmentSpec:
    """One garment: which template, what shape, what it looks like.

    ``fit`` holds the words or numbers the fit stage resolves against the body: words keyed by
    target (``FIT_WORDS``: ``length``, ``sleeve``, ``ease``, ``flare``, ``neckline``) and numbers in
    centimetres (``FIT_NUMBERS_CM``), for example
    ``{"length": "knee", "sleeve": "three-quarter", "ease": "loose"}`` or
    ``{"length_delta_cm": 5.0}`` (5 cm longer) or ``{"hem_above_floor_cm": 60.0}``.
    ``colors_rgb`` lists sRGB colours in [0, 1], the main colour first; it may be empty when the
    prompt names none (the texture stage chooses then).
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
        _check_word("garment pattern", self.pattern, PATTERNS)
        _check_word("garment material", self.material, MATERIALS)
        for name in ("symmetric_geometry", "symmetric_texture"):
            if not isinstance(getattr(self, name), bool):
                raise InvalidParameterError(f"garment {name}={getattr(self, name)!r} is not a boolean: expected true or false")
        if not isinstance(self.fit, dict):
            raise InvalidParameterError(f"garment fit {self.fit!r} is not an object: expected target names to words or numbers")
        for key, value in self.fit.items():
            if key in FIT_WORDS:
                _check_word(f"garment fit {key}", value, FIT_WORDS[key])
            elif key in FIT_NUMBERS_CM:
                if isinstance(value, bool) or not isinstance(value, (int, float)):
                    raise InvalidParameterError(f"garment fit {key}={value!r} is not a number: expected centimetres")
                self.fit[key] = check_range("garment fit", key, value, *FIT_NUMBERS_CM[key])
            else:
                raise unknown_name_error("garment fit target", key, [*FIT_WORDS, *FIT_NUMBERS_CM])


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
            fields["body"] = _build(BodySpec, fields["body"], "body")
        if "hair" in fields:
            fields["hair"] = _build(HairSpec, fields["hair"], "hair")
        if "garments" in fields:
            if not isinstance(fields["garments"], list):
                raise InvalidParameterError(f"avatar spec garments must be a list, got {type(fields['garments']).__name__}")
            fields["garments"] = [_build(GarmentSpec, g, "garment") for g in fields["garments"]]
        return _build(cls, fields, "avatar spec", check_fields=False)


def avatar_spec_json_schema() -> dict[str, Any]:
    """The JSON schema (draft 2020-12) of ``AvatarSpec.to_dict()``, version ``SCHEMA_VERSION``.

    It states every name and range that ``from_dict`` checks, so a constrained decoder (an LLM
    server's ``response_format``) produces specs that validate.
    """
    unit = {"type": "number", "minimum": 0.0, "maximum": 1.0}
    rgb = {"type": "array", "items": unit, "minItems": 3, "maxItems": 3}
    fit_props: dict[str, Any] = {k: {"enum": list(v)} for k, v in FIT_WORDS.items()}
    fit_props |= {k: {"type": "number", "minimum": lo, "maximum": hi} for k, (lo, hi) in FIT_NUMBERS_CM.items()}
    body = {
        "type": "object",
        "additionalProperties": False,
        "properties": {
            "phenotypes": {"type": "object", "additionalProperties": False, "properties": {p: unit for p in PHENOTYPES}},
            "local_changes": {"type": "object", "additionalProperties": {"type": "number", "minimum": -1.0, "maximum": 1.0}},
            "age_years": {"type": ["number", "null"], "minimum": 1.0, "maximum": 100.0},
            "height_cm": {"type": ["number", "null"], "minimum": 50.0, "maximum": 230.0},
            "prompt": {"type": "string"},
        },
    }
    hair = {
        "type": "object",
        "additionalProperties": False,
        "properties": {
            "style": {"enum": list(HAIR_STYLES)},
            "length": {"enum": list(HAIR_LENGTHS)},
            "color_rgb": rgb,
            "facial_hair": {"enum": list(FACIAL_HAIR)},
            "prompt": {"type": "string"},
        },
    }
    garment = {
        "type": "object",
        "additionalProperties": False,
        "required": ["category", "template"],
        "properties": {
            "category": {"enum": list(GARMENT_CATEGORIES)},
            "template": {"type": "string", "minLength": 1},
            "description": {"type": "string"},
            "geometry_description": {"type": "string"},
            "texture_description": {"type": "string"},
            "colors_rgb": {"type": "array", "items": rgb},
            "pattern": {"enum": list(PATTERNS)},
            "material": {"enum": list(MATERIALS)},
            "fit": {"type": "object", "additionalProperties": False, "properties": fit_props},
            "symmetric_geometry": {"type": "boolean"},
            "symmetric_texture": {"type": "boolean"},
        },
    }
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "AvatarSpec",
        "description": "One avatar: body, hair, and either one full-body garment or a top and a bottom.",
        "type": "object",
        "additionalProperties": False,
        "properties": {
            "prompt": {"type": "string"},
            "body": body,
            "hair": hair,
            "garments": {"type": "array", "items": garment, "minItems": 0, "maxItems": 2},
            "seed": {"type": "integer", "minimum": 0},
            "version": {"const": SCHEMA_VERSION},
        },
    }


def _build(cls: type, data: Any, kind: str, check_fields: bool = True) -> Any:
    # JSON from outside (files, an LLM) may hold wrong types; name them like any other bad value.
    fields = _known_fields(cls, data, kind) if check_fields else data
    try:
        return cls(**fields)
    except TailorError:
        raise
    except (TypeError, ValueError) as exc:
        raise InvalidParameterError(f"{kind} has a value of the wrong type ({exc}): see avatar_spec_json_schema()") from None


def _check_word(kind: str, value: Any, valid: tuple[str, ...]) -> None:
    if not isinstance(value, str) or value not in valid:
        raise unknown_name_error(kind, str(value), valid)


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
