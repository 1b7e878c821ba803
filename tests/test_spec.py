"""AvatarSpec validation: bad values name the field and what is accepted."""

from __future__ import annotations

import math

import pytest

from tailor_warp.errors import InvalidParameterError
from tailor_warp.spec import AvatarSpec, BodySpec, GarmentSpec


def test_round_trip_through_dict():
    spec = AvatarSpec(
        prompt="a tall woman in a red skirt",
        body=BodySpec(phenotypes={"gender": 1.0}, height_cm=180),
        garments=[GarmentSpec(category="lower", template="skirt_aline", colors_rgb=[(1, 0, 0)])],
        seed=7,
    )
    assert AvatarSpec.from_dict(spec.to_dict()) == spec


def test_unknown_phenotype_lists_nearest_names():
    with pytest.raises(InvalidParameterError, match="did you mean 'weight'"):
        BodySpec(phenotypes={"wieght": 0.5})


@pytest.mark.parametrize("value", [1.5, -0.1, math.nan])
def test_phenotype_out_of_range_or_nan(value):
    with pytest.raises(InvalidParameterError, match=r"expected a number in \[0.0, 1.0\]"):
        BodySpec(phenotypes={"muscle": value})


def test_local_change_range_is_symmetric():
    assert BodySpec(local_changes={"nose-scale-vert": -1.0}).local_changes["nose-scale-vert"] == -1.0
    with pytest.raises(InvalidParameterError):
        BodySpec(local_changes={"nose-scale-vert": -1.5})


def test_full_body_garment_excludes_others():
    with pytest.raises(InvalidParameterError, match="full-body"):
        AvatarSpec(garments=[GarmentSpec("full", "jumpsuit"), GarmentSpec("upper", "tshirt")])


def test_unknown_field_in_json_is_rejected():
    with pytest.raises(InvalidParameterError, match="unknown garment field 'colour'"):
        AvatarSpec.from_dict({"garments": [{"category": "upper", "template": "tshirt", "colour": "red"}]})


def test_colour_must_be_three_numbers_in_unit_range():
    with pytest.raises(InvalidParameterError, match="three numbers"):
        GarmentSpec("upper", "tshirt", colors_rgb=[(255, 0, 0)])
