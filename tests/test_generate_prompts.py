"""Issue 8's acceptance: the default prompt and five varied ones give READY, valid avatars.

Default settings throughout, so this takes minutes (`make test-slow`); `tests/test_pipeline.py`
covers the pipeline's mechanics quickly.

Two prompts are known short of READY on one kind of check only: their garments' strain against
the re-flattened sewing pattern (p95 above 2 % or peak above 8 %, issue 18: panels that shear over
the body's double curvature). The sheath and the maxi dress prompts, short on 2026-12-22 too, are READY
since the dresses' princess seams, the hoodie prompt since the hoodie's elbow and princess seams
(2026-12-25, benchmarks/README.md); the boy's long-sleeve shirt is READY since then as well, his
trousers are not. The short ones are strict xfails that expect exactly that failure: any other failed
check, a fit failure or a validation error still fails the test, and a fix shows up as XPASS. The tank
top and circle skirt prompt is READY since the skirt's waistband keeps its cut length, let out round the
tucked-in top (2026-12-25, tailor_warp/waistband.py); before, the band's worst triangle strained 8.7 %.
"""

from __future__ import annotations

import pytest

from tailor_warp.pipeline import DEFAULT_PROMPT, GenerateSettings, generate
from tailor_warp.usd.stage import validation_errors

STRAIN_CHECKS = ("peak_strain", "strain_p95")


class PatternStrainAboveLimit(AssertionError):
    """The avatar failed READY on pattern strain and on nothing else."""


def _strain_short(prompt: str):
    return pytest.param(prompt, marks=pytest.mark.xfail(strict=True, raises=PatternStrainAboveLimit,
                                                        reason="issue 18: strain against the pattern above its limits"))


PROMPTS = [
    DEFAULT_PROMPT,
    "An elderly man with a grey beard in a navy hoodie and khaki shorts",
    "A tall athletic woman wearing a black sheath dress",
    _strain_short("A ten-year-old boy in a green long-sleeve shirt and denim trousers"),
    "A heavy middle-aged woman wearing a floral A-line maxi dress",
    "A short young woman in a yellow tank top and a circle skirt",
]


@pytest.mark.slow
@pytest.mark.parametrize("prompt", PROMPTS)
def test_prompt_gives_a_ready_avatar_that_validates(prompt, tmp_path):
    summary = generate(prompt, tmp_path / "avatar", settings=GenerateSettings(cache_dir=str(tmp_path / "cache"), progress=False))
    assert validation_errors(tmp_path / "avatar" / "avatar.usda") == []
    assert summary["fit_failures"] == []
    failed = [(g["name"], c["name"]) for g in summary["simcheck"]["garments"] for c in g["checks"] if not c["passed"]]
    assert all(g["simulated"] for g in summary["simcheck"]["garments"])
    assert [f for f in failed if f[1] not in STRAIN_CHECKS] == [], summary["simcheck"]["failures"]
    if not summary["ready"]:
        raise PatternStrainAboveLimit(summary["simcheck"]["failures"])
