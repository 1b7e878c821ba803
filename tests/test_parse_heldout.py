"""The rules parser on the issue-19 held-out set, scored by ``tailor_warp.bench.parse``.

``tests/data/parse_heldout.jsonl`` (50 prompts, labels written by reading each prompt) was
committed before the parser learnt its age and height forms and is never tuned on; the parser's
own development prompts are in ``test_parse_ages.py``. ``tests/data/parse_blind.jsonl`` (40 prompts)
was written on 2026-12-20 after every parser change and committed before it was first scored, so no
rule was written with it in view. ``pytest tests/test_parse_heldout.py -s``
(or ``tailor bench parse --misses``) prints the per-field table.
"""

from __future__ import annotations

import re

import pytest

from tailor_warp.bench.parse import HELDOUT, age_group, nearest_color, read_labels, score
from tailor_warp.errors import InputFileError
from tailor_warp.parse import parse_prompt
from tailor_warp.spec import AvatarSpec, BodySpec, GarmentSpec

LABELS = read_labels(HELDOUT)


def test_heldout_set_holds_every_form_the_issue_names():
    prompts = [label["prompt"].lower() for label in LABELS]
    assert len(LABELS) >= 40

    def count(pattern: str) -> int:
        return sum(bool(re.search(pattern, p)) for p in prompts)

    assert count(r"\b\d+-year-old\b|, \d+,") >= 5  # digits
    assert count(r"\b(twenty|thirty|forty|fifty|sixty|seventy|eighty)(-\w+)?\b|\b(eight|twelve|sixteen)\b") >= 5
    assert count(r"(early|mid|late)[ -]?\w+(ies|teens)|in (his|her) \w+ies") >= 5  # decades
    assert count(r"\b(about|around|roughly)\b|ish\b") >= 5
    assert count(r"\b(older|elderly|middle-aged|teenage|toddler)\b") >= 5
    assert count(r"\d ?cm\b") >= 2 and count(r"\d m\b|\dm\b") >= 2 and count(r"\d'|\bft\b|\bfeet\b|\bfoot\b") >= 4
    assert {label["age_group"] for label in LABELS} == {"infant", "child", "teen", "adult", "senior"}
    assert {label["gender"] for label in LABELS} == {"female", "male", None}


@pytest.mark.parametrize("path", [HELDOUT, HELDOUT.with_name("parse_blind.jsonl")], ids=lambda p: p.stem)
def test_rules_parser_meets_the_targets_on_the_heldout_sets(path):
    labels = read_labels(path)
    assert len(labels) >= 40
    result = score(labels, [parse_prompt(label["prompt"]).spec for label in labels])
    print(f"\nrules backend on {path.name}: {len(labels)} prompts")
    for row in result.rows():
        print(f"{row['field']:18} {row['right']:4d} / {row['total']:3d}  {row['accuracy']:7.1%}")
    for line in result.misses:
        print("  miss:", line)
    accuracy = result.accuracy()
    for field in ("age group", "gender", "garment template", "garment colour"):
        assert accuracy[field] >= 0.95, (field, accuracy[field])


def test_the_scorer_fails_a_wrong_spec_for_its_own_reason():
    label = {"prompt": "a man, 45, 180 cm, in a red t-shirt", "gender": "male", "age_group": "adult",
             "age_years": [45, 45], "height_cm": [179, 181],
             "garments": [{"category": "upper", "template": "tshirt", "color": "red"}]}

    def spec(gender: float, age: float | None, height: float, color: tuple[float, float, float]) -> AvatarSpec:
        body = BodySpec(phenotypes={"gender": gender}, age_years=age, height_cm=height)
        return AvatarSpec(body=body, garments=[GarmentSpec(category="upper", template="tshirt", colors_rgb=[color])])

    right = score([label], [spec(0.0, 45.0, 180.0, (0.9, 0.05, 0.05))])
    assert right.misses == [] and set(right.accuracy().values()) == {1.0}
    wrong = score([label], [spec(1.0, 70.0, 165.0, (0.05, 0.05, 0.9))])
    assert wrong.accuracy() == {"age group": 0.0, "gender": 0.0, "age years": 0.0, "height cm": 0.0,
                                "garment count": 1.0, "garment template": 1.0, "garment colour": 0.0}
    assert any(m.startswith("gender:") and "1.0 is female" in m for m in wrong.misses)
    assert any(m.startswith("age group:") and "70.0 is senior" in m for m in wrong.misses)
    assert any(m.startswith("garment colour:") and "~ blue != red" in m for m in wrong.misses)


def test_age_groups_and_colour_anchors_follow_their_stated_bounds():
    assert [age_group(a) for a in (1, 3.9, 4, 12.9, 13, 19.9, 20, 59.9, 60, 99)] == [
        "infant", "infant", "child", "child", "teen", "teen", "adult", "adult", "senior", "senior"]
    assert age_group(None) == "adult"  # the body stage's default 30-year-old
    assert nearest_color((0.0, 0.0, 0.5)) == "navy" and nearest_color((0.5, 0.5, 0.5)) == "gray"


def test_unreadable_or_malformed_label_files_are_bad_input(tmp_path):
    with pytest.raises(InputFileError, match="cannot be read"):
        read_labels(tmp_path / "missing.jsonl")
    (tmp_path / "bad.jsonl").write_text('{"prompt": "a man", "garments": []}\n{"prompt": \n')
    with pytest.raises(InputFileError, match="line 2 is not JSON"):
        read_labels(tmp_path / "bad.jsonl")
    (tmp_path / "no_garments.jsonl").write_text('{"prompt": "a man"}\n')
    with pytest.raises(InputFileError, match="line 1: expected an object"):
        read_labels(tmp_path / "no_garments.jsonl")
