"""The rules parser, the AvatarSpec schema, template libraries and `tailor parse`."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from tailor_warp.cli import main
from tailor_warp.errors import InputFileError, InvalidParameterError, TailorError
from tailor_warp.parse import match_template, parse_prompt, template_library
from tailor_warp.parse.tokens import words
from tailor_warp.spec import AvatarSpec, GarmentSpec, HairSpec, avatar_spec_json_schema

LONG_PROMPT = (
    "A confident woman in her early thirties with shoulder-length wavy brown hair. She is tall and athletic. "
    "She wears a fitted navy blazer over a white top, paired with a grey pencil skirt that ends just above the knee."
)


# --- schema ---------------------------------------------------------------------------------


def test_schema_is_a_valid_draft_2020_12_schema_and_accepts_parsed_specs():
    jsonschema = pytest.importorskip("jsonschema")  # an independent validator of our schema
    schema = avatar_spec_json_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    for prompt in (LONG_PROMPT, "an astronaut in a spacesuit", "a man", "a girl in a red polka-dot dress, 5 cm longer"):
        data = json.loads(json.dumps(parse_prompt(prompt).spec.to_dict()))
        jsonschema.validate(data, schema)  # an independent validator agrees with ours


@pytest.mark.parametrize(
    "patch",
    [
        {"garments": [{"category": "upper", "template": "tshirt", "pattern": "paisley"}]},
        {"garments": [{"category": "upper", "template": "tshirt", "material": "polyester"}]},
        {"garments": [{"category": "upper", "template": "tshirt", "fit": {"length": "knee-ish"}}]},
        {"garments": [{"category": "upper", "template": "tshirt", "fit": {"length_delta_cm": 500}}]},
        {"garments": [{"category": "upper", "template": "tshirt", "fit": {"hem": "knee"}}]},
        {"garments": [{"category": "upper", "template": "tshirt", "symmetric_texture": "yes"}]},
        {"hair": {"style": "beehive"}},
        {"hair": {"facial_hair": "sideburns"}},
        {"body": {"age_years": "thirty"}},
        {"body": {"phenotypes": {"weight": 2}}},
        {"version": 2},
    ],
)
def test_schema_and_from_dict_reject_the_same_bad_specs(patch):
    jsonschema = pytest.importorskip("jsonschema")
    data = {**AvatarSpec().to_dict(), **patch}
    data = json.loads(json.dumps(data))
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(data, avatar_spec_json_schema())
    with pytest.raises(InvalidParameterError):
        AvatarSpec.from_dict(data)


def test_spec_round_trips_through_json():
    spec = parse_prompt(LONG_PROMPT).spec
    again = AvatarSpec.from_dict(json.loads(json.dumps(spec.to_dict())))
    assert again == spec


def test_wrong_type_in_json_is_a_tailor_error_naming_the_part():
    with pytest.raises(InvalidParameterError, match="hair"):
        AvatarSpec.from_dict({"hair": {"color_rgb": "brown"}})
    with pytest.raises(InvalidParameterError, match="garments must be a list"):
        AvatarSpec.from_dict({"garments": {"category": "upper"}})


# --- rules: body, hair, garments --------------------------------------------------------------


def test_tokenizer_joins_phrases_written_with_spaces_or_hyphens():
    assert words("knee length") == words("knee-length") == ["knee-length"]
    assert words("a T shirt with three quarter sleeves") == ["a", "t-shirt", "with", "three-quarter-sleeve"]
    assert words("5'8\"") == ["5", "ft", "8", "in"]
    assert words("a thirty-five-year-old") == ["a", "35-year-old"]


def test_long_prompt_is_decomposed_into_body_and_two_garments():
    result = parse_prompt(LONG_PROMPT)
    spec = result.spec
    assert "skirt" not in spec.body.prompt and "blazer" not in spec.body.prompt
    assert "woman" in spec.body.prompt and "athletic" in spec.body.prompt
    upper, lower = spec.garments
    assert (upper.category, lower.category) == ("upper", "lower")
    assert "blazer" in upper.description and "skirt" in lower.description
    assert lower.fit == {"flare": "straight", "length": "above-knee"}
    assert "navy" not in upper.geometry_description and "navy" in upper.texture_description
    # the white top is a second upper garment: dropped, and said so
    assert any("white top" in w and "dropped" in w for w in result.warnings)
    assert spec.hair.length == "shoulder" and spec.hair.style == "wavy"


@pytest.mark.parametrize(
    ("prompt", "expected"),
    [
        ("a man", {"gender": 0.0}),
        ("a woman", {"gender": 1.0}),
        ("a slim tall person", {"weight": 0.3, "height": 0.82}),
        ("a very tall person", {"height": 0.5 + (0.82 - 0.5) * 1.4}),
        ("a Kenyan woman", {"african": 1.0, "asian": 0.0, "caucasian": 0.0}),
        ("half Japanese half Irish", {"african": 0.0, "asian": 0.5, "caucasian": 0.5}),
    ],
)
def test_body_words_set_anny_phenotypes(prompt, expected):
    phenotypes = parse_prompt(prompt).spec.body.phenotypes
    for name, value in expected.items():
        assert phenotypes[name] == pytest.approx(value)


@pytest.mark.parametrize(
    ("prompt", "years"),
    [("a 45-year-old man", 45), ("a man aged 62", 62), ("a woman in her late thirties", 38),
     ("a woman in her 40s", 45), ("a seventy-two year old", 72), ("a toddler", 3), ("an elderly man", 78)],
)
def test_age_words_and_numbers(prompt, years):
    assert parse_prompt(prompt).spec.body.age_years == pytest.approx(years)


@pytest.mark.parametrize(
    ("prompt", "cm"),
    [("a 180 cm tall man", 180), ("a 1.65 m woman", 165), ("a man 6 feet tall", 6 * 12 * 2.54),
     ("a woman, 5'4\"", (5 * 12 + 4) * 2.54)],
)
def test_heights_in_any_unit_become_centimetres(prompt, cm):
    assert parse_prompt(prompt).spec.body.height_cm == pytest.approx(cm, abs=0.1)


def test_ethnicity_outside_annys_three_axes_is_a_blend_with_a_warning():
    result = parse_prompt("a Brazilian woman in a dress")
    blend = {k: result.spec.body.phenotypes[k] for k in ("african", "asian", "caucasian")}
    assert sum(blend.values()) == pytest.approx(1.0)
    assert set(result.spec.body.phenotypes) <= {"gender", "african", "asian", "caucasian"}
    assert any("brazilian" in w and "african/asian/caucasian" in w for w in result.warnings)


def test_hair_and_facial_hair():
    hair = parse_prompt("a man with short curly ginger hair and a goatee").spec.hair
    assert (hair.style, hair.length, hair.facial_hair) == ("curly", "short", "goatee")
    assert hair.color_rgb[0] > hair.color_rgb[1] > hair.color_rgb[2]  # ginger: red over green over blue
    assert parse_prompt("a bald old man").spec.hair.style == "bald"
    # the body's "short" is about height, the hair's "long" about hair
    spec = parse_prompt("a short woman with long hair").spec
    assert spec.body.phenotypes["height"] < 0.5 and spec.hair.length == "long"


@pytest.mark.parametrize(
    ("prompt", "category", "template"),
    [("a man in grey joggers", "lower", "trousers"), ("a woman in a sundress", "full", "dress_aline_maxi"),
     ("a woman in a flared mini skirt", "lower", "skirt_aline"), ("a man in a sweatshirt", "upper", "hoodie"),
     ("a woman in a camisole", "upper", "tanktop"), ("a kid in a romper", "full", "jumpsuit")],
)
def test_garment_synonyms_find_their_templates(prompt, category, template):
    garments = {g.category: g for g in parse_prompt(prompt).spec.garments}
    assert garments[category].template == template


def test_colours_patterns_materials_and_symmetry():
    spec = parse_prompt("a woman in a light blue silk blouse with an embroidered logo and a red-and-white gingham skirt").spec
    blouse, skirt = spec.garments
    assert blouse.material == "silk"
    r, g, b = blouse.colors_rgb[0]
    assert b > r and min(r, g, b) > 0.4  # light blue: blue dominant, pale
    assert blouse.symmetric_texture is False and blouse.symmetric_geometry is True
    assert skirt.pattern == "plaid" and skirt.colors_rgb[:2] == [(0.85, 0.1, 0.1), (1.0, 1.0, 1.0)]
    dress = parse_prompt("an asymmetric one-shoulder dress").spec.garments[0]
    assert dress.symmetric_geometry is False


def test_fit_words_and_numbers():
    spec = parse_prompt(
        "a man in a loose t-shirt with three-quarter sleeves, sleeves 4 cm shorter, and trousers 2 inches longer"
    ).spec
    top, bottom = spec.garments
    assert top.fit == {"ease": "loose", "sleeve": "three-quarter", "sleeve_delta_cm": -4.0}
    assert bottom.fit == {"length_delta_cm": pytest.approx(5.08)}
    dress = parse_prompt("a floor-length gown with the hem 3 cm above the floor").spec.garments[0]
    assert dress.fit == {"length": "floor", "hem_above_floor_cm": 3.0}


def test_no_garment_gets_the_default_outfit_and_a_warning():
    result = parse_prompt("a tall old man with a beard")
    assert [(g.category, g.template) for g in result.spec.garments] == [("upper", "tshirt"), ("lower", "trousers")]
    assert result.warnings == ["the prompt names no garment: dressed in the default outfit, a t-shirt and trousers"]


def test_unknown_garment_gets_the_nearest_template_and_a_warning_naming_it():
    result = parse_prompt("an astronaut wearing a spacesuit")
    (garment,) = result.spec.garments
    assert garment.template == "jumpsuit" and garment.category == "full"
    assert any("spacesuit" in w and "nearest" in w and "jumpsuit" in w for w in result.warnings)


def test_accessories_are_dropped_with_a_warning():
    result = parse_prompt("a woman in a red dress and white sneakers")
    assert [g.template for g in result.spec.garments] == ["dress_sheath"]
    assert result.spec.garments[0].colors_rgb == [(0.85, 0.1, 0.1)]
    assert any("white sneakers" in w for w in result.warnings)


def test_rules_backend_is_deterministic():
    assert parse_prompt(LONG_PROMPT).spec.to_dict() == parse_prompt(LONG_PROMPT).spec.to_dict()


@pytest.mark.parametrize("prompt", ["", "   \n"])
def test_empty_prompt_is_rejected(prompt):
    with pytest.raises(InvalidParameterError, match="prompt is empty"):
        parse_prompt(prompt)


def test_unknown_backend_and_matcher_are_named():
    with pytest.raises(InvalidParameterError, match="unknown parse backend 'gpt'"):
        parse_prompt("a man", backend="gpt")
    with pytest.raises(InvalidParameterError, match="template matcher"):
        parse_prompt("a man in a shirt", matcher="fuzzy")


# --- template libraries -------------------------------------------------------------------------


def _write_library(folder, templates):
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "manifest.json").write_text(json.dumps({"version": 1, "templates": templates}))
    return folder


def test_user_library_templates_are_matched_too(tmp_path):
    library = _write_library(tmp_path / "lib", [
        {"name": "kimono_robe", "category": "full", "symmetric": True,
         "description": "kimono, japanese wrap robe with wide sleeves and an obi belt"},
        {"name": "poncho", "category": "upper", "symmetric": False, "description": "rain poncho, cape"},
    ])
    result = parse_prompt("a woman in a silk kimono", libraries=[library])
    (garment,) = result.spec.garments
    assert garment.template == "kimono_robe" and garment.category == "full"
    poncho = parse_prompt("a man wearing a poncho", libraries=[library]).spec.garments[0]
    assert poncho.template == "poncho" and poncho.symmetric_geometry is False  # the manifest's flag


def test_bad_libraries_are_input_errors(tmp_path):
    with pytest.raises(InputFileError, match="no manifest.json"):
        template_library([tmp_path / "missing"])
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "manifest.json").write_text("{not json")
    with pytest.raises(InputFileError, match="cannot be read as JSON"):
        template_library([bad])
    wrong = _write_library(tmp_path / "wrong", [{"name": "cape", "category": "cloak"}])
    with pytest.raises(InputFileError, match="category 'cloak'"):
        template_library([wrong])
    a = _write_library(tmp_path / "a", [{"name": "cape", "category": "upper"}])
    b = _write_library(tmp_path / "b", [{"name": "cape", "category": "upper"}])
    with pytest.raises(InvalidParameterError, match="defined by both"):
        template_library([a, b])


def test_lexical_matching_ranks_by_shared_words_then_spelling():
    lib = template_library()
    assert match_template(["knee-length", "pencil", "skirt"], ["skirt"], lib, "lower").template.name == "skirt_pencil"
    assert match_template(["twirl", "skirt"], ["skirt"], lib, "lower").template.name == "skirt_circle"
    nearest = match_template(["spacesuit"], ["spacesuit"], lib)
    assert (nearest.template.name, nearest.method) == ("jumpsuit", "trigram")


# --- CLI --------------------------------------------------------------------------------------


def test_cli_json_output_is_a_valid_spec(capsys):
    assert main(["parse", "a tall man in a red hoodie and black jeans", "--json"]) == 0
    out = capsys.readouterr()
    spec = AvatarSpec.from_dict(json.loads(out.out))
    assert [g.template for g in spec.garments] == ["hoodie", "trousers"]
    assert out.err == ""


def test_cli_summary_and_warnings_on_stderr(capsys):
    assert main(["parse", "an astronaut in a spacesuit"]) == 0
    out = capsys.readouterr()
    assert "full:" in out.out and "jumpsuit" in out.out
    assert "warning:" in out.err and "spacesuit" in out.err


def test_cli_empty_prompt_exits_2_with_one_line():
    proc = subprocess.run([sys.executable, "-m", "tailor_warp.cli", "parse", ""], check=False, capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0 and "prompt is empty" in proc.stderr


def test_cli_llm_without_endpoint_exits_2(monkeypatch, capsys):
    monkeypatch.delenv("TAILOR_LLM_BASE_URL", raising=False)
    assert main(["parse", "a man", "--backend", "llm"]) == 2
    assert "--base-url" in capsys.readouterr().err


def test_parse_imports_nothing_heavy():
    code = "import sys, tailor_warp.parse as p; p.parse_prompt('a man in a shirt'); print(sorted(m for m in ('torch', 'warp', 'pxr', 'anny', 'sentence_transformers') if m in sys.modules))"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert proc.stdout.strip() == "[]"


def test_garment_and_hair_specs_validate_their_words():
    with pytest.raises(TailorError, match="did you mean 'polka-dot'"):
        GarmentSpec("upper", "tshirt", pattern="polka-dots")
    with pytest.raises(TailorError, match="hair length"):
        HairSpec(length="medium")


def test_implausible_ages_and_heights_are_clipped_or_ignored_with_a_warning():
    old = parse_prompt("a 150-year-old man")
    assert old.spec.body.age_years == 100.0 and any("150" in w for w in old.warnings)
    giant = parse_prompt("a man 300 cm tall")
    assert giant.spec.body.height_cm is None and any("300 cm" in w for w in giant.warnings)


def test_garment_clause_continues_after_a_comma_and():
    spec = parse_prompt("a grey pencil skirt that ends above the knee, and an asymmetric hem. She has red hair.").spec
    skirt = next(g for g in spec.garments if g.category == "lower")
    assert skirt.symmetric_geometry is False and "hem" in skirt.description
    assert "hair" not in skirt.description
